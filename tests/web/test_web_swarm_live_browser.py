"""The learned L4 swarm live in the trainer, in real Chromium.

A project left by ``hitab demo swarm-forage --hierarchy L4 --project P`` and opened with ``hitab serve P``
(no other flag) opens testing the whole task on the whole field: all five top coordinators run
``supervise4``, and through them every coordinator and forager below. The lesson's own smaller world is
entered and left with a button above the world, the page saying so, and choosing another top coordinator
goes on training the same HFA.

The project is made as the demo makes it (the scenario and its hierarchy remembered in the file, every
lesson's HFA in the library), with the scenario's own rules as the lessons' transitions, so that it takes a
second to make instead of the demo's minutes of teaching.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from hitab.web.server import Trainer

pytestmark = pytest.mark.browser

TOPS = 5


SUPERVISE4 = {"work", "lend"}
"""supervise4's states, as a top coordinator's chip names them (an idle one's says idle)."""


def _top_states(page: Any) -> list[str]:
    """The state each top coordinator's chip shows ("L4 #3 work")."""
    return [page.locator(f'#coordinators .chip[title="train coordinator {i} of level 4"]').inner_text().split()[-1]
            for i in range(TOPS)]


def _wait_text(page: Any, selector: str, text: str, timeout: float = 10000) -> None:
    page.wait_for_function("([s, t]) => document.querySelector(s).textContent.includes(t)", arg=[selector, text],
                           timeout=timeout)


@pytest.fixture
def l4_page(serve: Callable[..., tuple[Trainer, str]], page: Any, taught: Callable[..., Path]) -> Any:
    """The page over ``hitab serve P`` of the demo-made L4 project (no scenario or hierarchy given)."""
    trainer, url = serve(None, project=taught("swarm-forage", hierarchy="L4"), tps=20)
    assert trainer.scenario.name == "swarm-forage" and trainer.session.agents_runtime.n == 3125
    page.goto(url)
    page.wait_for_selector("#drive-badge:text('driving')")
    return page


def test_the_demo_made_l4_project_opens_with_every_top_coordinator_testing(l4_page: Any) -> None:
    page = l4_page
    page.wait_for_selector("#mode-testing.on")
    assert page.locator("#hfa-name").inner_text() == "supervise4"
    assert page.locator("#agent-line").inner_text() == "on coordinator 0 (level 4)"
    assert "supervise4, the whole task, is taught: testing it on the whole field, every coordinator of level 4 " \
           "runs it (5 of 5)" in page.locator("#log").inner_text()
    # All five top coordinators run it, and through them the levels below: level 1's chips name control_forage.
    page.wait_for_function("() => [...document.querySelectorAll('#coordinators .chip')]"
                           ".some(c => c.textContent.startsWith('L1 ') && c.textContent.includes('control_forage'))",
                           timeout=15000)
    tops = _top_states(page)
    assert set(tops) <= SUPERVISE4, tops
    assert page.locator("#world-where").inner_text() == "the whole field, 3125 agents"
    # The foragers move: the world's tick advances while testing.
    t0 = int(page.locator("#hud-tick").inner_text().split()[1])
    page.wait_for_function("t => Number(document.querySelector('#hud-tick').textContent.split(' ')[1]) > t + 5",
                           arg=t0, timeout=10000)


def test_the_lesson_world_is_entered_and_left_by_a_button_and_a_chip_keeps_the_hfa(l4_page: Any) -> None:
    page = l4_page
    page.wait_for_selector("#mode-testing.on")
    page.click("#world-switch:text(\"Teach in supervise4's own world\")")
    _wait_text(page, "#log", "the world changed: 625 agents now, 3125 before: supervise4 is taught in its own world")
    _wait_text(page, "#world-where", "supervise4's own world, 625 agents")
    assert page.locator("#hfa-name").inner_text() == "supervise4"
    page.click("#world-switch:text('Back to the whole field')")
    _wait_text(page, "#log", "the world changed: 3125 agents now, 625 before: the whole field")
    _wait_text(page, "#world-where", "the whole field, 3125 agents")
    page.wait_for_function("() => [...Array(5).keys()].every(i => ['work', 'lend'].includes((document.querySelector("
                           "`#coordinators .chip[title=\"train coordinator ${i} of level 4\"]`) || {}).textContent"
                           "?.split(' ').pop()))", timeout=10000)
    # A click on another top coordinator's chip, while the swarm runs: the same HFA goes on being trained there.
    chip = page.locator('#coordinators .chip[title="train coordinator 3 of level 4"]')
    chip.click()
    _wait_text(page, "#agent-line", "on coordinator 3 (level 4)")
    assert page.locator("#hfa-name").inner_text() == "supervise4"
    _wait_text(page, "#status", "training supervise4 on coordinator 3 of level 4")
    assert set(_top_states(page)) <= SUPERVISE4

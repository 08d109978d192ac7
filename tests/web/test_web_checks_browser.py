"""Check episodes at the trainer, in real Chromium: after each episode tested, the page says plainly whether it
succeeded and counts the checks passed; the library marks a behaviour that never passed one; a lesson's card
says "ready" once its stopping rule (three in a row) holds.

approach_ball runs its lesson's own policy here (``with_policy``), so that its checks succeed by themselves.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest

from hitab.model.jsonfmt import hfa_to_json
from hitab.scenarios.base import with_policy
from hitab.web.server import ServerThread, Trainer, create_app, loopback_hosts

pytestmark = pytest.mark.browser


def _text(page: Any, selector: str, text: str, timeout: float = 20000) -> None:
    page.wait_for_function("([s, t]) => (document.querySelector(s) || {}).textContent?.includes(t)",
                           arg=[selector, text], timeout=timeout)


def test_check_episodes_are_said_counted_marked_and_make_a_lesson_ready(
    make_trainer: Callable[..., Trainer], page: Any, port: int,
) -> None:
    trainer = make_trainer("servo", tps=60, next_episode_after=0.3)
    s = trainer.session
    oracle = with_policy(trainer.lessons["approach_ball"])
    s.library.add(oracle)
    s.project.put_definition(oracle.name, hfa_to_json(oracle))
    with ServerThread(create_app(trainer, hosts=loopback_hosts(port)), port=port) as url:
        page.goto(url)
        page.wait_for_selector("#drive-badge:text('driving')")
        page.click(".tab[data-tab=library]")
        hfa = '#library .lib-item:not(.lesson)[data-name="approach_ball"]'
        card = '.lib-item.lesson[data-name="approach_ball"]'
        assert page.locator(f"{hfa} .chip.unchecked").inner_text() == "never passed a check"
        assert page.locator(f"{card} .chip.ready").count() == 0
        page.click(f'{card} button:text("Train again")')
        page.wait_for_function("() => document.querySelector('#hfa-name').textContent === 'approach_ball'")
        page.keyboard.press("t")
        page.wait_for_selector("#mode-testing.on")
        # The first episode's end, said over the world, and counted.
        _text(page, "#episode-end", "1 of 1 check episodes passed; 1 of 3 in a row")
        said = page.locator("#episode-end").inner_text()
        assert said.startswith("✓ Succeeded approach_ball: "), said
        assert page.locator("#episode-end").get_attribute("class") == "episode-end ok"
        # The next episodes start by themselves; at three in a row the lesson is ready.
        _text(page, "#check-line", "Ready: 3 check episodes in a row succeeded (3 passed in all).", timeout=40000)
        assert "ready" in (page.locator("#check-line").get_attribute("class") or "")
        page.click(".tab[data-tab=library]")
        page.wait_for_selector(f"{card} .chip.ready")
        page.wait_for_selector(f"{hfa} .chip.ready")
        assert page.locator(f"{hfa} .chip.unchecked").count() == 0
        # A correction fails the check under way: said plainly, and the count goes on.
        page.keyboard.press(" ")
        page.wait_for_selector("#pause-label:text('Run')")
        page.keyboard.press("r")  # (failing the check under way, if one was: R before it succeeded)
        page.keyboard.press(".")  # a tick of the new episode: its check under way
        page.wait_for_function("() => window.hitabPage.header.checks.running === true")
        key = page.locator('#state-buttons .state-btn[data-state="search"] kbd').inner_text()
        page.keyboard.press(key)
        _text(page, "#episode-end", "✗ Failed approach_ball")
        assert page.locator("#episode-end").get_attribute("class") == "episode-end bad"
        said = page.locator("#episode-end").inner_text()
        assert " of " in said and "check episodes passed; 0 of 3 in a row" in said, said

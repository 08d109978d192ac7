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
GROUP_COLOURS = ["#1c7ed6", "#e8590c", "#2b8a3e", "#9c36b5", "#c92a2a", "#5f3dc4", "#087f5b", "#d9480f"]
"""The page's colours of level-1 coordinators (hitab/web/static/js/team.js)."""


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



_COUNT_CALLS = """() => {
    const g = document.querySelector('#world').getContext('2d');
    window.calls = {};
    for (const m of ['fill', 'stroke', 'fillText', 'fillRect', 'strokeRect']) {
        const f = g[m].bind(g);
        window.calls[m] = 0;
        g[m] = (...a) => { window.calls[m]++; return f(...a); };
    }
}"""


def _per_frame(page: Any, seconds: float) -> dict[str, float]:
    """Canvas calls and milliseconds of painting per frame painted, over ``seconds`` of the swarm running."""
    before = page.evaluate("() => [window.hitabPage.painted, window.hitabPage.paintMs, {...window.calls}]")
    page.wait_for_timeout(seconds * 1000)
    after = page.evaluate("() => [window.hitabPage.painted, window.hitabPage.paintMs, {...window.calls}]")
    frames = after[0] - before[0]
    assert frames >= 5, f"only {frames} frames painted in {seconds} s"
    out = {m: (after[2][m] - before[2][m]) / frames for m in after[2]}
    out["ms"] = (after[1] - before[1]) / frames
    return out


def test_the_whole_field_draws_each_forager_s_coordinator_in_a_few_paths(l4_page: Any) -> None:
    page = l4_page
    page.wait_for_selector("#mode-testing.on")
    # Who is whose is read once (/api/team): 3,125 foragers under 625 coordinators of level 1.
    page.wait_for_function("() => window.hitabPage.team && window.hitabPage.team.n === 3125", timeout=15000)
    assert page.evaluate("() => [window.hitabPage.team.groups.length, window.hitabPage.team.shown.length]") == [
        3125, 625]
    # The pointer over a forager: the card names its coordinator, drawn in focus over the field, in its colour,
    # at its foragers' centre, with its links in full.
    x, y = page.evaluate("""() => {
        const app = window.hitabPage, v = app.view, R = app.robots, RS = R.length / app.header.n;
        const rect = document.querySelector('#world').getBoundingClientRect();
        return [rect.left + v.left + R[7 * RS] * v.scale, rect.top + v.pad + (v.H - R[7 * RS + 1]) * v.scale];
    }""")
    page.mouse.move(x, y)
    page.wait_for_selector("#hover-card:not([hidden])")
    a = int(page.locator("#hover-card").get_attribute("data-agent") or -1)
    g = page.evaluate("a => window.hitabPage.team.groups[a]", a)
    assert f"coordinator {g} of level 1: " in page.locator("#hover-card").inner_text()
    page.wait_for_timeout(200)  # painted again with it in focus
    colour = page.evaluate("""g => {
        const app = window.hitabPage, t = app.team, v = app.view;
        const px = document.querySelector('#world').getContext('2d')
            .getImageData(Math.round(t.sx[g] * v.dpr), Math.round(t.sy[g] * v.dpr), 1, 1).data;
        return '#' + [0, 1, 2].map(i => px[i].toString(16).padStart(2, '0')).join('');
    }""", g)
    assert colour == GROUP_COLOURS[g % len(GROUP_COLOURS)], f"coordinator {g} is not drawn in focus: {colour}"
    # Drawn in a few paths, one per colour, not one per forager; and cheaply beside the same field without it.
    page.evaluate(_COUNT_CALLS)
    drawn = _per_frame(page, 3)
    # The same field with the team not drawn: what the page reads of it from here on fits no frame.
    page.mouse.move(0, 0)

    def unfit(route: Any) -> None:
        try:
            got = route.fetch()
            route.fulfill(response=got, json={**got.json(), "n": -1})
        except Exception:  # the page went away meanwhile
            pass

    page.route("**/api/team*", unfit)
    page.evaluate("() => { window.hitabPage.team = { n: -1, rev: -1 }; }")
    bare = _per_frame(page, 3)
    page.unroute_all(behavior="ignoreErrors")  # a read under way when the page closes is not this test's
    print(f"per frame painted: with the team {drawn}, without {bare}")
    # The coordinator in focus: its links, its diamond's edge, its name; the others' diamonds, a path a colour
    # (the field's own marks stroke a few times a frame more or less as boxes are carried).
    assert drawn["stroke"] < 20 and drawn["fillText"] <= 1, (drawn, bare)
    assert sum(drawn[m] for m in ("fill", "stroke", "fillText")) < 400, drawn
    assert drawn["ms"] < bare["ms"] + 15, (drawn, bare)

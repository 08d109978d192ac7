"""The trainer's page over a running swarm, in real Chromium: coordinator chips that can be clicked while the
swarm runs, a legend with one entry per colour, a counter line that stays on one line, and what the page says
beside the classifier and the keys.

The swarm is swarm-forage's L2 configuration, its lessons' HFAs run by the scenario's own rules, the level-2
coordinator tested in its lesson's world (five coordinators under one): its children change state many times a
second.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from hitab.web.server import Trainer

pytestmark = pytest.mark.browser


def _ruled_swarm(folder: Path) -> Path:
    """A swarm-forage L2 project whose every lesson's HFA has the scenario's own rules as its transitions."""
    from hitab.scenarios import scenario
    from hitab.teach.projectlib import ruled_project

    return ruled_project(folder / "swarm-L2.hitab", scenario("swarm-forage", hierarchy="L2"))


@pytest.fixture
def swarm_page(serve: Callable[..., tuple[Trainer, str]], page: Any, tmp_path: Path) -> Any:
    """The page over the L2 swarm, the level-2 coordinator's HFA (supervise2) being tested at 300 ticks a second."""
    _, url = serve("swarm-forage", project=_ruled_swarm(tmp_path), tps=300)
    page.goto(url)
    page.wait_for_selector("#drive-badge:text('driving')")
    page.locator("#level-select").select_option("2")
    page.wait_for_function("() => document.querySelector('#agent-line').textContent.includes('level 2')")
    page.click(".tab[data-tab=library]")
    page.click('.lib-item.lesson[data-name="supervise2"] button:text("Train in its own world")')
    page.wait_for_function("() => document.querySelector('#hfa-name').textContent === 'supervise2'")
    page.keyboard.press("t")
    page.wait_for_selector("#mode-testing.on")
    # The children run: level-1 chips change their state's name.
    page.wait_for_function("() => [...document.querySelectorAll('#coordinators .chip')]"
                           ".some(c => c.textContent.includes('control_forage'))", timeout=30000)
    return page


def test_a_chip_click_lands_while_the_swarm_runs(swarm_page: Any) -> None:
    page = swarm_page
    page.evaluate("""() => {
        window.chipsReplaced = 0;
        new MutationObserver((ms) => { for (const m of ms) for (const n of m.removedNodes)
            if (n.classList && n.classList.contains('chip')) window.chipsReplaced++; })
          .observe(document.querySelector('#coordinators'), { childList: true });
        window.chipTexts = new Set();
        setInterval(() => { for (const c of document.querySelectorAll('#coordinators .chip'))
            window.chipTexts.add(c.textContent); }, 20);
    }""")
    time.sleep(2.0)
    changed = page.evaluate("window.chipTexts.size")
    assert changed > page.locator("#coordinators .chip").count(), "the chips' states did not change: nothing tested"
    assert page.evaluate("window.chipsReplaced") == 0, "the chips were rebuilt while the swarm ran"
    # A person's click: press, a sixth of a second, release, on a level-1 coordinator's chip.
    chip = page.locator('#coordinators .chip[title="train coordinator 3 of level 1"]')
    box = chip.bounding_box()
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    page.mouse.down()
    time.sleep(0.17)
    page.mouse.up()
    page.wait_for_function("() => document.querySelector('#agent-line').textContent.includes('coordinator 3 (level 1)')",
                           timeout=5000)
    assert "on" in (chip.get_attribute("class") or "").split()


def test_the_legend_has_one_entry_per_colour_and_the_counters_one_line(swarm_page: Any) -> None:
    page = swarm_page
    page.set_viewport_size({"width": 1100, "height": 900})
    most = 0
    for _ in range(20):  # twenty looks over four seconds of a swarm whose agents keep changing state
        time.sleep(0.2)
        entries = page.locator("#legend span").all_inner_texts()
        colours = page.locator("#legend i").evaluate_all("is => is.map(i => i.style.background)")
        most = max(most, len(entries))
        assert len(entries) == len(set(entries)), entries
        assert len(colours) == len(set(colours)), f"one colour, several entries: {list(zip(entries, colours, strict=True))}"
        boxes = page.evaluate("() => ['#hud-tick', '#hud-episode', '#hud-fps']"
                              ".map(s => document.querySelector(s).getBoundingClientRect())"
                              ".map(r => [r.top, r.height])")
        tops, heights = [b[0] for b in boxes], [b[1] for b in boxes]
        assert max(tops) - min(tops) < 2 and max(heights) < 22, f"the counters wrap: tops {tops}, heights {heights}"
    assert most >= 3, "the agents were never in three kinds of state at once: nothing tested"


def test_what_the_page_says_of_the_classifier_and_the_keys(swarm_page: Any) -> None:
    page = swarm_page
    assert page.locator("#classifier-note").inner_text() == "relearns at once when changed"
    page.keyboard.press("t")
    page.wait_for_selector("#mode-training.on")
    assert page.locator("#classifier-note").inner_text() == "learns at the next switch to testing"
    keys = page.locator(".status-card .keys").inner_text()
    assert "W why" in keys
    # Back to testing with no new example: said as such, not as "learned 0 states in 0 ms".
    page.keyboard.press("t")
    page.wait_for_selector("#mode-testing.on")
    page.wait_for_function("() => document.querySelector('#status').textContent.includes('supervise2: nothing to "
                           "relearn, no state\\'s examples changed since it last learned')")
    assert "learned 0 states" not in page.locator("#log").inner_text()


def test_a_team_lesson_card_names_the_level_it_trains(swarm_page: Any) -> None:
    page = swarm_page
    # Training the lesson in its own world swapped the whole field (50 foragers) for it, and the page said so.
    assert "the world changed: 25 agents now, 50 before: supervise2 is taught in its own world" in (
        page.locator("#log").inner_text())
    page.click(".tab[data-tab=library]")
    level = {name: page.locator(f'.lib-item.lesson[data-name="{name}"] .level').inner_text()
             for name in ("goto", "forage", "control_forage", "supervise2")}
    assert level == {"goto": "trains the robots (level 0)", "forage": "trains the robots (level 0)",
                     "control_forage": "trains the coordinators of level 1",
                     "supervise2": "trains the coordinators of level 2"}

"""The Why tab in real Chromium: a correction's suspects with their verdicts, Unlearn, a confirmed exception,
Restore, and why the robot decides as it does."""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import pytest

from hitab.model.examples import Example, ExampleKind
from hitab.model.features import FeatureUse
from hitab.web.server import ServerThread, Trainer, create_app, loopback_hosts

pytestmark = pytest.mark.browser

COL = "distance_to(ball)"


def _prepare(trainer: Trainer, wrong_at: Sequence[float]) -> list[int]:
    """'look' (C4.5): from search, stay searching near and far, approach farther; presses of approach (by mistake)
    at ``wrong_at`` (offsets from where the robot stands)."""
    s = trainer.session
    s.pause()
    s.new_hfa("look", [("search", "turn_left"), ("approach", "goto", {"T": "ball"})],
              [FeatureUse("distance_to", {"T": "ball"})])
    d0 = s.runtime.features(0)[COL]

    def add(frm: str, to: str, d: float) -> list[Example]:
        rows = [Example(hfa="look", from_state=frm, to_state=to, features={COL: d0 + d})]
        if frm != to:
            rows.append(Example(hfa="look", from_state=to, to_state=to, features={COL: d0 + d},
                                kind=ExampleKind.DEFAULT))
        return s.project.add_examples(rows)

    for off in (-3.3, -2.3, -1.3, 0.7, 1.7):
        add("search", "search", off)
    for off in (2.7, 3.2, 3.7, 4.2):
        add("search", "approach", off)
    wrong = [e.id for off in wrong_at for e in add("search", "approach", off)]
    s.testing()
    s.runtime.switch([0], "search")
    assert s.next_state() == "approach"
    return [i for i in wrong if i is not None]


def _correct(page: Any, url: str) -> None:
    page.goto(url)
    page.wait_for_selector("#drive-badge:text('driving')")
    page.wait_for_selector('#state-buttons .state-btn[data-state="search"]')
    page.wait_for_selector("#mode-testing.on")
    key = page.locator('#state-buttons .state-btn[data-state="search"] kbd').inner_text()
    page.keyboard.press(key)  # a correction: it should keep searching here
    page.wait_for_function("() => document.querySelector('#why-count').textContent !== ''")
    page.click(".tab[data-tab=why]")
    page.wait_for_selector("#suspects-box:not([hidden])")


def _fits(page: Any) -> None:
    """Every suspect row fits the page: no table wider than its box, nothing wider than the window."""
    over = page.evaluate("""() => {
        const wrap = document.querySelector('#suspects').closest('.table-wrap');
        return [wrap.scrollWidth - wrap.clientWidth, document.documentElement.scrollWidth - window.innerWidth];
    }""")
    assert over[0] <= 1 and over[1] <= 1, f"the suspects overflow their box by {over[0]}px, the page by {over[1]}px"


def test_unlearn_from_the_why_tab(make_trainer: Callable[..., Trainer], page: Any, port: int) -> None:
    trainer = make_trainer("servo", tps=20)
    wrong = _prepare(trainer, (-0.3, 0.1))
    with ServerThread(create_app(trainer, hosts=loopback_hosts(port)), port=port) as url:
        _correct(page, url)
        head = page.locator("#suspects-head").inner_text()
        assert "own-transition at look.search (wanted search): noise, would unlearn 4 examples" in head, head
        assert page.locator("#suspects-why").inner_text().startswith("noise: 2 of the")
        assert [h.strip() for h in page.locator("#suspects thead th").all_inner_texts()] == [
            "#", "from → to", "features", "distance", "level", "verdict", "reason"]
        rows = page.locator("#suspects tbody tr.noise")
        assert rows.count() == 2
        assert {int(rows.nth(i).get_attribute("data-id")) for i in range(2)} <= set(wrong)
        first = rows.first.inner_text()
        assert COL in first and "look" in first and "mistake" in first and "nothing backs its label" in first
        _fits(page)
        assert "W" in page.locator(".keys").inner_text() and "why?" in page.locator(".keys").inner_text()
        assert page.locator("#btn-confirm").is_hidden()
        assert page.locator("#btn-unlearn").inner_text() == "Unlearn 4 examples"
        page.click("#btn-unlearn")
        page.wait_for_selector("#btn-unlearn:text('Unlearned 4')")
        page.wait_for_function("() => document.querySelector('#log').textContent.includes('unlearned 4 examples')")
        assert trainer.session.project.count("look") == 5 + 8 + 4 + 1 - 4
        # why? now: the relearned tree keeps searching here, and the page says which examples say so
        page.keyboard.press("t")
        page.wait_for_selector("#mode-testing.on")
        page.keyboard.press("w")
        page.wait_for_function("() => document.querySelector('#why-head').textContent.includes('chooses search')")
        assert page.locator("#why-examples tbody tr").count() >= 1
        page.click("#btn-restore")
        page.wait_for_function("() => document.querySelector('#log').textContent.includes('restored 4')")
        assert trainer.session.project.count("look") == 5 + 8 + 4 + 1


def test_a_legitimate_exception_is_kept_until_the_person_confirms(
    make_trainer: Callable[..., Trainer], page: Any, port: int
) -> None:
    trainer = make_trainer("servo", tps=20)
    group = _prepare(trainer, (-0.4, -0.2, -0.1))
    with ServerThread(create_app(trainer, hosts=loopback_hosts(port)), port=port) as url:
        _correct(page, url)
        head = page.locator("#suspects-head").inner_text()
        assert "(wanted search): exception" in head, head
        why = page.locator("#suspects-why").inner_text()
        assert why.startswith("a legitimate exception") and "\n" not in why.strip()
        assert page.locator("#btn-unlearn").inner_text() == "Nothing to unlearn"
        assert page.locator("#btn-unlearn").is_disabled()
        boxes = page.locator("#suspects tbody tr.exception input.confirm")
        n = boxes.count()
        assert n >= 1
        _fits(page)
        confirm = page.locator("#btn-confirm")
        assert confirm.is_visible() and confirm.is_disabled()
        for i in range(n):
            boxes.nth(i).check()
        assert confirm.inner_text() == f"Unlearn {n} confirmed"
        ids = [int(boxes.nth(i).get_attribute("data-id")) for i in range(n)]
        assert set(ids) <= set(group)
        confirm.click()
        page.wait_for_function("() => document.querySelector('#suspects-head').textContent.includes(': noise')")
        page.wait_for_function(f"() => document.querySelector('#log').textContent.includes('unlearned {2 * n} examples')")
        statuses = {trainer.session.project.example(i).status.value for i in ids}
        assert statuses == {"unlearned"}
        assert page.locator("#suspects tbody tr.noise").count() == n
        done = page.locator("#suspects tbody tr.noise td.verdict").all_inner_texts()
        assert {v.strip() for v in done} == {"confirmed"}
        assert "confirmation" in (page.locator("#suspects tbody tr.noise td.why").first.get_attribute("title") or "")


def test_nothing_to_unlearn_says_why_in_one_line(make_trainer: Callable[..., Trainer], page: Any, port: int) -> None:
    trainer = make_trainer("servo", tps=20)
    s = trainer.session
    s.pause()
    s.new_hfa("look", [("search", "turn_left"), ("approach", "goto", {"T": "ball"})],
              [FeatureUse("distance_to", {"T": "ball"})])
    d0 = s.runtime.features(0)[COL]
    for off in (-0.2, 0.2):  # twice the same press: search -> approach, and nothing else from search
        s.project.add_examples([
            Example(hfa="look", from_state="search", to_state="approach", features={COL: d0 + off}),
            Example(hfa="look", from_state="approach", to_state="approach", features={COL: d0 + off},
                    kind=ExampleKind.DEFAULT)])
    s.testing()
    s.runtime.switch([0], "search")
    assert s.next_state() == "approach"
    with ServerThread(create_app(trainer, hosts=loopback_hosts(port)), port=port) as url:
        _correct(page, url)
        assert "under-sampled" in page.locator("#suspects-head").inner_text()
        why = page.locator("#suspects-why").inner_text().strip()
        assert why.startswith("under-sampled: every example of this state says approach") and "\n" not in why
        assert page.locator("#btn-unlearn").inner_text() == "Nothing to unlearn"
        assert page.locator("#btn-unlearn").get_attribute("title") == why
        assert {v.strip() for v in page.locator("#suspects tbody td.verdict").all_inner_texts()} == {"not judged"}


def test_a_coordinators_correction_names_the_child_level_and_its_examples(
    make_trainer: Callable[..., Trainer], page: Any, port: int, tmp_path: Path
) -> None:
    """swarm-forage's group recalled too early: Why? and the correction both point at the forager's presses."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "team"))
    from teamlib import swarm_group, until_recalled

    from hitab.scenarios import scenario
    from hitab.teach.projectlib import ruled_project

    path = ruled_project(tmp_path / "swarm.hitab", scenario("swarm-forage"))
    trainer = make_trainer("swarm-forage", project=path, tps=20, test_taught=False)
    trainer.session.pause()
    s, wrong = swarm_group(path, trainer.session)
    s.testing()
    until_recalled(s, 300)
    assert (s.state(), s.next_state()) == ("help", "forage")
    page.set_viewport_size({"width": 1100, "height": 900})
    with ServerThread(create_app(trainer, hosts=loopback_hosts(port)), port=port) as url:
        page.goto(url)
        page.wait_for_selector("#drive-badge:text('driving')")
        page.wait_for_selector('#state-buttons .state-btn[data-state="help"]')
        page.wait_for_selector("#mode-testing.on")
        page.keyboard.press("w")  # why does it go back to foraging?
        page.wait_for_function("() => document.querySelector('#why-head').textContent.includes('chooses forage')")
        fed = page.locator("#why-fed").inner_text()
        assert "someone_done, fed by child" in fed and "of level 0" in fed, fed
        child = int(fed.split("fed by child ")[1].split()[0])
        level = f"help (child flag, child {child} of level 0)"
        cells = page.locator("#why-examples tbody td.level").all_inner_texts()
        assert cells.count(level) >= 3, cells
        over = page.evaluate("""() => {
            const wrap = document.querySelector('#why-examples').closest('.table-wrap');
            return wrap.scrollWidth - wrap.clientWidth;
        }""")
        assert over <= 1, f"the why rows overflow their box by {over}px"
        key = page.locator('#state-buttons .state-btn[data-state="help"] kbd').inner_text()
        page.keyboard.press(key)  # a correction: keep helping, the box is not home
        page.wait_for_function("() => document.querySelector('#why-count').textContent !== ''")
        page.wait_for_selector("#suspects-box:not([hidden])")
        head = page.locator("#suspects-head").inner_text()
        assert "child-flag at help.go (wanted go): exception" in head, head
        assert f"fed by child {child} of level 0" in page.locator("#suspects-fault").inner_text()
        why = page.locator("#suspects-why").inner_text().strip()
        assert why.startswith("a legitimate exception") and "\n" not in why
        rows = page.locator("#suspects tbody tr.exception")
        assert {int(rows.nth(i).get_attribute("data-id")) for i in range(rows.count())} == set(wrong)
        assert set(page.locator("#suspects tbody tr.exception td.level").all_inner_texts()) == {level}
        assert "distance_to(X)=" in rows.first.locator("td.feats").inner_text()
        _fits(page)
        boxes = page.locator("#suspects tbody tr.exception input.confirm")
        for i in range(boxes.count()):
            boxes.nth(i).check()
        page.click("#btn-confirm")
        page.wait_for_function("() => document.querySelector('#suspects-head').textContent.includes(': noise')")
        page.wait_for_function("() => document.querySelector('#log').textContent.includes('unlearned 3 examples')")
        assert {trainer.session.project.example(i).status.value for i in wrong} == {"unlearned"}

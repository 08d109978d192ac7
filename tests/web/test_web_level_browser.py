"""The level at fault in real Chromium: a correction pressed for servo is proposed for approach_ball, and accepted."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import pytest

from hitab.model.examples import Example, ExampleKind, ExampleStatus
from hitab.scenarios import scenario
from hitab.web.server import ServerThread, Trainer, create_app, loopback_hosts

pytestmark = pytest.mark.browser

VIS = "visible(ball)"


def _prepare(trainer: Trainer) -> None:
    """servo (basic) whose approach_ball raises done as soon as the ball is in view: servo is about to stop far away."""
    s = trainer.session
    s.pause()
    approach, servo = scenario("servo").curriculum
    no, yes = {VIS: 0.0, "done": 0.0}, {VIS: 1.0, "done": 0.0}
    for lesson, rows in [
        (approach, [("start", "search", no), ("start", "approach", yes), ("search", "approach", yes),
                    ("search", "search", no), ("approach", "done", yes), ("approach", "search", no)]),
        (servo, [("start", "approach", {"done": 0.0}), ("approach", "stop", {"done": 1.0}),
                 ("approach", "approach", {"done": 0.0})]),
    ]:
        h = lesson.hfa
        s.new_hfa(h.name, h.states, h.features)
        s.project.add_examples([Example(h.name, a, b, f) for a, b, f in rows for _ in range(2)])
        s.save()
        s.stop_training()
    s.train("servo")
    s.testing()
    for _ in range(300):
        if s.next_state() == "stop":
            break
        s.step(force=True)
    assert s.next_state() == "stop" and s.runtime.features(s.agent)["done"] == 1.0


def test_a_correction_proposed_for_the_level_at_fault_is_accepted_in_the_page(
    make_trainer: Callable[..., Trainer], page: Any, port: int
) -> None:
    trainer = make_trainer("servo", tps=20)
    _prepare(trainer)
    s = trainer.session
    with ServerThread(create_app(trainer, hosts=loopback_hosts(port)), port=port) as url:
        page.goto(url)
        page.wait_for_selector("#drive-badge:text('driving')")
        page.wait_for_selector('#state-buttons .state-btn[data-state="approach"]')
        page.wait_for_selector("#mode-testing.on")
        key = page.locator('#state-buttons .state-btn[data-state="approach"] kbd').inner_text()
        page.keyboard.press(key)  # servo should go on approaching: the fault is approach_ball's done
        page.wait_for_selector("#proposal:not([hidden])")
        text = page.locator("#proposal-text").inner_text()
        assert "approach_ball's (level 1)" in text and "approach_ball raised done at tick" in text, text
        assert page.locator("#proposal-accept").inner_text().startswith("Correct approach_ball: approach")
        assert page.locator("#proposal-keep").inner_text().startswith("Keep it in servo: approach")
        assert s.project.examples("approach_ball", kinds=(ExampleKind.CORRECTION,)) == []  # nothing recorded yet
        page.keyboard.press("Enter")
        page.wait_for_selector("#proposal", state="hidden")
        page.wait_for_function("() => document.querySelector('#log').textContent.includes('in approach_ball')")
        (fix,) = s.project.examples("approach_ball", kinds=(ExampleKind.CORRECTION,))
        assert (fix.from_state, fix.to_state, fix.lesson) == ("approach", "approach", "servo")
        assert s.project.examples("servo", kinds=(ExampleKind.CORRECTION,)) == []
        # Z in servo's lesson takes it back from approach_ball.
        page.keyboard.press("z")
        page.wait_for_function("() => document.querySelector('#log').textContent.includes('undid')")
        (undone,) = s.project.examples("approach_ball", kinds=(ExampleKind.CORRECTION,), statuses=None)
        assert undone.status is ExampleStatus.UNDONE

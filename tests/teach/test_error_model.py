"""The simulated demonstrator's error model: late presses, wrong keys, missed corrections; seeded."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest

from hitab.model.examples import ExampleKind
from hitab.scenarios import scenario
from hitab.store.project import Project
from hitab.teach.demonstrator import NOVICE, Demonstrator, ErrorModel, LessonResult
from hitab.teach.session import Session


def _teach(tmp: Path, name: str, errors: ErrorModel, seed: int,
           **protocol: Any) -> tuple[LessonResult, list[tuple[str, str, int, str]]]:
    """The servo scenario's first lesson taught under ``errors``; its result and every example recorded."""
    sc = scenario("servo")
    lesson = sc.curriculum[0]
    with Session(Project.open(tmp / f"{name}.hitab"), sc.make_world(seed), basics=sc.library(), seed=seed) as s:
        result = Demonstrator(sc, seed=seed, errors=errors, rounds=6, **protocol).teach_lesson(s, lesson)
        exs = [(e.from_state, e.to_state, e.tick, e.kind.value) for e in s.project.examples(lesson.name)]
    return result, exs


def test_the_same_seed_gives_the_same_presses_and_another_seed_other_ones(tmp_path: Path) -> None:
    sloppy = ErrorModel(delay=(1, 6), wrong_key=0.3, missed=0.3)
    a, ea = _teach(tmp_path, "a", sloppy, 4)
    b, eb = _teach(tmp_path, "b", sloppy, 4)
    assert ea == eb and a.as_dict() | {"seconds": 0} == b.as_dict() | {"seconds": 0}
    c, ec = _teach(tmp_path, "c", sloppy, 5)
    assert ec != ea
    assert a.mistakes + c.mistakes > 0  # 30% wrong keys over two teachings: some wrong state was pressed


def test_presses_come_late_and_wrong_keys_lead_elsewhere(tmp_path: Path) -> None:
    clean, e0 = _teach(tmp_path, "clean", ErrorModel(), 2)
    late, e1 = _teach(tmp_path, "late", ErrorModel(delay=(4, 4)), 2)
    assert clean.mistakes == late.mistakes == clean.missed == late.missed == 0
    # The first press of the first episode comes exactly 4 ticks after the moment it was needed.
    first0 = next(t for f, _, t, k in e0 if k == ExampleKind.DEMONSTRATION.value)
    first1 = next(t for f, _, t, k in e1 if k == ExampleKind.DEMONSTRATION.value)
    assert first1 == first0 + 4
    wrong, e2 = _teach(tmp_path, "wrong", ErrorModel(wrong_key=1.0), 2)
    assert wrong.mistakes > 0
    # approach_ball's policy never goes from start to done; a wrong key does.
    assert any(f == "start" and to == "done" for f, to, _, k in e2 if k != ExampleKind.DEFAULT.value)


def test_missed_corrections_are_counted_and_the_agent_is_left_alone(tmp_path: Path) -> None:
    r, exs = _teach(tmp_path, "missed", ErrorModel(missed=1.0), 3, patience=0)  # every disagreement noticed
    assert r.corrections == 0 and r.missed > 0
    assert all(k != ExampleKind.CORRECTION.value for *_, k in exs)


def test_error_models_are_checked_and_named() -> None:
    assert ErrorModel.named("none") == ErrorModel() and not ErrorModel().errs
    assert ErrorModel.named("novice") is NOVICE and NOVICE.errs
    with pytest.raises(ValueError, match="unknown error model 'expert'"):
        ErrorModel.named("expert")
    with pytest.raises(ValueError, match="delay must be two ticks"):
        ErrorModel(delay=(3, 1))
    with pytest.raises(ValueError, match="'wrong_key' must be a probability"):
        ErrorModel(wrong_key=2.0)
    with pytest.raises(ValueError, match="not both"):
        Demonstrator(scenario("servo"), mistakes=0.1, errors=ErrorModel(wrong_key=0.1))
    with pytest.raises(ValueError, match="'total_budget' must be at least 1"):
        Demonstrator(scenario("servo"), total_budget=0)


def test_a_late_press_lands_even_when_the_need_has_passed(tmp_path: Path) -> None:
    """A reaction under way is not taken back: the key meant at tick 10 is pressed at tick 10 + delay."""
    from dataclasses import replace

    sc = scenario("servo")
    lesson = sc.curriculum[0]
    other = next(s for s in lesson.hfa.state_names if s not in ("start", "done", "failed"))

    def blink(view):  # type: ignore[no-untyped-def]
        return other if view.tick == 10 else view.state  # wanted for one tick only

    lesson = replace(lesson, policy=blink)
    for delay, tick in [((0, 0), 10), ((5, 5), 15)]:
        with Session(Project.open(tmp_path / f"d{delay[0]}.hitab"), sc.make_world(1), basics=sc.library(), seed=1) as s:
            Demonstrator(sc, seed=1, errors=ErrorModel(delay=delay), train_episodes=1, rounds=1).teach_lesson(s, lesson)
            demos = [(e.from_state, e.to_state, e.tick) for e in s.project.examples(lesson.name)
                     if e.kind is ExampleKind.DEMONSTRATION]
        assert demos == [("start", other, tick)], delay

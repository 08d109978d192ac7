"""Corrections at the level at fault: recorded in the sub-HFA at fault while its parent is tested, proposed with
the reason, undone across levels; the entries where parents start a sub-HFA (``servo_goto`` has the hierarchy)."""

from __future__ import annotations

from pathlib import Path

import pytest
from servo_goto import B, D, rate, servo_session, until_goto_started_wrong

from hitab.errors import SessionError
from hitab.model.examples import Example, ExampleKind, ExampleStatus
from hitab.scenarios import scenario
from hitab.store.project import Project
from hitab.teach.levels import decides, started_here
from hitab.teach.session import Mode, Session


def test_a_correction_of_gotos_start_while_testing_servo_lands_in_goto_and_fixes_it(tmp_path: Path) -> None:
    sc, s = servo_session(tmp_path)
    before = rate(sc, s)
    assert before <= 0.3  # the ball is lost at the edge of the view, again and again
    name, features, chose, _ = until_goto_started_wrong(s)
    assert (name, chose) == ("goto", "right") and features[B] > 0.25  # the ball is to the left
    version = s.project.definition_history("goto")[-1].version
    recorded = s.correct("left", level=2, at_start=True)
    # In goto's start, with what goto saw as approach_ball entered it, from servo's lesson.
    main = recorded[0]
    assert (main.hfa, main.from_state, main.to_state, main.kind) == ("goto", "start", "left", ExampleKind.CORRECTION)
    assert main.lesson == "servo" and main.features == features and set(main.features) == {D, B}
    assert recorded[1].kind is ExampleKind.DEFAULT and recorded[1].from_state == "left"
    assert s.project.examples("servo") == [] and s.mode is Mode.TRAINING
    # goto was relearned and saved as a new version; every user runs it at once.
    assert s.project.definition_history("goto")[-1].version > version
    assert decides(s.library, "goto", "start", features) == "left"
    assert s.runtime.stack(s.agent)[2] == ("goto", "left")
    assert rate(sc, s) >= before + 0.3


def test_the_same_correction_kept_at_the_parent_fixes_nothing(tmp_path: Path) -> None:
    sc, s = servo_session(tmp_path)
    before = rate(sc, s)
    _, features, _, _ = until_goto_started_wrong(s)
    s.correct("approach")  # at servo's own level: it was approaching, and should
    s.testing()
    assert next((e.hfa, e.from_state, e.to_state) for e in s.project.examples("servo")) == (
        "servo", "approach", "approach")
    assert decides(s.library, "goto", "start", features) == "right"
    assert rate(sc, s) == before



def test_undo_and_redo_of_a_correction_made_at_another_level(tmp_path: Path) -> None:
    _, s = servo_session(tmp_path)
    _, features, _, _ = until_goto_started_wrong(s)
    pair = s.correct("left", level=2, at_start=True)
    undone = s.undo()  # from servo's lesson: the last pair recorded in it went to goto
    assert [e.id for e in undone] == [e.id for e in pair] and {e.status for e in undone} == {ExampleStatus.UNDONE}
    assert decides(s.library, "goto", "start", features) == "right"  # goto relearned without it
    with pytest.raises(SessionError, match="nothing to undo"):
        s.undo()  # servo's lesson has nothing else; goto's own examples are goto's lesson's
    assert [e.status for e in s.redo()] == [ExampleStatus.ACTIVE] * 2
    assert decides(s.library, "goto", "start", features) == "left"
    # Undo in goto's own lesson takes back goto's own last pair, not the one from servo's lesson.
    s.stop_training()
    s.train("goto", {"T": "ball"})
    last = s.undo()
    assert last[0].lesson is None and last[0].id not in {e.id for e in pair}


def test_a_level_that_runs_nothing_or_a_start_long_past_is_refused(tmp_path: Path) -> None:
    _, s = servo_session(tmp_path)
    s.train("servo")
    s.testing()
    s.step()
    with pytest.raises(SessionError, match="nothing runs at level 3"):
        s.correct("left", level=3)
    for _ in range(100):  # servo started at the first tick, longer ago than the trace remembers
        s.step()
    with pytest.raises(SessionError, match="has not just started"):
        s.correct("approach", level=0, at_start=True)
    with pytest.raises(SessionError, match="level must be a depth"):
        s.correct("approach", level=-1)



def test_entries_are_kept_where_parents_start_a_sub_hfa_and_an_episode_starts_there(tmp_path: Path) -> None:
    _, s = servo_session(tmp_path)
    s.train("servo")
    s.testing()
    for _ in range(200):
        s.step()
    entries = s.entries("goto")
    assert entries and all(e.parent == "approach_ball" and e.level == 2 and e.lesson == "servo" for e in entries)
    assert all(dict(e.bindings) == {"T": "ball"} and set(e.features) == {D, B} for e in entries)
    assert s.entries("approach_ball")[0].parent == "servo" and s.entries("approach_ball")[0].level == 1
    e = entries[-1]
    x0 = float(e.world.x[0])  # type: ignore[attr-defined]
    s.stop_training()
    s.train("servo")
    with pytest.raises(SessionError, match="the entry is of 'goto'; the trained HFA is 'servo'"):
        s.use_entry(e)
    s.stop_training()
    s.train("goto", {"T": "nearest(ball)"})
    s.use_entry(e)
    assert s.bindings == {"T": "ball"} and s.world.tick == e.tick and float(s.world.x[0]) == x0  # type: ignore[attr-defined]
    assert s.runtime.stack(s.agent) == [("goto", "start")]
    assert s.runtime.features(s.agent) == pytest.approx(dict(e.features))
    # The entry's world is copied: stepping this episode leaves the entry as it was.
    s.testing()
    s.step(5)
    assert float(e.world.x[0]) == x0 and e.world.tick == e.tick  # type: ignore[attr-defined]



def test_the_level_at_fault_is_proposed_for_a_flag_raised_too_early_and_accepted(tmp_path: Path) -> None:
    """servo (basic): approach_ball raises done as soon as the ball is in view; servo stops far from it."""
    sc = scenario("servo")
    approach, servo = sc.curriculum
    vis = "visible(ball)"
    with Session(Project.open(tmp_path / "p.hitab"), sc.make_world(2), basics=sc.library(), seed=0) as s:
        for lesson, rows in [
            (approach, [("start", "search", {vis: 0.0, "done": 0.0}), ("start", "search", {vis: 0.0, "done": 0.0}),
                        ("start", "approach", {vis: 1.0, "done": 0.0}), ("start", "approach", {vis: 1.0, "done": 0.0}),
                        ("search", "approach", {vis: 1.0, "done": 0.0}), ("search", "approach", {vis: 1.0, "done": 0.0}),
                        ("search", "search", {vis: 0.0, "done": 0.0}), ("search", "search", {vis: 0.0, "done": 0.0}),
                        ("approach", "done", {vis: 1.0, "done": 0.0}), ("approach", "done", {vis: 1.0, "done": 0.0}),
                        ("approach", "search", {vis: 0.0, "done": 0.0}),
                        ("approach", "search", {vis: 0.0, "done": 0.0})]),
            (servo, [("start", "approach", {"done": 0.0}), ("approach", "stop", {"done": 1.0}),
                     ("approach", "stop", {"done": 1.0}), ("approach", "approach", {"done": 0.0}),
                     ("approach", "approach", {"done": 0.0})]),
        ]:
            h = lesson.hfa
            s.new_hfa(h.name, h.states, h.features)
            s.project.add_examples([Example(h.name, a, b, f) for a, b, f in rows])
            s.save()
            s.stop_training()
        s.train("servo")
        s.testing()
        for _ in range(300):
            if s.next_state() == "stop":
                break
            s.step()
        assert s.next_state() == "stop" and s.runtime.features(s.agent)["done"] == 1.0
        p = s.propose_level("approach")  # it should go on approaching
        assert (p.level, p.hfa, p.state, p.kind) == (1, "approach_ball", "approach", "flag-too-early")
        assert "approach_ball raised done at tick" in p.why and p.to_json()["level"] == 1
        assert s.propose_level("stop").kind == "own-transition" and s.propose_level("stop").level == 0
        raised_at = [t for t in s.trace.ticks for c in t.changes if c[1:] == ("approach_ball", "approach", "done")][-1]
        recorded = s.correct(p.state, level=p.level)
        main = recorded[0]
        # The move into done is blamed: approach_ball should have stayed, at what it saw then.
        assert (main.hfa, main.from_state, main.to_state, main.lesson) == ("approach_ball", "approach", "approach",
                                                                            "servo")
        assert main.features == raised_at.features[1] and len(recorded) == 1  # a stay has no default example
        assert s.project.examples("servo", kinds=(ExampleKind.CORRECTION,)) == []


def test_how_a_sub_hfa_started_is_its_last_run_since_its_parent_entered_it_again(tmp_path: Path) -> None:
    _, s = servo_session(tmp_path)
    sc = scenario("servo", "atomic")
    s.train("servo")
    s.testing()
    for seed in range(1, 20):
        s.use_world(sc.make_world(seed), seed=seed)
        for _ in range(200):
            s.step()
            runs = [e for e in s.entries("goto") if e.episode == s.episode]
            got = started_here(s, 2)
            if len(runs) >= 2 and got is not None:
                # The flip-flop: approach_ball entered goto again; its start is the last one, at what that entry saw.
                assert got[3] == runs[-1].tick and got[1] == dict(runs[-1].features)
                return
    raise AssertionError("goto was never entered twice in one episode")

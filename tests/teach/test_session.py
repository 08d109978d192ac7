"""The teaching loop through Session calls only, on the reference world, as a person would drive it."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import hitab.model as m
from hitab.errors import SessionError
from hitab.model.examples import ExampleKind, ExampleStatus
from hitab.store.project import Project
from hitab.teach import Mode, Session


def open_session(path: Path, n: int = 1, start: float = 5.0, **kw: object) -> Session:
    world = m.LineWorld(n, start=[start] * n)
    return Session(Project.open(path), world, basics="line", **kw)  # type: ignore[arg-type]


def bounce(lo: float, hi: float) -> Callable[[str, float], str]:
    """The demonstrator's idea of 'bounce between lo and hi', from what it sees (state, position)."""

    def want(state: str, x: float) -> str:
        if state in ("start", "left") and x <= lo:
            return "right"
        if state in ("start", "right") and x >= hi:
            return "left"
        return "right" if state == "start" else state

    return want


def teach(s: Session, want: Callable[[str, float], str], *, train_ticks: int = 30, rounds: int = 12,
          test_ticks: int = 40) -> int:
    """Demonstrate, then test and correct until a whole round passes without a correction."""
    world = s.world
    assert isinstance(world, m.LineWorld)
    for _ in range(train_ticks):
        w = want(s.state(), world.pos[s.agent])
        if w != s.state():
            s.choose(w)
        s.step()
    for r in range(rounds):
        s.testing()
        clean = True
        for _ in range(test_ticks):
            # Watch what the agent is about to do; correct it before it does the wrong thing.
            w = want(s.state(), world.pos[s.agent])
            if w != s.next_state():
                s.correct(w)
                clean = False
                s.testing()
            s.step()
        if clean:
            return r
    raise AssertionError(f"not learned after {rounds} rounds")


def test_a_small_hfa_trained_through_session_behaves_as_demonstrated(tmp_path: Path) -> None:
    s = open_session(tmp_path / "p.hitab")
    s.new_hfa("bounce", ["left", "right"], ["position"])
    assert s.mode is Mode.TRAINING and s.state() == "start"
    teach(s, bounce(2, 8))
    assert s.mode is Mode.TESTING
    world = s.world
    assert isinstance(world, m.LineWorld)
    xs = []
    for _ in range(40):
        s.step()
        xs.append(world.pos[0])
    # On its own it turns at both ends and nowhere else.
    assert min(xs) == 2 and max(xs) == 8
    turns = [xs[i] for i in range(1, len(xs) - 1) if (xs[i] - xs[i - 1]) * (xs[i + 1] - xs[i]) < 0]
    assert set(turns) <= {2.0, 8.0} and len(turns) >= 4


def test_corrections_change_the_learned_behaviour(tmp_path: Path) -> None:
    s = open_session(tmp_path / "p.hitab")
    s.new_hfa("bounce", ["left", "right"], ["position"])
    teach(s, bounce(2, 8))
    n_before = len(s.examples())
    teach(s, bounce(2, 5), train_ticks=0)  # the demonstrator changes its mind: turn at 5, by corrections only
    corrections = [e for e in s.examples() if e.kind is ExampleKind.CORRECTION]
    assert corrections and len(s.examples()) > n_before
    world = s.world
    assert isinstance(world, m.LineWorld)
    xs = []
    for _ in range(30):
        s.step()
        xs.append(world.pos[0])
    assert max(xs) == 5 and min(xs) == 2


def test_choose_records_the_transition_and_its_default(tmp_path: Path) -> None:
    s = open_session(tmp_path / "p.hitab")
    s.new_hfa("bounce", ["left", "right"], ["position"])
    recorded = s.choose("right")
    assert [(e.from_state, e.to_state, e.kind) for e in recorded] == [
        ("start", "right", ExampleKind.DEMONSTRATION), ("right", "right", ExampleKind.DEFAULT)]
    assert recorded[0].features == {"position": 5.0} and recorded[0].pair == recorded[1].pair
    assert s.state() == "right"  # moved at once, not at the next tick
    stored = s.project.examples("bounce")
    assert [e.id for e in stored] == [e.id for e in recorded]


def test_undo_removes_exactly_the_last_pair_and_redo_restores_it(tmp_path: Path) -> None:
    s = open_session(tmp_path / "p.hitab")
    s.new_hfa("bounce", ["left", "right"], ["position"])
    s.choose("right")
    s.step(2)
    second = s.choose("left")
    s.step(1)
    third = s.choose("right")
    assert s.state() == "right"
    undone = s.undo()
    assert sorted(e.id for e in undone) == sorted(e.id for e in third)
    assert s.state() == "left"  # back where the undone choice found it
    active = s.project.examples("bounce")
    assert len(active) == 4 and all(e.id not in {x.id for x in third} for e in active)
    assert {s.project.example(e.id).status for e in third if e.id} == {ExampleStatus.UNDONE}
    s.undo()
    assert s.state() == "right" and len(s.project.examples("bounce")) == 2
    s.redo()
    assert s.state() == "left" and {e.id for e in s.project.examples("bounce")} >= {e.id for e in second}
    s.choose("right")  # a new example: the redo stack is gone
    with pytest.raises(SessionError, match="nothing to redo"):
        s.redo()
    assert s.project.count("bounce", statuses=None) == 8  # nothing was destroyed


def test_relearning_after_one_correction_touches_only_that_state(tmp_path: Path) -> None:
    s = open_session(tmp_path / "p.hitab")
    s.new_hfa("bounce", ["left", "right"], ["position"])
    teach(s, bounce(2, 8))
    report = s.testing()
    assert report.learned == [] and set(report.unchanged) == {"start", "left", "right"}
    s.correct("left" if s.state() == "right" else "right")
    changed = s.project.examples("bounce")[-2:]
    touched = {e.from_state for e in changed}
    report = s.testing()
    assert set(report.learned) | set(report.staying) == touched
    assert set(report.unchanged) == {"start", "left", "right"} - touched


def test_saved_hfa_is_a_state_of_a_second_hfa_and_both_run(tmp_path: Path) -> None:
    s = open_session(tmp_path / "p.hitab", start=6.0)
    # fetch: go to beacon a, then done (flags come from goto's done)
    s.new_hfa("fetch_a", [("go", "goto", {"T": "a"}), "done"], ["done"])
    s.choose("go")
    for _ in range(20):
        s.step()
        if s.runtime.features(0)["done"]:
            s.choose("done")
            s.choose("go")
    s.testing()
    saved = s.save("fetch", parameters={"a": "T"})
    assert saved.parameters == ("T",) and saved.state("go").bindings == {"T": m.Param("T")}
    assert "fetch_a" not in s.library and s.hfa == "fetch" and s.bindings == {"T": "a"}
    assert {e.hfa for e in s.project.examples()} == {"fetch"}
    assert s.project.count("fetch_a", statuses=None) > 0  # the originals stay in the file
    # A second HFA uses the saved one twice, with different targets.
    s.new_hfa("tour", [("to_a", "fetch", {"T": "a"}), ("to_b", "fetch", {"T": "b"})], ["done"])
    world = s.world
    assert isinstance(world, m.LineWorld)
    s.choose("to_a")
    for _ in range(60):
        s.step()
        if s.runtime.features(0)["done"]:
            s.choose("to_b" if s.state() == "to_a" else "to_a")
    s.testing()
    xs = []
    for _ in range(40):
        s.step()
        xs.append(world.pos[0])
    assert min(xs) == 2 and max(xs) == 8  # the tour runs fetch(a) and fetch(b) in turn on its own
    stack_levels = {len(s.runtime.stack(0)) for _ in range(1) for __ in [s.step()]}
    assert stack_levels == {2}


def test_a_project_reopened_has_the_library_and_learned_functions(tmp_path: Path) -> None:
    p = tmp_path / "p.hitab"
    s = open_session(p)
    s.new_hfa("bounce", ["left", "right"], ["position"])
    teach(s, bounce(2, 8))
    s.save()
    before = m.library_to_json(s.library)
    s.close()
    s2 = open_session(p)
    assert m.library_to_json(s2.library) == before
    s2.train("bounce")
    report = s2.testing()
    assert report.learned == []  # nothing changed: nothing relearned
    world = s2.world
    assert isinstance(world, m.LineWorld)
    xs = []
    for _ in range(30):
        s2.step()
        xs.append(world.pos[0])
    assert min(xs) == 2 and max(xs) == 8


def test_other_agents_keep_running_while_one_is_trained(tmp_path: Path) -> None:
    s = open_session(tmp_path / "p.hitab", n=3)
    s.new_hfa("bounce", ["left", "right"], ["position"])
    s.assign([1, 2], "right")
    s.step(2)
    world = s.world
    assert isinstance(world, m.LineWorld)
    assert list(world.pos) == [5.0, 7.0, 7.0]  # agent 0 held at start; the others run
    s.select_agent(2)
    assert s.runtime.behaviour_of(2) == "bounce" and s.state() == "start"
    assert s.runtime.behaviour_of(0) == "bounce"


def test_commands_out_of_order_are_refused(tmp_path: Path) -> None:
    s = open_session(tmp_path / "p.hitab")
    with pytest.raises(SessionError, match="no HFA is being trained"):
        s.choose("left")
    s.new_hfa("bounce", ["left", "right"], ["position"])
    with pytest.raises(SessionError, match="nothing to undo"):
        s.undo()
    s.choose("right")
    s.testing()
    with pytest.raises(SessionError, match="choose\\(\\) works in training mode"):
        s.choose("left")
    with pytest.raises(SessionError, match="already in the library"):
        s.new_hfa("bounce", ["left"])


def test_events_for_a_live_view(tmp_path: Path) -> None:
    from hitab.teach import ExamplesRecorded, Learned, ModeChanged

    s = open_session(tmp_path / "p.hitab")
    seen: list[object] = []
    s.subscribe(seen.append)
    s.new_hfa("bounce", ["left", "right"], ["position"])
    s.choose("right")
    s.testing()
    kinds = [type(e).__name__ for e in seen]
    assert "ExamplesRecorded" in kinds and "StateChanged" in kinds and "Learned" in kinds and "ModeChanged" in kinds
    rec = next(e for e in seen if isinstance(e, ExamplesRecorded))
    assert rec.describe() == "recorded start → right"
    assert next(e for e in seen if isinstance(e, ModeChanged)).mode is Mode.TESTING
    assert next(e for e in seen if isinstance(e, Learned)).report.hfa == "bounce"


def test_classifier_chosen_per_hfa(tmp_path: Path) -> None:
    s = open_session(tmp_path / "p.hitab")
    s.new_hfa("bounce", ["left", "right"], ["position"], classifier="knn")
    teach(s, bounce(2, 8), rounds=20)
    doc = s.project.learned("bounce")["right"][0]
    assert doc["classifier"]["classifier"] == "knn"
    assert np.isfinite(s.world.compute("position", np.array([0]), {})).all()


def test_save_is_one_transaction_a_failure_half_way_leaves_the_file_as_it_was(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    s = open_session(tmp_path / "p.hitab", start=6.0)
    s.new_hfa("fetch_a", [("go", "goto", {"T": "a"}), "done"], ["done"])
    s.choose("go")
    for _ in range(6):
        s.step()
    s.choose("done")
    p = s.project
    before = (p.definitions(), [(e.id, e.status) for e in p.examples(statuses=None)], p.learned_digests("fetch_a"))

    def broken(name: str, doc: dict[str, object]) -> None:
        raise OSError("the disk went away")

    # Saving writes the learned functions, the carried-over examples, the statuses, then the definition:
    monkeypatch.setattr(p, "put_definition", broken)
    with pytest.raises(OSError, match="the disk went away"):
        s.save("fetch", parameters={"a": "T"})
    monkeypatch.undo()
    after = (p.definitions(), [(e.id, e.status) for e in p.examples(statuses=None)], p.learned_digests("fetch_a"))
    assert after == before
    with Project.open(tmp_path / "p.hitab", readonly=True) as again:
        assert again.count("fetch", statuses=None) == 0 and again.count("fetch_a") == len(before[1])


def test_listeners_see_every_tick_before_it_runs_and_every_end_before_it_happens(tmp_path: Path) -> None:
    """The recorder and the trace are built on these events alone: what they say must be so when they say it."""
    from hitab.teach import EpisodeEnding, EpisodeReset, Ticking

    s = open_session(tmp_path / "p.hitab", seed=3)
    world = s.world
    assert isinstance(world, m.LineWorld)
    seen: list[tuple[object, ...]] = []

    def listen(e: object) -> None:
        if isinstance(e, Ticking):
            # Before the tick: the runtime has not moved yet.
            assert e.tick == e.runtime.tick and e.runtime is s.runtime
            seen.append(("tick", e.tick, e.hfa, e.mode, e.episode, e.seed, e.runtime.state_of(e.agent)))
        elif isinstance(e, EpisodeEnding):
            seen.append(("ending", e.episode, e.runtime.behaviour_of(e.agent), e.runtime.features(e.agent)))
        elif isinstance(e, EpisodeReset):
            seen.append(("reset", e.episode, e.seed))

    s.subscribe(listen)
    s.step()
    s.new_hfa("bounce", ["left", "right"], ["position"])
    s.choose("right")
    s.step(2)
    s.testing()
    s.step()
    s.reset(seed=7)
    s.step()
    s.close()
    assert seen == [
        ("tick", 0, None, Mode.TRAINING, 0, 3, "idle"),
        ("ending", 0, "idle", {}),  # training begins: what the agent did until now ends
        ("tick", 1, "bounce", Mode.TRAINING, 0, 3, "right"),
        ("tick", 2, "bounce", Mode.TRAINING, 0, 3, "right"),
        ("tick", 3, "bounce", Mode.TESTING, 0, 3, "right"),
        ("ending", 0, "bounce", {"position": 8.0}),  # read before the world is reset
        ("reset", 1, 7),
        ("tick", 0, "bounce", Mode.TESTING, 1, 7, "start"),
        ("ending", 1, "bounce", {"position": world.pos[0]}),  # the session closes
    ]


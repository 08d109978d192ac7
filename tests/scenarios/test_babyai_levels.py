"""BabyAI's PutNextLocal and GoToSeq levels, and the walks that make the bot's choices readable: put_next taught
from pick_up, a sequence reusing goto per step, the map of what the agent has seen, and going round in circles."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hitab.adapters.babyai import ACTIONS, CIRCLE, NO_WAY, BabyAIWorld, parse_mission
from hitab.cli import main
from hitab.errors import WorldError
from hitab.model.params import Param
from hitab.scenarios import scenario
from hitab.scenarios.babyai import BabyAIScenario
from hitab.scenarios.base import evaluate
from hitab.teach.demo import run_demo

_INDEX = {a.name: float(a.action) for a in ACTIONS}  # type: ignore[arg-type]


def _bot_step(w: BabyAIWorld) -> list[str]:
    acts = [w.bot_action(c) for c in range(w.copies)]
    w.apply(np.array([[_INDEX[a]] for a in acts]))
    return acts


def _beside(p: tuple[int, int], q: tuple[int, int]) -> bool:
    return abs(p[0] - q[0]) + abs(p[1] - q[1]) == 1


def test_put_next_features_agree_with_minigrid_as_the_bot_plays() -> None:
    w = BabyAIWorld("PutNextLocal", copies=4)
    w.reset(7)
    a = np.arange(4)
    ab = {"A": "mission(A)", "B": "mission(B)"}
    dropped_by = 0
    for _ in range(60):
        near = w.compute("next_to", a, ab)
        beside = w.compute("front_beside", a, {"T": "mission(B)"})
        way = w.compute("drop_way", a, {"T": "mission(B)"})
        for c in range(4):
            u = w.envs[c].unwrapped
            moved = [tuple(o.cur_pos) for o in u.instrs.desc_move.obj_set if o is not u.carrying]
            fixed = [tuple(o.cur_pos) for o in u.instrs.desc_fixed.obj_set]
            assert bool(near[c]) == any(_beside(m, f) for m in moved for f in fixed)
            front = tuple(int(v) for v in u.front_pos)
            assert bool(beside[c]) == (u.grid.get(*front) is None and any(_beside(front, f) for f in fixed))
            if bool(beside[c]):
                assert way[c] == 0  # standing there, facing it: no turn
        acts = _bot_step(w)
        for c in range(4):
            if acts[c] == "drop" and not w.episode_over[c]:
                pytest.fail("the bot dropped A and the level did not end")
            dropped_by += acts[c] == "drop" and bool(beside[c])
    assert dropped_by == 4 and w.succeeded.all()  # every bot dropped A where front_beside(B) said, and succeeded


def test_way_is_in_quarter_turns_right_and_remembers_what_was_seen() -> None:
    w = BabyAIWorld("GoToObj", copies=8)
    w.reset(3)
    a = np.arange(8)
    t = {"T": "mission(T)"}
    checked = 0
    for _ in range(30):
        way, facing = (w.compute(f, a, t) for f in ("way", "facing"))
        acts = [w.bot_action(c) for c in range(8)]
        for c in range(8):
            if w.episode_over[c] or facing[c] or way[c] == NO_WAY:
                continue
            # The bot's move follows the walk: straight on 0, a quarter turn right 1, behind 2, left 3.
            want = {0.0: {"forward"}, 1.0: {"right"}, 2.0: {"left", "right"}, 3.0: {"left"}}[float(way[c])]
            assert acts[c] in want, (c, way[c], acts[c])
            checked += 1
        w.apply(np.array([[_INDEX[x]] for x in acts]))
    assert checked > 20
    # Turned away from a target it saw, the agent still knows the way back to it.
    w = BabyAIWorld("GoToObj", copies=1)
    w.reset(5)
    while not w.compute("seen", np.array([0]), t)[0]:
        w.apply(np.array([[_INDEX["left"]]]))
    w.apply(np.array([[_INDEX["left"]]]))
    w.apply(np.array([[_INDEX["left"]]]))
    one = np.array([0])
    if not w.compute("facing", one, t)[0]:
        assert w.compute("way", one, t)[0] != NO_WAY and w.compute("steps", one, t)[0] >= 0


def test_exploring_what_is_not_yet_seen_finds_every_target() -> None:
    # The features' own rules (the oracle): the walk to the target over the map seen so far, else to face the
    # nearest cell not yet seen. Without the map (the view alone, turning on the spot) GoToLocal reached 0.92.
    for level, episodes in (("GoToLocal", 60), ("PutNextLocal", 30), ("GoToSeqS5R2", 20)):
        ev = evaluate(scenario(f"gymnasium:BabyAI-{level}-v0"), episodes=episodes, first_seed=4242, batch=episodes)
        assert ev.rate >= 0.97, (level, ev.rate)
    w = BabyAIWorld("GoToLocal", copies=1)
    w.reset(2)
    assert w.compute("explore_way", np.array([0]), {})[0] in (1.0, 2.0, 3.0)  # what is behind it is not seen yet


def test_going_round_in_circles_is_trouble_and_the_bot_never_is() -> None:
    w = BabyAIWorld("GoToLocal", copies=2)
    w.reset(1)
    for k in range(CIRCLE):
        assert not w.trouble(np.array([0, 1])).any()
        w.apply(np.array([[_INDEX["left"]], [_INDEX["right"] if k % 2 else _INDEX["left"]]]))
    assert w.trouble(np.array([0, 1])).all()
    u = w.envs[0].unwrapped
    while u.grid.get(*u.front_pos) is not None:
        w.apply(np.array([[_INDEX["left"]], [_INDEX["wait"]]]))
    w.apply(np.array([[_INDEX["forward"]], [_INDEX["wait"]]]))
    assert not w.trouble(np.array([0]))[0]  # it moved on
    for level in ("GoToLocal", "PutNextLocal", "GoToSeqS5R2"):
        w = BabyAIWorld(level, copies=6)
        w.reset(9)
        for _ in range(int(w.episode_limit or 100)):
            _bot_step(w)
            assert not w.trouble(np.arange(6)).any(), level
            if w.episode_over.all():
                break
        assert w.succeeded.all(), level


def test_a_sequence_binds_each_step_and_counts_the_steps_done() -> None:
    m = parse_mission("go to a ball and go to the red box, then go to a blue key after you go to a door")
    assert [m.target(k, "T") for k in range(1, 6)] == ["ball", "red_box", "door", "blue_key", None]
    w = BabyAIWorld("GoToSeqS5R2", copies=6, verbs=("goto",))
    w.reset(4)
    a = np.arange(6)
    counts = w.compute("mission_steps", a, {})
    assert list(counts) == [len(m.steps) for m in w.missions] and counts.max() > 1
    done_before = np.zeros(6)
    for _ in range(int(w.episode_limit or 200)):
        k = w.compute("steps_done", a, {})
        assert (k >= done_before).all() and (k <= counts).all()
        done_before = k
        for c in range(6):
            if k[c] < counts[c]:
                nxt = "mission(T)" if k[c] == 0 else f"mission{int(k[c]) + 1}(T)"
                assert w.resolve(c, nxt) == w.missions[c].steps[int(k[c])].bindings["T"]
        _bot_step(w)
        if w.episode_over.all():
            break
    # Every mission accomplished; the steps counted in their order (BabyAI lets the two sides of an 'and' be done
    # either way round, so the env may call it done while a step passed on the way is not counted).
    assert w.succeeded.all() and (w.compute("steps_done", a, {}) >= counts - 1).all()
    with pytest.raises(WorldError, match=r"BabyAI mission 'go to .*' is not one hitab's GoToSeqS5R2 curriculum can do"):
        BabyAIWorld("GoToSeqS5R2", copies=2, verbs=("pickup",)).reset(4)


def test_put_next_and_sequence_are_taught_from_the_lessons_below() -> None:
    sc = scenario("gymnasium:BabyAI-PutNextLocal-v0")
    assert isinstance(sc, BabyAIScenario)
    assert [les.name for les in sc.curriculum] == ["goto", "pick_up", "approach", "put_next"]
    put = sc.curriculum[-1].hfa
    assert put.state("pick_up").behaviour == "pick_up" and put.state("pick_up").bindings == {"T": Param("A")}
    assert put.state("approach").behaviour == "approach" and put.state("approach").bindings == {"T": Param("B")}
    assert put.parameters == ("A", "B") and sc.curriculum[-1].bindings == {"A": "mission(A)", "B": "mission(B)"}
    for spec in ("gymnasium:BabyAI-GoToSeq-v0", "gymnasium:BabyAI-GoToSeqS5R2-v0"):
        seq = scenario(spec)
        assert [les.name for les in seq.curriculum] == ["goto", "sequence"]
        h = seq.curriculum[-1].hfa
        assert [str(h.state(f"go{k}").bindings["T"]) for k in range(1, 5)] == [
            "mission(T)", "mission2(T)", "mission3(T)", "mission4(T)"]
        assert {h.state(f"go{k}").behaviour for k in range(1, 5)} == {"goto"}


def test_the_approach_lesson_asks_the_bot_for_that_part_of_its_plan_only() -> None:
    w = BabyAIWorld("PutNextLocal", copies=4, bot_goal="approach")
    w.reset(12)
    a = np.arange(4)
    b = {"T": "mission(B)"}
    for _ in range(40):
        there = w.compute("front_beside", a, b).astype(bool)
        acts = [w.bot_action(c) for c in range(4)]
        assert all(x == "wait" for x, t in zip(acts, there, strict=True) if t)  # there: the bot is done
        if there.all():
            break
        assert all(x in ("left", "right", "forward") for x, t in zip(acts, there, strict=True) if not t)
        w.apply(np.array([[_INDEX[x]] for x in acts]))
    assert there.all() and not w.compute("carrying", a, {}).any()
    with pytest.raises(WorldError, match="a BabyAI bot's goal is one of"):
        BabyAIWorld("GoToLocal", bot_goal="approach")


def test_hitab_run_runs_a_taught_task_bound_as_it_was_taught(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # pick_up(T) is the task of PickupLoc, taught with T bound to mission(T); hitab run binds it the same way.
    project = tmp_path / "pickup.hitab"
    run_demo("gymnasium:BabyAI-PickupLoc-v0", episodes=2, project=project, rounds=4)
    assert main(["run", str(project), "--episodes", "4", "--quiet"]) == 0
    assert "success" in capsys.readouterr().out


class _Readings:
    """Feature readings drawn at random for any column asked for, remembering which columns were asked for."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.rng = rng
        self.asked: set[str] = set()

    def get(self, key: str, default: float = 0.0) -> float:
        self.asked.add(key)
        return float(self.rng.integers(0, 5))


@pytest.mark.parametrize(("level", "lesson"), [("GoToLocal", "goto"), ("PutNextLocal", "approach")])
def test_a_motion_lesson_reads_what_its_demonstrator_decides_by_and_nothing_else(level: str, lesson: str) -> None:
    # goto read the view's offsets, the walk's length and the free cells around as well: in GoToSeqS5R2 its
    # trees split their few examples on those, never on way(T), and the taught sequence succeeded in 0.19.
    from hitab.scenarios.babyai import _by_features

    sc = scenario(f"gymnasium:BabyAI-{level}-v0")
    les = next(x for x in sc.curriculum if x.name == lesson)
    columns = {fu.column(sc.library().feature(fu.feature).parameters) for fu in les.hfa.features}
    rng = np.random.default_rng(0)
    asked: set[str] = set()
    for _ in range(400):
        f = _Readings(rng)
        _by_features(lesson, f, "T")  # type: ignore[arg-type]
        asked |= f.asked
    assert asked == columns, (sorted(asked), sorted(columns))


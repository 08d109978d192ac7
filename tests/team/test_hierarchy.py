"""Coordinators over agents, tick by tick: commands, inner HFAs, roles, membership, depth, size."""

from __future__ import annotations

import time

import numpy as np
import pytest
from teamlib import line_library, show

import hitab.model as m
import hitab.team as t
from hitab.errors import DefinitionError, WorldError


def test_a_coordinator_switches_every_child_at_once_while_their_own_hfas_go_on() -> None:
    lib = line_library()
    world = m.LineWorld(3, start=[5.0, 4.0, 7.0])
    team = t.Team(m.Runtime(lib, world, behaviour="idle"), [[0, 0, 0]])
    team.assign(1, [0], "boss")
    lines = []
    for _ in range(19):
        team.step()
        kids = " | ".join(f"x={world.pos[a]:g} {show(team, 0, a)}" for a in range(3))
        lines.append(f"{world.tick:>2} {show(team, 1, 0)} || {kids}")
    S, F = "shuttle", "fetch"
    expected = [
        # tick 1: boss leaves start for work; all three children start shuttle in the same tick
        f" 1 boss:work || x=4 {S}:to_a / {F}:go | x=3 {S}:to_a / {F}:go | x=6 {S}:to_a / {F}:go",
        f" 2 boss:work || x=3 {S}:to_a / {F}:go | x=2 {S}:to_a / {F}:go | x=5 {S}:to_a / {F}:go",
        f" 3 boss:work || x=2 {S}:to_a / {F}:go | x=2 {S}:to_a / {F}:go | x=4 {S}:to_a / {F}:go",
        f" 4 boss:work || x=2 {S}:to_a / {F}:go | x=2 {S}:to_a / {F}:start | x=3 {S}:to_a / {F}:go",
        # each child's shuttle moves on by its own learned transitions, at its own pace
        f" 5 boss:work || x=2 {S}:to_a / {F}:start | x=3 {S}:to_b / {F}:go | x=2 {S}:to_a / {F}:go",
        f" 6 boss:work || x=3 {S}:to_b / {F}:go | x=4 {S}:to_b / {F}:go | x=2 {S}:to_a / {F}:go",
        f" 7 boss:work || x=4 {S}:to_b / {F}:go | x=5 {S}:to_b / {F}:go | x=2 {S}:to_a / {F}:start",
        f" 8 boss:work || x=5 {S}:to_b / {F}:go | x=6 {S}:to_b / {F}:go | x=3 {S}:to_b / {F}:go",
        f" 9 boss:work || x=6 {S}:to_b / {F}:go | x=7 {S}:to_b / {F}:go | x=4 {S}:to_b / {F}:go",
        f"10 boss:work || x=7 {S}:to_b / {F}:go | x=8 {S}:to_b / {F}:go | x=5 {S}:to_b / {F}:go",
        # tick 11: the boss sees a child at b and recalls: all three go home in that tick, whatever they did
        f"11 boss:recall || x=6 {F}:go | x=7 {F}:go | x=4 {F}:go",
        f"12 boss:recall || x=5 {F}:go | x=6 {F}:go | x=3 {F}:go",
        f"13 boss:recall || x=4 {F}:go | x=5 {F}:go | x=2 {F}:go",
        f"14 boss:recall || x=3 {F}:go | x=4 {F}:go | x=1 {F}:go",
        f"15 boss:recall || x=2 {F}:go | x=3 {F}:go | x=0 {F}:go",
        f"16 boss:recall || x=1 {F}:go | x=2 {F}:go | x=0 {F}:go",
        # a commanded fetch reaches done and restarts inside: the child does not leave its command
        f"17 boss:recall || x=0 {F}:go | x=1 {F}:go | x=0 {F}:start",
        f"18 boss:recall || x=0 {F}:go | x=0 {F}:go | x=0 {F}:go",
        f"19 boss:work || x=1 {S}:to_a / {F}:go | x=1 {S}:to_a / {F}:go | x=1 {S}:to_a / {F}:go",
    ]
    assert lines == expected, "\n".join(lines)


def test_a_commanded_child_does_not_leave_its_command_by_its_own_top_level() -> None:
    lib = line_library()
    # A child whose own top-level HFA would leave fetch at once: under a command it stays in it.
    lib.add(m.HFA("restless", [m.State("one", "fetch", {"T": "a"}), m.State("two", "fetch", {"T": "b"})], ["done"],
                  transitions={"start": m.Rules([], otherwise="one"), "one": m.Rules([], otherwise="two"),
                               "two": m.Rules([], otherwise="one")}))
    world = m.LineWorld(2, start=[5.0, 5.0])
    team = t.Team(m.Runtime(lib, world, behaviour="idle"), [[0, 0]])
    team.assign(0, [0, 1], "restless")
    team.step()
    assert [show(team, 0, a) for a in range(2)] == ["restless:one / fetch:go"] * 2
    team.step()
    assert [show(team, 0, a) for a in range(2)] == ["restless:two / fetch:go"] * 2
    team.assign(1, [0], "fetch", {"T": "home"})  # the coordinator itself runs a command: fetch(home)
    for _ in range(8):
        team.step()
        assert team.layer(0).stack(0)[0] == ("_team_run__fetch", "run")
    assert world.pos.tolist() == [0.0, 0.0]


def test_a_heterogeneous_team_runs_different_hfas_under_one_coordinator() -> None:
    lib = line_library()
    lib.add_feature(t.all_of("scouts_at_b", "at", {"T": "b"}, role="scout"))
    lib.add(m.HFA("mixed", [
        m.State("split", "idle", roles={"scout": ("fetch", {"T": "b"}), "worker": "shuttle"}),
        m.State("home", "fetch", {"T": "home"}),
    ], ["scouts_at_b"], transitions={
        "start": m.Rules([], otherwise="split"), "split": m.Rules([("scouts_at_b", "home")])}))
    world = m.LineWorld(3, start=[5.0, 5.0, 5.0])
    team = t.Team(m.Runtime(lib, world, behaviour="idle"), [[0, 0, 0]], roles={0: ["scout", "worker", "worker"]})
    team.assign(1, [0], "mixed")
    lines = []
    for _ in range(5):
        team.step()
        lines.append(f"{world.tick} {show(team, 1, 0)} || " + " | ".join(
            f"{team.role_of(0, a)} x={world.pos[a]:g} {show(team, 0, a)}" for a in range(3)))
    expected = [
        "1 mixed:split || scout x=6 fetch:go | worker x=4 shuttle:to_a / fetch:go | worker x=4 shuttle:to_a / fetch:go",
        "2 mixed:split || scout x=7 fetch:go | worker x=3 shuttle:to_a / fetch:go | worker x=3 shuttle:to_a / fetch:go",
        "3 mixed:split || scout x=8 fetch:go | worker x=2 shuttle:to_a / fetch:go | worker x=2 shuttle:to_a / fetch:go",
        # the scout is at b (the role's aggregate reads it next tick); the workers' shuttle goes on inside
        "4 mixed:home || scout x=7 fetch:go | worker x=1 fetch:go | worker x=1 fetch:go",
        "5 mixed:home || scout x=6 fetch:go | worker x=0 fetch:go | worker x=0 fetch:go",
    ]
    assert lines == expected, "\n".join(lines)


def test_aggregates_follow_a_change_of_membership_at_once() -> None:
    lib = line_library()
    lib.add_feature(t.size("n"))
    lib.add_feature(t.mean("mean_x", "position"))
    lib.add_feature(t.count("n_at_home", "at", {"T": "home"}))
    lib.add(m.HFA("watch", [m.State("wait", "idle")], ["n", "mean_x", "n_at_home"],
                  transitions={"start": m.Rules([], otherwise="wait")}))
    world = m.LineWorld(4, start=[0.0, 2.0, 8.0, 10.0])
    team = t.Team(m.Runtime(lib, world, behaviour="idle"), [[0, 0, 1, 1]])
    team.assign(1, [0, 1], "watch")
    up = team.layer(1)
    assert (up.features(0), up.features(1)) == (
        {"n": 2.0, "mean_x": 1.0, "n_at_home": 1.0}, {"n": 2.0, "mean_x": 9.0, "n_at_home": 0.0})
    team.move(0, [0], 1)
    assert (up.features(0), up.features(1)) == (
        {"n": 1.0, "mean_x": 2.0, "n_at_home": 0.0}, {"n": 3.0, "mean_x": 6.0, "n_at_home": 1.0})
    team.move(0, [1], -1)  # coordinator 0 is left without children: counts 0, means missing
    f0 = up.features(0)
    assert f0["n"] == 0 and f0["n_at_home"] == 0 and np.isnan(f0["mean_x"])
    assert team.parent(0).tolist() == [1, -1, 1, 1]
    team.reset(0)
    assert team.parent(0).tolist() == [0, 0, 1, 1]  # a new episode starts from the first membership


def test_a_moved_child_takes_up_its_new_coordinators_command() -> None:
    lib = line_library()
    world = m.LineWorld(3, start=[5.0, 5.0, 5.0])
    team = t.Team(m.Runtime(lib, world, behaviour="idle"), [[0, 0, 1]])
    team.assign(1, [0], "fetch", {"T": "a"})
    team.assign(1, [1], "fetch", {"T": "home"})
    team.step()
    assert [team.layer(0).behaviour_of(a, 1) for a in range(3)] == ["fetch"] * 3
    team.move(0, [1], 1)
    team.move(0, [0], 1, adopt=False)
    for _ in range(6):
        team.step()
    # agent 1 went home with its new group; agent 0 moved but went on with its old command (to a)
    assert world.pos.tolist() == [2.0, 0.0, 0.0]
    with pytest.raises(DefinitionError, match="no coordinator 5 at level 1"):
        team.move(0, [0], 5)


def test_coordinators_at_any_depth_command_in_one_tick() -> None:
    lib = line_library()
    lib.add_feature(t.all_of("crews_home", "all_home", level=2))
    lib.add_feature(t.in_state("n_recalling", "recall", hfa="boss", level=2))
    # a level-1 HFA (it reads a level-1 team feature) that sends its agents to b
    lib.add(m.HFA("gather", [m.State("go", "fetch", {"T": "b"})], ["all_home"],
                  transitions={"start": m.Rules([], otherwise="go")}))
    lib.add(m.HFA("chief", [m.State("run", "boss"), m.State("rest", "gather")],
                  ["crews_home", "n_recalling"],
                  transitions={"start": m.Rules([], otherwise="run"), "run": m.Rules([("crews_home", "rest")])}))
    world = m.LineWorld(4, start=[5.0, 5.0, 5.0, 5.0])
    team = t.Team.regular(m.Runtime(lib, world, behaviour="idle"), (1, 2, 2))
    assert team.levels == 3 and [team.size(k) for k in range(3)] == [4, 2, 1]
    team.assign(2, [0], "chief")
    team.step()
    # one tick: chief enters run, both bosses start (and leave start), all four agents start shuttling
    assert show(team, 2, 0) == "chief:run"
    assert [show(team, 1, c) for c in range(2)] == ["boss:work"] * 2
    assert [show(team, 0, a) for a in range(4)] == ["shuttle:to_a / fetch:go"] * 4
    ticks = 1
    while show(team, 2, 0) == "chief:run":
        n_recalling = team.layer(2).features(0)["n_recalling"]
        team.step()
        ticks += 1
        assert ticks < 60
    assert n_recalling == 2.0  # both bosses were recalling when their crews came home
    # in the tick the chief rests, both bosses run gather, which sends all four agents to b at once
    assert [show(team, 1, c) for c in range(2)] == ["gather:go"] * 2
    assert [show(team, 0, a) for a in range(4)] == ["fetch:go"] * 4
    assert world.pos.tolist() == [1.0] * 4


def test_ten_thousand_agents_in_three_levels_run_vectorised() -> None:
    lib = line_library()
    lib.add_feature(t.in_state("n_recall", "recall", level=2))
    lib.add(m.HFA("chief", [m.State("run", "boss")], ["n_recall"], transitions={"start": m.Rules([], otherwise="run")}))
    rng = np.random.default_rng(1)
    world = m.LineWorld(10_000, start=rng.integers(0, 11, 10_000).astype(float))
    team = t.Team.regular(m.Runtime(lib, world, behaviour="idle"), (10, 10, 100))
    team.assign(2, np.arange(10), "chief")
    t0 = time.perf_counter()
    seen = []
    for _ in range(25):
        team.step()
        seen.append(team.layer(1).state_of(0, 1))
    elapsed = time.perf_counter() - t0
    # crews recall when an agent reaches b, go back to work when all are home, and recall again
    assert seen[0] == "work" and seen[1] == "recall" and seen[12] == "work" and seen[-1] == "recall"
    boss_states = team.layer(1).states(1)
    par = team.parent(0)
    for c in range(100):
        kids = np.flatnonzero(par == c)
        assert len(kids) == 100
        tops = {team.layer(0).behaviour_of(int(a), 1) for a in kids}
        assert tops == ({"fetch"} if boss_states[c] == "recall" else {"shuttle"}), (c, tops)
    counts = [team.layer(2).features(c)["n_recall"] for c in range(10)]
    assert counts == [sum(s == "recall" for s in boss_states[10 * c: 10 * c + 10]) for c in range(10)]
    assert elapsed < 10.0


def test_bad_definitions_and_requests_are_refused_with_names() -> None:
    lib = line_library()
    lib.add(m.HFA("nosy", [m.State("work", "shuttle")], ["position"],
                  transitions={"start": m.Rules([], otherwise="work")}))
    world = m.LineWorld(2)
    rt = m.Runtime(lib, world, behaviour="idle")
    with pytest.raises(DefinitionError, match=r"parents\[0\] must give a coordinator for each of the 2 units"):
        t.Team(rt, [[0, 0, 0]])
    team = t.Team(rt, [[0, 0]])
    lib.add_feature(t.size("crews", level=2))
    lib.add(m.HFA("chief", [m.State("run", "boss")], ["crews"]))
    with pytest.raises(DefinitionError, match="'chief' is a behaviour of level 2; level-1 coordinators run level-1"):
        team.assign(1, [0], "chief")
    # nosy reads an agent feature and runs agents' behaviours: an agents' HFA, which a coordinator commands
    team.assign(1, [0], "nosy")
    team.step()
    assert show(team, 0, 1) == "nosy:work / shuttle:to_a / fetch:go"
    with pytest.raises(DefinitionError, match="'boss' is a behaviour of level-1 coordinators; agents cannot run it"):
        team.assign(0, [0], "boss")
    lib.add(m.HFA("confused", [m.State("work", "shuttle")], ["any_at_b", "position"]))
    with pytest.raises(DefinitionError, match=r"HFA 'confused'.*'position' is a feature of the agents"):
        team.assign(1, [0], "confused")
    with pytest.raises(DefinitionError, match="no level 3"):
        team.layer(3)
    with pytest.raises(DefinitionError, match="level 0 has no coordinators"):
        team.members(0, np.array([0]))
    with pytest.raises(WorldError, match="have no sensors, so they cannot read 'position'"):
        team.layer(1).world.compute("position", np.array([0]), {})
    with pytest.raises(WorldError, match="only coordinators"):
        lib.feature("any_at_b").compute(world, np.array([0]), {})  # type: ignore[misc]
    with pytest.raises(DefinitionError, match="read-only view"):
        team.layer(1).library.add(lib.hfa("boss"))
    with pytest.raises(DefinitionError, match="needs 4 agents"):
        t.Team.regular(m.Runtime(lib, m.LineWorld(3), behaviour="idle"), (2, 2))


def test_a_new_episode_restarts_every_level_from_its_start() -> None:
    lib = line_library()
    world = m.LineWorld(2, start=[5.0, 6.0])
    team = t.Team(m.Runtime(lib, world, behaviour="idle"), [[0, 0]])
    team.assign(1, [0], "boss")
    team.step(12)
    assert show(team, 1, 0) == "boss:recall"
    team.move(0, [1], -1)
    team.reset(3)
    assert world.tick == 0 and world.pos.tolist() == [5.0, 6.0]
    assert team.parent(0).tolist() == [0, 0]
    # the coordinator is back in start; its children restart their last command until it commands again
    assert show(team, 1, 0) == "boss:start"
    assert [show(team, 0, a) for a in range(2)] == ["fetch:start"] * 2
    team.step()
    assert show(team, 1, 0) == "boss:work"
    assert [show(team, 0, a) for a in range(2)] == ["shuttle:to_a / fetch:go"] * 2

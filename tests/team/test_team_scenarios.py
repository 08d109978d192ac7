"""The team scenarios run by their demonstrators' policies (oracles), and a scripted demonstrator teaching a coordinator."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from teamlib import line_library

import hitab.model as m
import hitab.team as t
from hitab.model.runtime import Runtime
from hitab.scenarios import scenario, scenario_names
from hitab.scenarios.base import RulePolicy, TeamLesson, oracle_library
from hitab.scenarios.forage import ForageArena, ForageScenario
from hitab.scenarios.patrol_swarm import PatrolSwarmScenario
from hitab.store.project import Project
from hitab.teach import Session
from hitab.teach.demonstrator import CLASSIC, Demonstrator


def test_the_team_scenarios_are_registered() -> None:
    assert {"patrol-swarm", "forage"} <= set(scenario_names())
    assert isinstance(scenario("forage"), ForageScenario)


def test_patrol_swarm_alone_robots_search_forever_for_an_intruder_that_is_gone() -> None:
    sc = PatrolSwarmScenario()
    lib = oracle_library(sc)
    world = sc.make_world(3)
    rt = Runtime(lib, world, behaviour="patrol", seed=3)
    captured_at = None
    for tick in range(1, sc.max_ticks + 1):
        rt.step()
        if captured_at is None and world.captures.sum():
            captured_at = tick
        if captured_at is not None and tick == captured_at + 600:
            break
    assert captured_at is not None
    catcher = int(np.argmax(world.captures))
    others = [a for a in range(4) if a != catcher]
    # the intruder is gone for all; the other three are still running capture, wandering after it
    assert not world.present[0, world.object_names.index("intruder")]
    assert all(rt.stack(a)[:2] == [("patrol", "capture"), ("capture", "wander")] for a in others), [
        rt.stack(a) for a in others]
    assert not sc.episode_done(world)[0]


def test_patrol_swarm_coordinator_switches_all_four_robots_in_one_tick() -> None:
    sc = PatrolSwarmScenario()
    lib = oracle_library(sc)
    world = sc.make_world(5)
    team = sc.team(Runtime(lib, world, behaviour="idle", seed=5))
    team.assign(1, [0], "swarm")
    seen = []
    over = -1
    for _ in range(sc.max_ticks):
        before = team.layer(1).state_of(0)
        team.step()
        now = team.layer(1).state_of(0)
        tops = {team.stack(0, a)[0][0] for a in range(4)}
        if now != before:
            seen.append(now)
            want = {"hunt": "patrol", "evade": "evade", "regroup": "return_home", "rest": "stop"}[now]  # type: ignore[index]
            assert tops == {want}, (world.tick, now, tops)
        if over < 0 and sc.episode_done(world)[0]:
            over = world.tick
            assert sc.success(world, team.layer(0), 0)
        if over >= 0 and world.tick > over + 5:
            break
    assert {"hunt", "evade", "regroup", "rest"} <= set(seen), seen


def test_patrol_swarm_oracle_succeeds_with_the_coordinator_and_fails_without() -> None:
    sc = PatrolSwarmScenario()
    lib = oracle_library(sc)
    with_boss = sc.run_episodes(lib, episodes=4, first_seed=11)
    alone = sc.run_episodes(lib, episodes=4, first_seed=11, coordinated=False)
    assert with_boss.rate == 1.0, with_boss
    assert alone.rate <= 0.25, alone


def test_forage_groups_change_as_boxes_are_found_and_roles_run_different_hfas() -> None:
    sc = ForageScenario()
    lib = oracle_library(sc, monolithic=False)
    world = sc.make_world(2)
    assert isinstance(world, ForageArena)
    team = sc.team(Runtime(lib, world, behaviour="idle", seed=2))
    team.assign(2, [0], "forage")
    team.step()
    # the pool is heterogeneous: in the same tick, scouts search and pushers wait
    assert [team.stack(0, a)[0][0] for a in range(6)] == ["search"] * 2 + ["stop"] * 4
    assert team.parent(0).tolist() == [0] * 6
    crews: list[list[int]] = []
    sizes = []
    while not sc.episode_done(world)[0] and world.tick < sc.max_ticks:
        team.step()
        p = team.parent(0).tolist()
        if not crews or p != crews[-1]:
            crews.append(p)
            sizes.append(team.layer(2).features(0)["crew_size(box0)"] if world.tick > 1 else None)
    assert world.boxes_home[0] == 2
    # two recruitments: two pushers into each crew, scouts always in the pool
    assert len(crews) == 2 and sorted(crews[-1]) == [0, 0, 1, 1, 2, 2]
    assert crews[-1][:2] == [0, 0]
    # the top coordinator's aggregate follows the new membership at once
    assert team.layer(2).features(0)["crew_size(box0)"] == 2.0


def test_forage_oracle_brings_both_boxes_home() -> None:
    sc = ForageScenario()
    result = sc.run_episodes(oracle_library(sc, monolithic=False), episodes=5, first_seed=21)
    assert result.rate == 1.0, result


@dataclass
class _LineTeamScenario:
    """The smallest scenario a Demonstrator can teach a coordinator in: the reference world, one lesson."""

    curriculum: tuple[Any, ...] = ()
    monolithic: Any = None
    starts: list[list[float]] = field(default_factory=list)

    def make_world(self, seed: int, *, copies: int = 1) -> m.LineWorld:
        rng = np.random.default_rng(seed)
        return m.LineWorld(3, start=rng.integers(0, 11, 3).astype(float).tolist())

    def step_done(self, world: m.World) -> bool:
        return False


def test_a_scripted_demonstrator_teaches_a_coordinator(tmp_path: Path) -> None:
    lib = line_library()
    lesson = TeamLesson(
        hfa=m.HFA("coach", [m.State("work", "shuttle"), m.State("recall", "fetch", {"T": "home"})],
                  ["any_at_b", "all_home"]),
        policy=RulePolicy({"start": m.Rules([], otherwise="work"), "work": m.Rules([("any_at_b", "recall")]),
                           "recall": m.Rules([("all_home", "work")])}),
        episode_ticks=60,
        level=1,
    )
    sc = _LineTeamScenario(curriculum=(lesson,), monolithic=lesson)
    s = Session(Project.open(tmp_path / "p.hitab"), sc.make_world(0), basics=lib)
    s.team_factory = lambda sess: t.Team(sess.agents_runtime, [[0, 0, 0]])
    s.attach_team(s.team_factory(s))
    # Taught by the first experiments' protocol, every disagreement corrected, it agrees with its policy at
    # every tick; the good-enough protocol is held to the task's success instead (tests/teach/test_teaching.py).
    result = Demonstrator(sc, seed=1, **CLASSIC).teach_lesson(s, lesson)
    assert result.learned and result.examples >= 3
    # the saved coordinator HFA runs on its own and does what the policy does
    world = sc.make_world(99)
    team = t.Team(m.Runtime(s.library, world, behaviour="idle"), [[0, 0, 0]])
    team.assign(1, [0], "coach")
    oracle = line_library()
    oracle.add(lesson.hfa.with_transitions(lesson.policy.rules))  # type: ignore[attr-defined]
    world2 = sc.make_world(99)
    team2 = t.Team(m.Runtime(oracle, world2, behaviour="idle"), [[0, 0, 0]])
    team2.assign(1, [0], "coach")
    for _ in range(60):
        team.step()
        team2.step()
        assert team.layer(1).state_of(0) == team2.layer(1).state_of(0)
    assert world.pos.tolist() == world2.pos.tolist()


def test_forage_says_it_has_no_monolithic_form() -> None:
    import pytest

    from hitab.errors import HitabError
    from hitab.teach.demo import run_demo

    with pytest.raises(HitabError, match=r"'forage' has no monolithic form: .*two kinds"):
        run_demo("forage", monolithic=True)


def test_hitab_run_runs_a_team_scenarios_coordinator(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    import re

    from hitab.cli import main
    from hitab.model.jsonfmt import hfa_to_json
    from hitab.scenarios import oracle_library, scenario
    from hitab.store.project import Project

    sc = scenario("patrol-swarm")
    lib = oracle_library(sc)
    path = tmp_path / "swarm.hitab"
    with Project.open(path) as p:
        p.set_meta("basics", "patrol-swarm")
        for les in sc.curriculum:
            p.put_definition(les.name, hfa_to_json(lib.hfa(les.name)))
    assert main(["run", str(path), "swarm", "--scenario", "patrol-swarm", "--episodes", "6", "--quiet"]) == 0
    m = re.search(r"swarm on patrol-swarm: (\d)/6 episodes succeeded", capsys.readouterr().out)
    assert m is not None and int(m.group(1)) >= 5
    assert main(["run", str(path), "swarm", "--scenario", "patrol-swarm", "--render", str(tmp_path / "x.gif")]) != 0
    assert "coordinator of the patrol-swarm team" in capsys.readouterr().err


def test_forage_demo_reports_the_examples_each_level_took(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from hitab.teach.demo import run_demo

    r = run_demo("forage", episodes=10, project=tmp_path / "f.hitab")
    per_level = r["examples_per_level"]
    assert sorted(per_level) == ["level 0", "level 1", "level 2"]
    assert sum(per_level.values()) == r["examples"] == sum(h["examples"] for h in r["per_hfa"].values())
    assert per_level["level 2"] == r["per_hfa"]["forage"]["examples"] > 0
    assert "examples_per_level" not in run_demo("servo", episodes=5)

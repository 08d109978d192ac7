"""The swarm's lessons under the default protocol: each level-0 behaviour learns its own end, and goto keeps turning."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hitab.model.behaviours import Flag
from hitab.model.runtime import Runtime
from hitab.scenarios.swarm_forage import SwarmForageScenario
from hitab.scenarios.swarm_task import TURN_AT
from hitab.teach.demonstrator import Demonstrator, LessonResult, Stop
from hitab.teach.projectlib import open_scenario_project
from hitab.teach.session import Session
from hitab.world.swarm import TURN, SwarmField

LEVEL0 = ("goto", "return_with_box", "help", "forage")


@pytest.fixture(scope="module")
def taught(tmp_path_factory: pytest.TempPathFactory) -> tuple[SwarmForageScenario, Session, dict[str, LessonResult]]:
    sc = SwarmForageScenario("L1")
    path = Path(tmp_path_factory.mktemp("swarm")) / "swarm-L1.hitab"
    session = Session(open_scenario_project(path, sc), sc.make_world(0), basics=sc.library(), seed=0)
    sc.prepare_session(session)
    teacher = Demonstrator(sc, seed=0)
    results = {les.name: teacher.teach_lesson(session, les) for les in sc.curriculum if les.name in LEVEL0}
    return sc, session, results


@pytest.mark.parametrize("side", [1.0, -1.0])
def test_goto_turns_on_the_spot_toward_a_target_far_off_to_either_side(taught, side: float) -> None:
    # The policy turns (on the spot) every tick until the target is within TURN_AT. A goto whose turning state
    # was left to a tie went forward every other tick: a wide arc, in which a box behind the forager went out
    # of sight and return_with_box's demonstrations ran into its budget.
    _, session, _ = taught
    for seed in range(3):
        world = SwarmField(1, size=120.0, boxes=[1], seed=seed, start="anywhere")
        off = side * 2.6
        world.heading = np.array([math.atan2(world.home[1] - world.y[0], world.home[0] - world.x[0]) - off])
        x0, y0 = float(world.x[0]), float(world.y[0])
        rt = Runtime(session.library, world, behaviour="idle", seed=seed)
        rt.assign([0], "goto", {"X": "home"})
        need = math.ceil((abs(off) - TURN_AT) / TURN)
        ticks = 0
        while abs(rt.features(0)["direction_to(X)"]) > TURN_AT and ticks < 4 * need:
            rt.step()
            ticks += 1
        moved = math.hypot(float(world.x[0]) - x0, float(world.y[0]) - y0)
        assert abs(rt.features(0)["direction_to(X)"]) <= TURN_AT and moved <= 2.5, (side, seed, ticks, moved)


def test_each_behaviour_of_a_forager_is_taught_to_its_end_in_few_examples(taught) -> None:
    sc, session, results = taught
    lessons = {les.name: les for les in sc.curriculum}
    for name in LEVEL0:
        r = results[name]
        assert r.stopped is Stop.GOOD_ENOUGH and r.examples < 40, (name, r.as_dict())
    # Its episodes went on until the behaviour raised done, so that move was shown: carry -> done.
    moves = {(e.from_state, e.to_state) for e in session.project.examples("return_with_box")}
    assert ("carry", "done") in moves
    for name in ("return_with_box", "help", "forage"):
        lesson = lessons[name]
        world = lesson.make_world(777)
        rt = Runtime(session.library, world, behaviour="idle", seed=777)
        rt.assign([0], name, dict(lesson.bindings))
        for _ in range(lesson.episode_ticks):
            rt.step()
            if rt.root_raised[0] == Flag.DONE:
                break
        assert rt.root_raised[0] == Flag.DONE and world.collected >= 1, name

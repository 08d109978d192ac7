"""``servo``: a humanoid searches for an orange ball, approaches it and stops when close.

The published HiTAB work trained this on a humanoid robot (Sullivan, Luke &
Ziparo 2010). Here: a 6 m x 6 m field, one slow humanoid (0.25 m/s, 1 rad/s,
a 60° camera that sees across the field) starting anywhere, facing anywhere,
and a ball lying still somewhere else.

Curriculum: ``approach_ball`` (search by turning on the spot until the ball
is in view, then go to it; done on touching it, back to searching if it is
lost), then ``servo`` (approach the ball, then stop). Success: at the end of
the episode the robot stands still within ``REACH`` of the ball.

The ``atomic`` curriculum first teaches ``goto(T)`` from ``forward``,
``turn_left`` and ``turn_right`` with ``distance_to(T)`` and ``bearing_to(T)``,
then the same two lessons on top of it; its flat form is derived from that
hierarchy (``scenarios.flat``).
"""

from __future__ import annotations

import math

import numpy as np

from hitab.model.features import FeatureUse
from hitab.model.hfa import HFA, Rules, State
from hitab.model.library import Library
from hitab.model.runtime import Runtime
from hitab.model.world import World
from hitab.scenarios.base import Lesson, RulePolicy, Scenario, raised_done
from hitab.world.arena import Arena, ObjectSpec, RobotSpec

__all__ = ["HUMANOID", "REACH", "ServoScenario"]

HUMANOID = RobotSpec(
    kind="humanoid", radius=0.2, max_speed=0.25, max_turn=1.0, fov=math.pi / 3, camera_range=9.0,
    sonar_range=2.0, near=0.5,
)
REACH = 0.5
"""Metres, centre to centre: close enough to the ball to count as arrived."""
_BALL = ObjectSpec("ball", "ball", radius=0.1)


def _stopped(world: Arena, agent: int) -> bool:
    return abs(float(world.v[agent])) < 1e-3 and abs(float(world.w[agent])) < 1e-3



class ServoScenario(Scenario):
    """Search for the ball, approach it, stop within reach; trained as approach_ball, then servo."""

    name = "servo"
    version = 1
    description = "A humanoid searches for a ball, approaches it and stops when close."
    n_agents = 1
    max_ticks = 600
    curricula = ("basic", "atomic")

    def __init__(self, curriculum: str = "basic") -> None:
        self._take_curriculum(curriculum)
        vis = "visible(ball)"
        approach = Lesson(
            hfa=HFA(
                "approach_ball",
                (State("search", "turn_left"), State("approach", "goto", {"T": "ball"}), State("done", "done")),
                (FeatureUse("visible", {"T": "ball"}), FeatureUse("done")),
                doc="Turn on the spot until the ball is in view, then go to it; done when touching it.",
            ),
            policy=RulePolicy({
                "start": Rules([(vis, "approach")], otherwise="search"),
                "search": Rules([(vis, "approach")]),
                "approach": Rules([("done", "done"), ((vis, "==", 0), "search")]),
            }),
            episode_ticks=600,
            success=raised_done,
        )
        servo = Lesson(
            hfa=HFA(
                "servo",
                (State("approach", "approach_ball"), State("stop", "stop")),
                (FeatureUse("done"),),
                doc="Approach the ball, then stop.",
            ),
            policy=RulePolicy({
                "start": Rules([], otherwise="approach"),
                "approach": Rules([("done", "stop")]),
            }),
            episode_ticks=self.max_ticks,
        )
        self.curriculum = (approach, servo)
        if curriculum == "atomic":
            from hitab.scenarios.atomic import goto_lesson
            from hitab.scenarios.flat import flat_lesson

            goto = goto_lesson(arrive=REACH - 0.1, bindings={"T": "ball"}, make_world=None, success=raised_done)
            self.curriculum = (goto, approach, servo)
            self.monolithic = flat_lesson(self)
            return
        self.monolithic = Lesson(
            hfa=HFA(
                "servo_flat",
                (State("search", "turn_left"), State("approach", "goto", {"T": "ball"}), State("stop", "stop")),
                (FeatureUse("visible", {"T": "ball"}), FeatureUse("distance_to", {"T": "ball"}), FeatureUse("done")),
                doc="servo as one flat HFA of basic behaviours.",
            ),
            policy=RulePolicy({
                "start": Rules([(vis, "approach")], otherwise="search"),
                "search": Rules([(vis, "approach")]),
                "approach": Rules([(("distance_to(ball)", "<=", REACH - 0.1), "stop"), ((vis, "==", 0), "search")]),
            }),
            episode_ticks=self.max_ticks,
        )

    def library(self) -> Library:
        if self.curriculum_name == "atomic":
            from hitab.scenarios.atomic import atomic_basics

            return atomic_basics()
        return super().library()

    def make_world(self, seed: int, *, copies: int = 1) -> Arena:
        return Arena(copies, size=(6.0, 6.0), robots=HUMANOID, objects=[_BALL], copies=copies, seed=seed)

    def success(self, world: World, runtime: Runtime, agent: int = 0) -> bool:
        assert isinstance(world, Arena)
        d = float(world.sight("ball").true_distance[agent])
        return d <= REACH and _stopped(world, agent)

    def episode_done(self, world: World) -> np.ndarray:
        assert isinstance(world, Arena)
        d = world.sight("ball").true_distance
        here = (d <= REACH) & (np.abs(world.v) < 1e-3) & (np.abs(world.w) < 1e-3)
        out = np.zeros(world.copies, dtype=bool)
        out[:] = np.reshape(here, (world.copies, -1)).all(axis=1) & (world.tick > 0)
        return out

    def step_done(self, world: World) -> bool:
        return bool(self.episode_done(world).all())

"""``line``: the reference world (``LineWorld``) as a scenario, with one lesson, ``bounce``.

Agents on a line ``[0, 10]`` between two beacons. ``bounce`` walks right to
the end of the line, then left to its start, and again: two states (``left``,
``right``) on the line's own basics, one feature (``position``). An episode
succeeds when the agent has been to the end and back to the start. The
smallest scenario there is: the web trainer runs on it without the arena,
and ``scenario_api_test`` checks itself against it.
"""

from __future__ import annotations

import numpy as np

from hitab.model.features import FeatureUse
from hitab.model.hfa import HFA, Rules, State
from hitab.model.library import Library, basics
from hitab.model.runtime import Runtime
from hitab.model.world import LineWorld, World
from hitab.scenarios.base import Lesson, RulePolicy, Scenario

__all__ = ["LENGTH", "BounceLine", "LineScenario"]

LENGTH = 10.0


class BounceLine(LineWorld):
    """A ``LineWorld`` that remembers how far each agent's bounce has come: 1 at the end, 2 back at the start."""

    def __init__(self, n_agents: int = 1, *, seed: int = 0) -> None:
        self.leg = np.zeros(n_agents, dtype=np.int64)
        super().__init__(n_agents, length=LENGTH)
        self.reset(seed)

    def reset(self, seed: int | None = None) -> None:
        super().reset(seed)
        self.leg = np.zeros(self.n_agents, dtype=np.int64)

    def apply(self, actions: np.ndarray) -> None:
        super().apply(actions)
        self.leg[(self.leg == 0) & (self.pos >= self.length)] = 1
        self.leg[(self.leg == 1) & (self.pos <= 0.0)] = 2


class LineScenario(Scenario):
    """Bounce between the two ends of the line (``hitab serve --scenario line``)."""

    name = "line"
    version = 1
    description = "Agents on a line between two beacons: the reference world of hitab's own tests."
    max_ticks = 40

    def __init__(self) -> None:
        bounce = Lesson(
            hfa=HFA("bounce", (State("left"), State("right")), (FeatureUse("position"),),
                    doc="Walk right to the end of the line, then left to the start, and again."),
            policy=RulePolicy({
                "start": Rules([], otherwise="right"),
                "right": Rules([(("position", ">=", LENGTH), "left")]),
                "left": Rules([(("position", "<=", 0.0), "right")]),
            }),
            episode_ticks=self.max_ticks,
        )
        self.curriculum = (bounce,)
        self.monolithic = bounce  # two basic behaviours already: bounce is its own flat form

    def make_world(self, seed: int, *, copies: int = 1) -> BounceLine:
        return BounceLine(copies, seed=seed)

    def library(self) -> Library:
        return basics("line")

    def success(self, world: World, runtime: Runtime, agent: int = 0) -> bool:
        assert isinstance(world, BounceLine)
        return bool(world.leg[agent] == 2)

    def episode_done(self, world: World) -> np.ndarray:
        assert isinstance(world, BounceLine)
        return world.leg == 2

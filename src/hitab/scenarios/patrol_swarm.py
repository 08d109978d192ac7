"""``patrol-swarm``: four patrol robots under one coordinator catch one intruder, go home, and flee the boss.

The patrol room (see ``patrol``) with four robots and one intruder that,
once captured by any robot, is gone for all: it does not come back. The
boss walks in once, at a random time, and out again.

Every robot can run the single-robot ``patrol`` HFA, and alone that fails
in a simple way: one robot captures the intruder and takes it home, and the
other three go on searching for an intruder that is gone. The coordinator
``swarm`` sees what no single robot does (whether the intruder is still at
large, whether some robot carries it, whether everyone is home) and
commands all four at once: ``hunt`` (each robot runs ``patrol``, so the
carrier takes the intruder home), ``regroup`` once it is home
(``return_home(home)``), ``rest`` (``stop``) and ``evade``
(``evade(boss)``: the boss sends all of them running).

Curriculum, bottom-up: the robots' behaviours first, exactly as in
``patrol`` (each in its own one-robot world), then the coordinator, trained
at level 1 of the team in the four-robot room. Success: within
``max_ticks`` the intruder was brought home, all four robots are back
within ``HOME`` metres of home, the boss has come and gone, and no robot
ever came within the boss's reach while it was present.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from hitab.model.features import FeatureKind, FeatureUse
from hitab.model.hfa import HFA, Rules, State
from hitab.model.library import Library
from hitab.model.runtime import Runtime
from hitab.model.world import World
from hitab.scenarios.base import Evaluation, RulePolicy, Scenario, Teachable, TeamLesson
from hitab.scenarios.patrol import BOSS_REACH, PIONEER, PatrolScenario
from hitab.team.aggregates import all_of, any_of, global_feature
from hitab.team.hierarchy import Team
from hitab.world.arena import Arena, ObjectSpec
from hitab.world.basics import arena_basics

__all__ = ["HOME", "ROBOTS", "PatrolSwarmScenario", "swarm_arena", "swarm_basics"]

ROBOTS = 4
HOME = 1.5
"""Metres from home's centre within which a robot counts as home."""


def swarm_arena(seed: int, *, copies: int = 1, robots: int = ROBOTS) -> Arena:
    """The patrol room with ``robots`` robots per copy and one intruder that never comes back."""
    objects = [
        ObjectSpec("home", "home", radius=0.5, base=True),
        ObjectSpec("intruder", "intruder", radius=0.2, motion="wander", speed=0.15, capturable=True),
        ObjectSpec("boss", "boss", radius=0.3, motion="visit", speed=0.3, appear=(100, 1500), reach=BOSS_REACH),
    ]
    return Arena(copies * robots, size=(10.0, 10.0), robots=PIONEER, objects=objects, random_obstacles=3,
                 obstacle_radius=(0.3, 0.7), copies=copies, seed=seed)


def swarm_basics() -> Library:
    """The arena's basics plus the swarm coordinator's features."""
    lib = arena_basics()
    lib.basics = "patrol-swarm"
    lib.add_feature(global_feature("boss_here", "present", {"T": "boss"}, kind=FeatureKind.BOOLEAN,
                                   doc="The boss is in the room."))
    lib.add_feature(global_feature("intruder_at_large", "present", {"T": "intruder"}, kind=FeatureKind.BOOLEAN,
                                   doc="The intruder is in the room (not yet captured)."))
    lib.add_feature(any_of("any_carrying", "carrying", doc="Some robot carries the captured intruder."))
    lib.add_feature(all_of("all_home", "distance_to", {"T": "home"}, where=("<=", HOME),
                           doc=f"Every robot is within {HOME} m of home."))
    return lib





def _per_copy(world: Arena, values: np.ndarray) -> np.ndarray:
    return np.asarray(values).reshape(world.copies, -1)


class PatrolSwarmScenario(Scenario):
    """Four patrol robots and a coordinator: catch the one intruder, all go home, all flee the boss."""

    name = "patrol-swarm"
    version = 1
    description = "Four patrol robots under one coordinator: one intruder, gone for all once captured; a boss."
    n_agents = ROBOTS
    max_ticks = 3000

    def __init__(self) -> None:
        single = PatrolScenario()
        boss, large, carrying, home = "boss_here", "intruder_at_large", "any_carrying", "all_home"
        # Caught and brought home: nobody carries it and it is not at large. Until then the carrier
        # takes it home by its own patrol while the others search on.
        caught = {"all": [{"not": {"feature": large}}, {"not": {"feature": carrying}}]}
        swarm = TeamLesson(
            hfa=HFA(
                "swarm",
                (
                    State("hunt", "patrol"),
                    State("regroup", "return_home", {"T": "home"}),
                    State("rest", "stop"),
                    State("evade", "evade", {"T": "boss"}),
                ),
                (FeatureUse(boss), FeatureUse(large), FeatureUse(carrying), FeatureUse(home)),
                doc="Command the four robots: hunt while the intruder is at large, then all home; flee the boss.",
            ),
            policy=RulePolicy({
                "start": Rules([(boss, "evade"), (caught, "regroup")], otherwise="hunt"),
                "hunt": Rules([(boss, "evade"), (caught, "regroup")]),
                "regroup": Rules([(boss, "evade"), (home, "rest")]),
                "rest": Rules([(boss, "evade"), ((home, "==", 0), "regroup")]),
                "evade": Rules([({"all": [{"not": {"feature": boss}}, caught]}, "regroup"),
                                ({"not": {"feature": boss}}, "hunt")]),
            }),
            episode_ticks=self.max_ticks,
        )
        self.curriculum = (*single.curriculum, swarm)
        self.monolithic = single.monolithic

    # ------------------------------------------------------------------ worlds and teams

    def make_world(self, seed: int, *, copies: int = 1) -> Arena:
        return swarm_arena(seed, copies=copies)

    def library(self) -> Library:
        return swarm_basics()

    def team(self, agents: Runtime) -> Team:
        """One coordinator per copy of the room over its robots (the one-robot lesson worlds get one too)."""
        world = agents.world
        per = int(getattr(world, "per_copy", world.n_agents))
        return Team(agents, [np.arange(world.n_agents) // per])

    # ------------------------------------------------------------------ judging

    def episode_done(self, world: World) -> np.ndarray:
        assert isinstance(world, Arena)
        delivered = _per_copy(world, world.delivered).sum(axis=1) >= 1
        home = _per_copy(world, world.sight("home").true_distance <= HOME).all(axis=1)
        return np.asarray(delivered & home & world.gone("boss"))

    def step_done(self, world: World) -> bool:
        return bool(self.episode_done(world).all())

    def success(self, world: World, runtime: Runtime, agent: int = 0) -> bool:
        assert isinstance(world, Arena)
        c = int(world.copy_of[agent])
        clean = bool((_per_copy(world, world.violations)[c] == 0).all())
        return bool(self.episode_done(world)[c]) and clean

    def run_episodes(
        self, library: Library, *, episodes: int = 100, first_seed: int = 0, coordinated: bool = True,
    ) -> Evaluation:
        """``episodes`` episodes side by side (copies of one room): the team under ``swarm``, or every robot alone.

        Alone, every robot runs the single-robot ``patrol``. Each episode is
        judged when it is over (``episode_done``) or at ``max_ticks``; a
        robot within the boss's reach before then fails it.
        """
        world = self.make_world(first_seed, copies=episodes)
        if coordinated:
            rt = Runtime(library, world, behaviour="idle", seed=first_seed)
            team = self.team(rt)
            team.assign(1, np.arange(episodes), "swarm")
            step = team.step
        else:
            rt = Runtime(library, world, behaviour="patrol", seed=first_seed)
            step = rt.step
        ended = np.full(episodes, -1, dtype=np.int64)
        ok = np.zeros(episodes, dtype=bool)
        for t in range(1, self.max_ticks + 1):
            step(1)
            over = self.episode_done(world) & (ended < 0)
            if over.any():
                ended[over] = t
                ok[over] = (_per_copy(world, world.violations)[over] == 0).all(axis=1)
            if (ended >= 0).all():
                break
        ended[ended < 0] = self.max_ticks
        name = "swarm" if coordinated else "patrol (each robot alone)"
        return Evaluation(name, tuple([first_seed] * episodes), tuple(ok.tolist()), tuple(ended.tolist()))

    def evaluate_library(
        self, library: Library, *, episodes: int = 100, first_seed: int = 0,
        progress: Callable[[int], None] | None = None,
    ) -> Evaluation:
        """The demo's measure: the coordinated team over ``episodes`` fresh episodes."""
        return self.run_episodes(library, episodes=episodes, first_seed=first_seed)

    def demo_extra(self, session: Teachable, *, seed: int = 0, episodes: int = 100) -> dict[str, Any]:
        """The same episodes without the coordinator: every robot running the single-robot patrol alone."""
        alone = self.run_episodes(session.library, episodes=episodes, first_seed=1_000_000 + seed * 1000,
                                  coordinated=False)
        return {"without_coordinator": {
            "success_rate": alone.rate, "episodes": len(alone.successes),
            "what": "each robot runs the single-robot patrol HFA alone, in the same episodes",
        }}

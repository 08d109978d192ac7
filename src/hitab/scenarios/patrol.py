"""``patrol``: one robot wanders looking for an intruder, captures it, brings it home, and flees the boss.

After the published Pioneer patrol (Sullivan & Luke 2011), for one robot: a
10 m x 10 m room with three round obstacles, a home base, an intruder that
appears at a random place and wanders (captured by touching it; it comes
back 100 ticks later somewhere else), and a boss who walks in once, at a
random time, through the door farthest from the robot, crosses the room and
walks out. The robot has a 60° camera seeing 5 m (obstacles hide things)
and sonars.

Curriculum, bottom-up: ``capture(T)`` (wander until T is in view, go to it;
done on touching it), ``return_home(T)`` (face T, go to it; done there),
``evade(T)`` (flee T while it is present; done when it has gone), then
``patrol``, which runs them bound to ``nearest(intruder)``, ``home`` and
``boss``: evade whenever the boss is present, otherwise capture, and go home
while carrying a captured intruder. Success: within ``max_ticks`` the robot
has brought a captured intruder home, and it never came within the boss's
reach (1 m) while the boss was present.

The ``atomic`` curriculum starts from ``forward``, ``turn_left`` and
``turn_right`` and teaches ``goto(T)`` (distance and bearing to T, and two
sonars to get round obstacles), ``explore`` (sonars), ``flee(T)`` (bearing to T
and sonars), then ``capture(T)`` (explore until T is in view, then go to it),
``evade(T)`` (flee T while it is present) and ``patrol``, which reuses ``goto``
bound to ``home`` and to ``nearest(intruder)``. Its flat form is derived from
that hierarchy (``scenarios.flat``).
"""

from __future__ import annotations

import numpy as np

from hitab.model.features import FeatureUse
from hitab.model.hfa import HFA, Rules, State
from hitab.model.library import Library
from hitab.model.params import Param
from hitab.model.runtime import Runtime
from hitab.model.world import World
from hitab.scenarios.base import Lesson, RulePolicy, Scenario, raised_done
from hitab.world.arena import Arena, ObjectSpec, RobotSpec

__all__ = ["BOSS_REACH", "PIONEER", "PatrolScenario", "patrol_arena"]

PIONEER = RobotSpec(kind="pioneer", radius=0.25, max_speed=0.5, max_turn=1.5, camera_range=5.0, sonar_range=3.0)
BOSS_REACH = 1.0


def patrol_arena(
    seed: int,
    *,
    copies: int = 1,
    robots_per_copy: int = 1,
    intruders: int = 1,
    boss: bool = True,
    boss_appear: tuple[int, int] = (100, 1500),
    robot: RobotSpec = PIONEER,
    noise: float = 0.0,
) -> Arena:
    """The patrol room; the team scenarios reuse it with several robots and intruders."""
    objects = [ObjectSpec("home", "home", radius=0.5, base=True)]
    for i in range(intruders):
        objects.append(ObjectSpec(
            "intruder" if intruders == 1 else f"intruder{i}", "intruder", radius=0.2, motion="wander",
            speed=0.15, capturable=True, respawn=100,
        ))
    if boss:
        objects.append(ObjectSpec(
            "boss", "boss", radius=0.3, motion="visit", speed=0.3, appear=boss_appear, reach=BOSS_REACH,
        ))
    spec = robot if not noise else RobotSpec(**{**robot.__dict__, "actuator_noise": noise, "sensor_noise": noise})
    return Arena(
        copies * robots_per_copy, size=(10.0, 10.0), robots=spec, objects=objects, random_obstacles=3,
        obstacle_radius=(0.3, 0.7), copies=copies, seed=seed,
    )


def _boss_gone(world: Arena, agent: int) -> bool:
    return bool(world.gone("boss")[world.copy_of[agent]])


def _captured(world: World, runtime: Runtime, agent: int) -> bool:
    assert isinstance(world, Arena)
    return bool(world.captures[agent] >= 1)



def _evaded(world: World, runtime: Runtime, agent: int) -> bool:
    assert isinstance(world, Arena)
    return bool(world.violations[agent] == 0) and _boss_gone(world, agent) and raised_done(world, runtime, agent)


def _evade_lesson(more: tuple[FeatureUse, ...]) -> Lesson:
    """``evade(T)`` as both curricula teach it, seeing ``present(T)`` and the features ``more``."""
    T = Param("T")
    return Lesson(
        hfa=HFA(
            "evade",
            (State("run", "flee", {"T": T}), State("done", "done")),
            (FeatureUse("present", {"T": T}), *more),
            parameters=("T",),
            doc="Run from T while it is present; done when it has gone.",
        ),
        # Wait in start until T comes: saying "done" there before T has come would
        # raise done, go back to start and say it again every tick.
        policy=RulePolicy({
            "start": Rules([("present(T)", "run")]),
            "run": Rules([(("present(T)", "==", 0), "done")]),
        }),
        episode_ticks=900,
        bindings={"T": "boss"},
        success=_evaded,
        make_world=lambda seed, copies=1: patrol_arena(seed, copies=copies, intruders=0, boss_appear=(10, 60)),
    )


def _patrol_lesson(go_home: str, more: tuple[FeatureUse, ...], ticks: int) -> Lesson:
    """The top ``patrol`` as both curricula teach it: going home runs ``go_home``; it sees the boss, ``carrying``
    and the features ``more``."""
    boss, carrying = "present(boss)", "carrying"
    return Lesson(
        hfa=HFA(
            "patrol",
            (
                State("capture", "capture", {"T": "nearest(intruder)"}),
                State("go_home", go_home, {"T": "home"}),
                State("evade", "evade", {"T": "boss"}),
            ),
            (FeatureUse("present", {"T": "boss"}), FeatureUse("carrying"), *more),
            doc="Capture intruders and bring them home; evade the boss whenever it is present.",
        ),
        policy=RulePolicy({
            "start": Rules([(boss, "evade"), (carrying, "go_home")], otherwise="capture"),
            "capture": Rules([(boss, "evade"), (carrying, "go_home")]),
            "go_home": Rules([(boss, "evade"), ((carrying, "==", 0), "capture")]),
            "evade": Rules([(boss, "evade"), (carrying, "go_home")], otherwise="capture"),
        }),
        episode_ticks=ticks,
    )


class PatrolScenario(Scenario):
    """Find and capture the intruder, bring it home, never get within the boss's reach."""

    name = "patrol"
    version = 1
    description = "A robot patrols: captures an intruder, brings it home, and runs from the boss."
    n_agents = 1
    max_ticks = 3000
    curricula = ("basic", "atomic")

    def __init__(self, curriculum: str = "basic") -> None:
        self._take_curriculum(curriculum)
        if curriculum == "atomic":
            self._atomic()
            return
        T = Param("T")
        vis = "visible(T)"
        capture = Lesson(
            hfa=HFA(
                "capture",
                (State("wander", "wander"), State("approach", "goto", {"T": T}), State("done", "done")),
                (FeatureUse("visible", {"T": T}), FeatureUse("done")),
                parameters=("T",),
                doc="Wander until T is in view, then go to it; done when touching it.",
            ),
            policy=RulePolicy({
                "start": Rules([(vis, "approach")], otherwise="wander"),
                "wander": Rules([(vis, "approach")]),
                "approach": Rules([("done", "done"), ((vis, "==", 0), "wander")]),
            }),
            episode_ticks=1500,
            bindings={"T": "nearest(intruder)"},
            success=_captured,
            make_world=lambda seed, copies=1: patrol_arena(seed, copies=copies, boss=False),
        )
        home = Lesson(
            hfa=HFA(
                "return_home",
                (State("face", "face", {"T": T}), State("go", "goto", {"T": T}), State("done", "done")),
                (FeatureUse("done"),),
                parameters=("T",),
                doc="Turn toward T, then go to it; done when there.",
            ),
            policy=RulePolicy({
                "start": Rules([], otherwise="face"),
                "face": Rules([("done", "go")]),
                "go": Rules([("done", "done")]),
            }),
            episode_ticks=600,
            bindings={"T": "home"},
            success=raised_done,
            make_world=lambda seed, copies=1: patrol_arena(seed, copies=copies, boss=False),
        )
        evade = _evade_lesson((FeatureUse("done"),))
        patrol = _patrol_lesson("return_home", (FeatureUse("done"),), self.max_ticks)
        self.curriculum = (capture, home, evade, patrol)
        boss, carrying = "present(boss)", "carrying"
        ivis = "visible(nearest(intruder))"
        self.monolithic = Lesson(
            hfa=HFA(
                "patrol_flat",
                (
                    State("wander", "wander"),
                    State("approach", "goto", {"T": "nearest(intruder)"}),
                    State("go_home", "goto", {"T": "home"}),
                    State("flee", "flee", {"T": "boss"}),
                ),
                (
                    FeatureUse("visible", {"T": "nearest(intruder)"}),
                    FeatureUse("present", {"T": "boss"}),
                    FeatureUse("carrying"),
                    FeatureUse("done"),
                ),
                doc="patrol as one flat HFA of basic behaviours.",
            ),
            policy=RulePolicy({
                "start": Rules([(boss, "flee"), (carrying, "go_home"), (ivis, "approach")], otherwise="wander"),
                "wander": Rules([(boss, "flee"), (carrying, "go_home"), (ivis, "approach")]),
                "approach": Rules([(boss, "flee"), (carrying, "go_home"), ((ivis, "==", 0), "wander")]),
                "go_home": Rules([(boss, "flee"), ((carrying, "==", 0), "wander")]),
                "flee": Rules([(boss, "flee"), (carrying, "go_home")], otherwise="wander"),
            }),
            episode_ticks=self.max_ticks,
        )

    def _atomic(self) -> None:
        from hitab.scenarios.atomic import explore_lesson, flee_lesson, goto_lesson
        from hitab.scenarios.flat import flat_lesson

        T = Param("T")
        quiet = lambda seed, copies=1: patrol_arena(seed, copies=copies, boss=False)  # noqa: E731
        goto = goto_lesson(arrive=0.5, avoid=True, bindings={"T": "home"}, make_world=quiet, success=raised_done)
        explore = explore_lesson(make_world=quiet)
        flee = flee_lesson(
            bindings={"T": "boss"},
            make_world=lambda seed, copies=1: patrol_arena(seed, copies=copies, intruders=0, boss_appear=(0, 0)),
        )
        vis = "visible(T)"
        capture = Lesson(
            hfa=HFA(
                "capture",
                (State("explore", "explore"), State("approach", "goto", {"T": T})),
                (FeatureUse("visible", {"T": T}),),
                parameters=("T",),
                doc="Explore until T is in view, then go to it.",
            ),
            policy=RulePolicy({
                "start": Rules([(vis, "approach")], otherwise="explore"),
                "explore": Rules([(vis, "approach")]),
                "approach": Rules([((vis, "==", 0), "explore")]),
            }),
            episode_ticks=1500,
            bindings={"T": "nearest(intruder)"},
            success=_captured,
            make_world=quiet,
        )
        evade = _evade_lesson(())
        patrol = _patrol_lesson("goto", (), self.max_ticks)
        self.curriculum = (goto, explore, flee, capture, evade, patrol)
        self.monolithic = flat_lesson(self)

    def library(self) -> Library:
        if self.curriculum_name == "atomic":
            from hitab.scenarios.atomic import atomic_basics

            return atomic_basics()
        return super().library()

    def make_world(self, seed: int, *, copies: int = 1) -> Arena:
        return patrol_arena(seed, copies=copies)

    def success(self, world: World, runtime: Runtime, agent: int = 0) -> bool:
        assert isinstance(world, Arena)
        return bool(world.delivered[agent] >= 1 and world.violations[agent] == 0)

    def episode_done(self, world: World) -> np.ndarray:
        assert isinstance(world, Arena)
        delivered = (world.delivered >= 1).reshape(world.copies, -1).all(axis=1)
        return delivered & world.gone("boss")

    def step_done(self, world: World) -> bool:
        return bool(self.episode_done(world).all())

"""Atomic curricula: everything above a robot's atomic behaviours is taught, not written.

The published HiTAB system started from the lowest actions a robot really
has — forward, rotate left, rotate right, stop, load and unload food — and
taught even ``GoTo(A)`` from ``distance-to(A)`` and ``angle-to(A)``. An
*atomic* curriculum does the same: its library (``atomic_basics``) holds only
``forward``, ``turn_left``, ``turn_right`` and ``stop`` (plus a task's own
actuators) and the sensor-level features; ``goto(T)``, ``explore`` and
``flee(T)`` are lessons the scripted demonstrator teaches through ``Session``,
each with the few features it needs, and the lessons above reuse them with
other bindings (``goto(home)``, ``goto(nearest(intruder))``).

The lessons here are shared by the scenarios' atomic curricula; the
demonstrator's policies are hand rules over the lesson's own features, so the
oracle (``oracle_library``) runs vectorised.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from hitab.model.features import FeatureUse
from hitab.model.hfa import HFA, Rules, State
from hitab.model.library import Library
from hitab.model.params import Param
from hitab.scenarios.base import Lesson, RulePolicy
from hitab.world.basics import FEATURES, Forward, Stop, TurnLeft, TurnRight

__all__ = ["ALIGN", "ATOMIC", "atomic_basics", "explore_lesson", "flee_lesson", "goto_lesson"]

ATOMIC = (Forward, TurnLeft, TurnRight, Stop)
"""The atomic behaviours of every arena robot."""
ALIGN = 0.25
"""Radians: ``goto`` turns toward its target while the target is farther than this off the heading."""


def atomic_basics() -> Library:
    """A library of the arena's atomic behaviours and every sensor-level feature (the basics ``arena-atomic``)."""
    return Library(ATOMIC, FEATURES, basics="arena-atomic")





def cond(feature: str, op: str, value: float) -> dict[str, Any]:
    """One comparison, in the form ``{"all": [...]}`` and ``{"any": [...]}`` take."""
    return {"feature": feature, "op": op, "value": float(value)}


def every(*conds: Mapping[str, Any]) -> dict[str, Any]:
    return {"all": [dict(c) for c in conds]}


def goto_lesson(
    *,
    arrive: float,
    bindings: Mapping[str, str],
    make_world: Callable[..., Any] | None,
    success: Callable[..., bool] | None,
    avoid: bool = False,
    episode_ticks: int = 600,
) -> Lesson:
    """``goto(T)`` from ``forward``/``turn_left``/``turn_right``: face T, drive to it; done within ``arrive`` m.

    Features ``distance_to(T)`` and ``bearing_to(T)``, as in the published
    GoTo. With ``avoid`` (rooms with obstacles) it also reads the front and
    right sonars and has a ``dodge`` state: when something is close ahead it
    turns left until the way is clear, then keeps the obstacle on its right
    (no right turn toward T while the right sonar reads it close) until past.
    """
    T = Param("T")
    d, b = "distance_to(T)", "bearing_to(T)"
    states = [State("forward", "forward"), State("left", "turn_left"), State("right", "turn_right")]
    feats = [FeatureUse("distance_to", {"T": T}), FeatureUse("bearing_to", {"T": T})]
    here = (cond(d, "<=", arrive), "done")
    if not avoid:
        steer = Rules([here, ((b, ">", ALIGN), "left"), ((b, "<", -ALIGN), "right")], otherwise="forward")
        rules = {s: steer for s in ("start", "forward", "left", "right")}
    else:
        states.append(State("dodge", "turn_left"))
        feats += [FeatureUse("sonar_front"), FeatureUse("sonar_right")]
        blocked = (cond("sonar_front", "<", 0.5), "dodge")
        skirting = cond("sonar_right", "<", 0.6)
        rules = {
            "start": Rules([here, blocked, ((b, ">", ALIGN), "left"), ((b, "<", -ALIGN), "right")], otherwise="forward"),
            "forward": Rules([here, blocked, ((b, ">", ALIGN), "left"),
                              ({"all": [cond(b, "<", -ALIGN), {"not": skirting}]}, "right")]),
            "left": Rules([here, blocked, ((b, "<=", ALIGN), "forward")]),
            "right": Rules([here, blocked, (skirting, "forward"), ((b, ">=", -ALIGN), "forward")]),
            "dodge": Rules([here, (cond("sonar_front", ">", 1.0), "forward")]),
        }
    states.append(State("done", "done"))
    return Lesson(
        hfa=HFA("goto", tuple(states), tuple(feats), parameters=("T",),
                doc="Turn toward T and drive to it" + (" around obstacles" if avoid else "") + "; done when there."),
        policy=RulePolicy(rules),
        episode_ticks=episode_ticks,
        bindings=dict(bindings),
        success=success,
        make_world=make_world,
    )


def explore_lesson(*, make_world: Callable[..., Any] | None, episode_ticks: int = 400) -> Lesson:
    """``explore`` from atoms: drive ahead; when something is close ahead, turn away until the way is clear.

    It turns right when the left sonar reads something close, else left.
    Features: the front and left sonars. It never finishes; what uses it
    decides when to stop exploring.
    """
    front = "sonar_front"
    turn = [({"all": [cond(front, "<", 0.8), cond("sonar_left", "<", 1.0)]}, "right"), (cond(front, "<", 0.8), "left")]
    return Lesson(
        hfa=HFA(
            "explore",
            (State("forward", "forward"), State("left", "turn_left"), State("right", "turn_right")),
            (FeatureUse("sonar_front"), FeatureUse("sonar_left")),
            doc="Drive ahead, turning away from what is close ahead until the way is clear.",
        ),
        policy=RulePolicy({
            "start": Rules(turn, otherwise="forward"),
            "forward": Rules(turn),
            "left": Rules([(cond(front, ">", 2.0), "forward")]),
            "right": Rules([(cond(front, ">", 2.0), "forward")]),
        }),
        episode_ticks=episode_ticks,
        make_world=make_world,
    )


def flee_lesson(
    *, bindings: Mapping[str, str], make_world: Callable[..., Any] | None, episode_ticks: int = 500
) -> Lesson:
    """``flee(T)`` from atoms: turn until T is not ahead, drive away; turn from walls first.

    Features ``bearing_to(T)`` and the front and left sonars. A turn away
    from T starts when T is within 1.4 rad of the heading and ends, once the
    way ahead is clear, when T is more than 1.6 rad off it, so the robot
    neither dithers nor turns back into a wall.
    """
    T = Param("T")
    b, front = "bearing_to(T)", "sonar_front"
    wall = [({"all": [cond(front, "<", 0.8), cond("sonar_left", "<", 1.0)]}, "right"), (cond(front, "<", 0.8), "left")]
    away = [
        ({"all": [cond(b, ">=", 0.0), cond(b, "<", 1.4)]}, "right"),
        ({"all": [cond(b, "<", 0.0), cond(b, ">", -1.4)]}, "left"),
    ]
    behind = {"any": [cond(b, ">", 1.6), cond(b, "<", -1.6)]}
    clear = cond(front, ">", 1.2)
    return Lesson(
        hfa=HFA(
            "flee",
            (State("forward", "forward"), State("left", "turn_left"), State("right", "turn_right")),
            (FeatureUse("bearing_to", {"T": T}), FeatureUse("sonar_front"), FeatureUse("sonar_left")),
            parameters=("T",),
            doc="Turn away from T and drive on, turning away from walls and obstacles first.",
        ),
        policy=RulePolicy({
            "start": Rules([*wall, *away], otherwise="forward"),
            "forward": Rules([*wall, *away]),
            "left": Rules([({"all": [behind, clear]}, "forward")]),
            "right": Rules([({"all": [behind, clear]}, "forward")]),
        }),
        episode_ticks=episode_ticks,
        bindings=dict(bindings),
        make_world=make_world,
    )

"""The arena's basic behaviours and features, registered as the basics ``"arena"``.

Behaviours turn the arena's readings into ``(v, w)`` actions for a batch of
robots at once, within each robot's own limits:

* ``forward``, ``backward`` (half speed), ``turn_left``, ``turn_right`` (in
  place, full turn rate), ``stop``;
* ``wander``: a seeded random walk at 80% speed that turns away from walls,
  obstacles and robots its sonars see, committing to one side until
  ``WANDER_CLEAR`` metres ahead are free;
* ``goto(T)``: drive to T around obstacles, slowing near it; raises ``done``
  when touching T, ``failed`` when T is absent;
* ``face(T)``: turn in place toward T; ``done`` when within ``FACING`` of it,
  ``failed`` when T is absent;
* ``flee(T)``: run from T, choosing among 16 headings the one that keeps
  farthest from T without running into walls or obstacles; stands still when
  T is absent.

Features are computed by the world by name (``Arena.compute``), so a real
robot exposing the same sensors can use the same library.
"""

from __future__ import annotations

import math

import numpy as np

from hitab.model.behaviours import Behaviour, Context, Flag
from hitab.model.features import Feature, FeatureKind
from hitab.model.library import Library
from hitab.world._arena.geometry import clip
from hitab.world._motions import Motion, motions
from hitab.world.arena import Arena

__all__ = [
    "BEHAVIOURS",
    "FACING",
    "FEATURES",
    "WANDER_CLEAR",
    "Backward",
    "Face",
    "Flee",
    "Forward",
    "Goto",
    "Stop",
    "TurnLeft",
    "TurnRight",
    "Wander",
    "arena_basics",
]

FACING = 0.1
"""``face(T)`` is done when T is within this many radians of the heading."""
WANDER_CLEAR = 1.5
"""``wander``, turning away from something, turns until this many metres ahead are free."""
TURN_GAIN = 3.0
"""Angular velocity per radian of heading error (1/s), before the turn limit."""


def _arena(ctx: Context) -> Arena:
    w = ctx.world
    if not isinstance(w, Arena):
        raise TypeError(f"the arena's behaviours need an Arena world. Got {type(w).__name__}.")
    return w


def _drive(
    w: Arena, agents: np.ndarray, rel: np.ndarray, cos_rel: np.ndarray, speed: np.ndarray | float = 1.0
) -> np.ndarray:
    """Actions turning toward a heading ``rel`` radians from the current one, moving when roughly facing it."""
    turn = clip(TURN_GAIN * rel, -w.max_turn[agents], w.max_turn[agents])
    ahead = clip(cos_rel, 0.0, 1.0) ** 2
    return _pairs(w.max_speed[agents] * speed * ahead, turn)


def _pairs(v: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Rows ``(v, w)``: ``np.stack([v, w], axis=-1)`` without its overhead, for batches of a few robots."""
    out = np.empty((len(v), 2))
    out[:, 0] = v
    out[:, 1] = w
    return out


def _flags(ctx: Context, agents: np.ndarray, present: np.ndarray, there: np.ndarray) -> None:
    """What a behaviour toward T raises: ``failed`` for the agents whose T is absent, ``done`` for those ``there``."""
    if not present.all():
        ctx.raise_flag(agents[np.nonzero(~present)[0]], Flag.FAILED)
    if there.any():
        ctx.raise_flag(agents[np.nonzero(there)[0]], Flag.DONE)


class _Constant(Motion):
    def tick(self, ctx: Context, agents: np.ndarray) -> np.ndarray:
        a = _arena(ctx)
        return _pairs(self.v * a.max_speed[agents], self.w * a.max_turn[agents])


Forward, TurnLeft, TurnRight, Stop = motions(_Constant)


class Backward(_Constant):
    """Back up at half speed."""

    name = "backward"
    doc = "Back up at half speed."
    v = -0.5


class Wander(Behaviour):
    """A random walk that avoids walls, obstacles and robots; randomness from the runtime's generator."""

    name = "wander"
    doc = "Wander at random, turning away from walls and obstacles."

    def start(self, ctx: Context, agents: np.ndarray) -> None:
        n = ctx.world.n_agents
        m = ctx.memory
        if "turn" not in m:
            m["turn"] = np.zeros(n)
            m["side"] = np.zeros(n)
        m["turn"][agents] = 0.0
        m["side"][agents] = 0.0

    def tick(self, ctx: Context, agents: np.ndarray) -> np.ndarray:
        w = _arena(ctx)
        m = ctx.memory
        if "turn" not in m:
            self.start(ctx, agents)
        s = w.proximity(agents, (0, 1, 2), WANDER_CLEAR + float(w.radius.max()))
        front, left, right = s[:, 0], s[:, 1], s[:, 2]
        r = w.radius[agents]
        blocked = (front < 0.6 + r) | (left < 0.3 + r) | (right < 0.3 + r)
        side = m["side"][agents]
        fresh = blocked & (side == 0)
        side = side + fresh * ((2.0 * (left >= right) - 1.0) - side)  # newly blocked: turn to the freer side
        # Keep turning until the way ahead is clear for a while: a robot that stops turning as
        # soon as it is unblocked runs along the wall it met and never looks across the room.
        side = side * (blocked | (front < WANDER_CLEAR))
        blocked = side != 0
        m["side"][agents] = side
        # A slowly drifting turn rate (about 0.25 rad/s typical): long curving runs across the arena.
        turn = 0.95 * m["turn"][agents] + ctx.rng.normal(0.0, 0.05, len(agents))
        turn = clip(turn, -0.4, 0.4)
        m["turn"][agents] = turn
        mt = w.max_turn[agents]
        wv = mt * (turn + blocked * (side - turn))
        # Blocked: creep at 30% (or stop when very close) while turning; free: 80%.
        v = w.max_speed[agents] * (0.8 - blocked * (0.5 + 0.3 * (front < 0.3 + r)))
        return _pairs(v, wv)


class Goto(Behaviour):
    """Drive to T around obstacles; done when touching T, failed when T is absent."""

    name = "goto"
    parameters = ("T",)
    doc = "Go to T around obstacles; done when touching it, failed if it is absent."

    def tick(self, ctx: Context, agents: np.ndarray) -> np.ndarray:
        w = _arena(ctx)
        t = ctx.args["T"]
        s = w.sight(t)
        present = s.present[agents]
        touching = w.touching(t)[agents]
        _flags(ctx, agents, present, touching)
        dist = s.distance[agents]
        hx, hy = w.steer(agents, s.ux[agents], s.uy[agents], dist)
        gap = dist - w.contact_distance(t)[agents]
        speed = clip(gap / 0.5 + 0.2, 0.2, 1.0)
        out = _drive(w, agents, w.relative(agents, hx, hy), hx * w.hc[agents] + hy * w.hs[agents], speed)
        return out * (present & ~touching)[:, None]


class Face(Behaviour):
    """Turn in place toward T; done when facing it, failed when T is absent."""

    name = "face"
    parameters = ("T",)
    doc = "Turn toward T; done when facing it, failed if it is absent."

    def tick(self, ctx: Context, agents: np.ndarray) -> np.ndarray:
        w = _arena(ctx)
        s = w.sight(ctx.args["T"])
        present = s.present[agents]
        b = s.bearing[agents]
        facing = present & (np.abs(b) <= FACING)
        _flags(ctx, agents, present, facing)
        mt = w.max_turn[agents]
        turn = clip(TURN_GAIN * b, -mt, mt) * (present & ~facing)
        return _pairs(np.zeros(len(agents)), turn)


_FLEE_HEADINGS = tuple((math.cos(a), math.sin(a)) for a in np.linspace(-math.pi, math.pi, 8, endpoint=False))
_FLEE_C = np.array([c for c, _ in _FLEE_HEADINGS])
_FLEE_S = np.array([sn for _, sn in _FLEE_HEADINGS])
_LOOK = 1.5


class Flee(Behaviour):
    """Run from T, keeping clear of walls and obstacles; stand still when T is absent."""

    name = "flee"
    parameters = ("T",)
    doc = "Run away from T, along walls if need be."

    def tick(self, ctx: Context, agents: np.ndarray) -> np.ndarray:
        w = _arena(ctx)
        s = w.sight(ctx.args["T"])
        present = s.present[agents]
        x, y = w.x[agents], w.y[agents]
        hc, hs = w.hc[agents], w.hs[agents]
        dist = s.distance[agents]
        tx, ty = x + dist * s.ux[agents], y + dist * s.uy[agents]
        m = w.radius[agents] + 0.3
        circles = [(ox[agents], oy[agents], r[agents] + m) for ox, oy, r in w.robot_obstacles]
        # Of straight away from T and 8 fixed headings, the one whose point 1.5 m ahead is
        # farthest from T, off the walls and obstacles.
        # Every heading's score at once, one row a heading (the same arithmetic, element by element,
        # as one heading at a time), then the first best heading chosen row by row.
        n = len(agents)
        C = np.empty((len(_FLEE_HEADINGS) + 1, n))
        S = np.empty_like(C)
        C[0], S[0] = -s.ux[agents], -s.uy[agents]
        C[1:] = _FLEE_C[:, None]
        S[1:] = _FLEE_S[:, None]
        qx, qy = x + _LOOK * C, y + _LOOK * S
        score = np.sqrt((qx - tx) ** 2 + (qy - ty) ** 2)
        out = np.maximum(m - qx, 0) + np.maximum(qx - (w.width - m), 0)
        out += np.maximum(m - qy, 0) + np.maximum(qy - (w.height - m), 0)
        for ox, oy, r in circles:
            out += np.maximum(r - np.sqrt((qx - ox) ** 2 + (qy - oy) ** 2), 0.0)
        # A little preference for what is already ahead, so the robot does not dither.
        score = score - 4.0 * out + 0.3 * (C * hc + S * hs)
        best = np.full(n, -1e9)
        bx, by = hc.copy(), hs.copy()
        for row in range(len(C)):
            better = score[row] > best
            best = np.maximum(best, score[row])
            bx = bx + better * (C[row] - bx)
            by = by + better * (S[row] - by)
        return _drive(w, agents, w.relative(agents, bx, by), bx * hc + by * hs) * present[:, None]


BEHAVIOURS: tuple[type[Behaviour], ...] = (Forward, Backward, TurnLeft, TurnRight, Stop, Wander, Goto, Face, Flee)

FEATURES: tuple[Feature, ...] = (
    Feature("present", FeatureKind.BOOLEAN, ("T",), doc="T is in the arena."),
    Feature("visible", FeatureKind.BOOLEAN, ("T",), doc="The camera sees T: in range, in the field of view, not hidden."),
    Feature("distance_to", FeatureKind.CONTINUOUS, ("T",), doc="Metres to T; the arena's diagonal when T is absent."),
    Feature(
        "bearing_to", FeatureKind.TOROIDAL, ("T",), period=2 * math.pi,
        doc="Where T is relative to the heading, in (-pi, pi], positive to the left; 0 when T is absent.",
    ),
    Feature("near", FeatureKind.BOOLEAN, ("T",), doc="T is within the robot's near radius."),
    Feature("touching", FeatureKind.BOOLEAN, ("T",), doc="The robot touches T."),
    Feature("sonar_front", FeatureKind.CONTINUOUS, doc="Free metres straight ahead (capped at the sonar range)."),
    Feature("sonar_left", FeatureKind.CONTINUOUS, doc="Free metres 45 degrees to the left."),
    Feature("sonar_right", FeatureKind.CONTINUOUS, doc="Free metres 45 degrees to the right."),
    Feature("sonar_back", FeatureKind.CONTINUOUS, doc="Free metres behind."),
    Feature("obstacle_ahead", FeatureKind.BOOLEAN, doc="Something is less than half a metre ahead."),
    Feature("carrying", FeatureKind.BOOLEAN, doc="The robot has captured something not yet brought to a base."),
    Feature("bumped", FeatureKind.BOOLEAN, doc="The robot hit a wall, obstacle or robot in the last tick."),
)


def arena_basics() -> Library:
    """A library of the arena's basic behaviours and features."""
    return Library(BEHAVIOURS, FEATURES, basics="arena")




"""The 2D arena: differential-drive robots, moving objects, cameras and sonars, all as NumPy arrays.

Units are metres, radians and seconds; one tick is ``dt`` seconds (0.1 by
default). The arena is the box ``[0, width] x [0, height]`` with circular
obstacles. An action is one row ``(v, w)`` per robot: linear velocity (m/s)
and angular velocity (rad/s, positive turns left), clipped by the robot's
``max_speed`` and ``max_turn``.

An arena may hold several independent ``copies`` of its objects and
obstacles: robots are split evenly among copies (robot ``i`` lives in copy
``i // (n_agents // copies)``) and only see, touch and bump into what is in
their own copy. One copy with several robots is a team sharing one arena;
``n_agents`` copies with one robot each are that many independent episodes
advanced together, which is how swarms of single-robot episodes run fast.

Sensors (``compute``). For a target ``T`` (an object name, or the selector
``nearest(KIND)`` over the present objects of a kind):

* ``present(T)``: T is in the arena (a boss that has not come in, or a
  captured intruder, is absent).
* ``visible(T)``: T is present, within camera range, inside the camera's
  field of view (``|bearing| <= fov / 2``) and, with ``occlusion``, not
  hidden behind an obstacle.
* ``distance_to(T)`` (centre to centre, metres) and ``bearing_to(T)`` (where T
  is relative to the heading, in ``(-pi, pi]``, positive to the left) are
  read whenever T is present, seen or not, as an overhead tracker would give
  them. When T is absent they read ``far`` (the arena's diagonal) and ``0``.
  We chose these sentinels over NaN because every classifier can split on
  them without imputation: "T absent" looks like "T very far", which is what
  a demonstrator means by it, and ``present``/``visible`` tell them apart.
* ``near(T)``: present and within the robot's ``near`` radius;
  ``touching(T)``: present and bodies within ``CONTACT`` of each other.

Without parameters: four sonar rays ``sonar_front``, ``sonar_left`` (+45°),
``sonar_right`` (-45°), ``sonar_back``, each the free distance from the
robot's body to a wall, obstacle or other robot, capped at ``sonar_range``;
``obstacle_ahead`` (the front sonar reads less than ``AHEAD``); ``carrying``
(the robot has captured something it has not yet brought to a base) and
``bumped`` (it hit a wall, obstacle or robot in the last tick).

Events, judged on true positions at the start of each ``apply`` (what the
robots saw when they chose their actions): a robot touching a present
``capturable`` object captures it (it becomes absent, and comes back
``respawn`` ticks later at a random place if set); a robot carrying something
that touches a ``base`` delivers it. After moving, every robot within the
``reach`` of a present object counts a violation. The per-robot records
(``captures``, ``delivered``, ``violations``, ``bumps``, ``first_delivery``)
are what scenarios judge success on.

Random obstacles (``random_obstacles``) are placed ``obstacle_gap`` apart from
each other and from the walls (default: the widest robot's diameter plus
0.3 m), so that no crevice traps a robot or a walking visitor.

Objects do not block robots (a robot drives over a home base, through an
intruder it captures); obstacles, walls and other robots do. Sensor noise
is drawn from a generator keyed by (seed, tick, what is read), so readings do
not depend on the order features are asked for; actuator noise and object
motion use the world's generator made in ``reset``.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import ClassVar, NamedTuple

import numpy as np

from hitab.errors import WorldError
from hitab.model.world import World

__all__ = ["CONTACT", "MOTIONS", "Arena", "ObjectSpec", "RobotSpec", "Sighting", "cos_sin", "wrap_angle"]

TAU = 2.0 * math.pi
CONTACT = 0.05
"""Bodies closer than this (surface to surface, metres) touch."""
AHEAD = 0.5
"""``obstacle_ahead`` is true when the front sonar reads less than this (metres)."""
MOTIONS = ("still", "wander", "visit")
SONAR_ANGLES = (0.0, math.pi / 4, -math.pi / 4, math.pi)
SONARS = ("sonar_front", "sonar_left", "sonar_right", "sonar_back")
_SONAR_ROT = tuple((math.cos(a), math.sin(a)) for a in SONAR_ANGLES)
_NEAREST = re.compile(r"^nearest\(([A-Za-z_][A-Za-z0-9_\-]*)\)$")
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_\-]*$")
_NEVER = np.iinfo(np.int64).max
_WAITING, _INBOUND, _OUTBOUND, _GONE = 0, 1, 2, 3  # the phases of a visitor

# Hot loops keep every array one-dimensional over robots (or copies) and loop in
# Python over the few obstacles, rays and objects: NumPy reduces short trailing
# axes (N, 3) tens of times slower than it combines three length-N vectors. For
# the same reason they choose with minimum/maximum, masks multiplied in, or
# index subsets rather than np.where or boolean indexing, which are several
# times slower than arithmetic on long vectors. Values stay finite (_BIG, not
# inf) so that a mask times a value is never 0 * inf.
_BIG = 1e9


def wrap_angle(a: np.ndarray | float) -> np.ndarray:
    """Angles wrapped into ``(-pi, pi]``."""
    a = np.asarray(a, dtype=float)
    return a - TAU * np.ceil((a - math.pi) / TAU)


def cos_sin(a: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """cos and sin of ``a`` through the half-angle tangent.

    Accurate to a few ulps and several times faster than ``np.cos`` plus
    ``np.sin`` in float64 on NumPy builds without vectorised double trig.
    """
    t = np.tan(0.5 * np.asarray(a, dtype=float))
    t2 = t * t
    d = 1.0 / (1.0 + t2)
    return (1.0 - t2) * d, 2.0 * t * d


@dataclass(frozen=True)
class RobotSpec:
    """One kind of robot: body, limits, sensors and noise. Robots of different kinds share an arena."""

    kind: str = "pioneer"
    radius: float = 0.25
    max_speed: float = 0.5
    """Metres per second, forward or backward."""
    max_turn: float = 1.5
    """Radians per second."""
    fov: float = math.pi / 3
    """The camera's full field of view (radians)."""
    camera_range: float = 5.0
    sonar_range: float = 3.0
    near: float = 1.0
    """The radius of ``near(T)``."""
    start: tuple[float, float, float] | None = None
    """A fixed pose ``(x, y, heading)``; None places the robot at random in free space."""
    actuator_noise: float = 0.0
    """Relative std of the linear velocity; the angular velocity gets this times ``max_turn``."""
    sensor_noise: float = 0.0
    """Relative std of distances and sonars; bearings get this in radians."""

    def __post_init__(self) -> None:
        for f in ("radius", "max_speed", "max_turn", "fov", "camera_range", "sonar_range", "near"):
            if not getattr(self, f) > 0:
                raise WorldError(f"RobotSpec.{f} must be positive. Got {getattr(self, f)!r} instead.")
        if self.actuator_noise < 0 or self.sensor_noise < 0:
            raise WorldError("RobotSpec noise levels must be >= 0.")


@dataclass(frozen=True)
class ObjectSpec:
    """One object of the arena: a name (its target), a kind (for ``nearest(KIND)``) and its behaviour.

    ``motion``: ``still``; ``wander`` (a random walk at ``speed`` that bounces
    off walls and obstacles); ``visit`` (absent until it appears, then walks in
    from the edge point farthest from the robots to a random inner waypoint
    and out again through the edge point then farthest from them, leaving;
    ``visits`` times, each ``appear`` ticks after the last). ``appear`` is the
    range of the tick it first appears at (``(0, 0)``: present from the
    start). ``kickable`` objects are pushed by robots driving into them.
    """

    name: str
    kind: str
    radius: float = 0.2
    at: tuple[float, float] | None = None
    motion: str = "still"
    speed: float = 0.0
    appear: tuple[int, int] = (0, 0)
    visits: int = 1
    capturable: bool = False
    respawn: int | None = None
    base: bool = False
    reach: float = 0.0
    kickable: bool = False

    def __post_init__(self) -> None:
        if not _NAME.match(self.name) or not _NAME.match(self.kind):
            raise WorldError(
                f"an object's name and kind must be identifiers such as 'ball'. Got {self.name!r}, {self.kind!r}."
            )
        if self.name.startswith("nearest"):
            raise WorldError(f"an object's name must not look like a selector. Got {self.name!r}.")
        if self.motion not in MOTIONS:
            raise WorldError(f"ObjectSpec.motion must be one of {MOTIONS}. Got {self.motion!r} instead.")
        if not (0 <= self.appear[0] <= self.appear[1]):
            raise WorldError(f"ObjectSpec.appear must be a tick range (lo, hi) with 0 <= lo <= hi. Got {self.appear!r}.")
        if self.radius <= 0 or self.speed < 0 or self.reach < 0:
            raise WorldError(f"object {self.name!r}: radius must be positive, speed and reach >= 0")


class Sighting(NamedTuple):
    """Where a target is for every robot (arrays of length ``n_agents``), as its sensors read it."""

    present: np.ndarray
    distance: np.ndarray
    """Sensed centre distance; ``far`` when absent."""
    bearing: np.ndarray
    """Sensed bearing relative to the heading; 0 when absent."""
    ux: np.ndarray
    uy: np.ndarray
    """The sensed direction toward the target in the arena's frame (unit vector; the heading when absent)."""
    true_distance: np.ndarray
    slot: np.ndarray
    """The object's index in the robot's copy, -1 when absent."""


Circles = list[tuple[np.ndarray, np.ndarray, np.ndarray]]
"""Obstacles as columns: for each obstacle, its x, y and radius aligned with a batch."""


class Arena(World):
    """A continuous 2D arena of differential-drive robots and objects (see the module docstring)."""

    action_size = 2
    FEATURES: ClassVar[dict[str, tuple[str, ...]]] = {
        "present": ("T",),
        "visible": ("T",),
        "distance_to": ("T",),
        "bearing_to": ("T",),
        "near": ("T",),
        "touching": ("T",),
        "sonar_front": (),
        "sonar_left": (),
        "sonar_right": (),
        "sonar_back": (),
        "obstacle_ahead": (),
        "carrying": (),
        "bumped": (),
    }

    def __init__(
        self,
        n_agents: int = 1,
        *,
        size: tuple[float, float] = (10.0, 10.0),
        robots: RobotSpec | Sequence[RobotSpec] = RobotSpec(),
        objects: Sequence[ObjectSpec] = (),
        obstacles: Sequence[tuple[float, float, float]] = (),
        random_obstacles: int = 0,
        obstacle_radius: tuple[float, float] = (0.3, 0.8),
        obstacle_gap: float | None = None,
        copies: int = 1,
        dt: float = 0.1,
        occlusion: bool = True,
        seed: int | None = 0,
    ) -> None:
        if n_agents < 1:
            raise WorldError(f"an Arena needs at least one robot. Got n_agents={n_agents}.")
        if copies < 1 or n_agents % copies:
            raise WorldError(f"n_agents ({n_agents}) must be a positive multiple of copies ({copies}).")
        self.n_agents = int(n_agents)
        self.copies = int(copies)
        self.per_copy = self.n_agents // self.copies
        self.width, self.height = float(size[0]), float(size[1])
        if not (self.width > 0 and self.height > 0):
            raise WorldError(f"the arena's size must be positive. Got {size!r}.")
        self.far = math.hypot(self.width, self.height)
        self.dt = float(dt)
        self.occlusion = occlusion
        specs = [robots] * n_agents if isinstance(robots, RobotSpec) else list(robots)
        if len(specs) != n_agents:
            raise WorldError(f"give one RobotSpec or one per robot: {len(specs)} specs for {n_agents} robots")
        self.robot_specs = tuple(specs)
        self.object_specs = tuple(objects)
        names = [o.name for o in self.object_specs]
        if len(set(names)) != len(names):
            raise WorldError(f"object names must be unique. Got {names}.")
        self.object_names = names
        self.object_kinds = [o.kind for o in self.object_specs]
        kinds = sorted(set(self.object_kinds))
        self._kind_index = {k: [i for i, o in enumerate(self.object_kinds) if o == k] for k in kinds}
        self.fixed_obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 3)
        self.random_obstacles = int(random_obstacles)
        self.obstacle_radius = (float(obstacle_radius[0]), float(obstacle_radius[1]))
        lo, hi = self.obstacle_radius
        if self.random_obstacles and not 0 < lo <= hi:
            raise WorldError(f"obstacle_radius must be a range 0 < lo <= hi. Got {obstacle_radius!r}.")
        # Random obstacles leave room for the widest robot to pass between them and
        # along the walls: crevices narrower than a body trap robots and visitors.
        widest = 2.0 * max(s.radius for s in specs)
        self.obstacle_gap = widest + 0.3 if obstacle_gap is None else float(obstacle_gap)
        if self.obstacle_gap < 0:
            raise WorldError(f"obstacle_gap must be >= 0. Got {obstacle_gap!r}.")
        if self.random_obstacles and min(self.width, self.height) <= 2 * (hi + self.obstacle_gap):
            raise WorldError(
                f"a {self.width:g} x {self.height:g} arena is too small for random obstacles of radius up to "
                f"{hi:g} kept {self.obstacle_gap:g} m from the walls; make it larger or the obstacles smaller."
            )

        def col(f: str) -> np.ndarray:
            return np.array([getattr(s, f) for s in specs], dtype=float)

        self.radius = col("radius")
        self.max_speed = col("max_speed")
        self.max_turn = col("max_turn")
        self.fov = col("fov")
        self.camera_range = col("camera_range")
        self.sonar_range = col("sonar_range")
        self.near_radius = col("near")
        self.actuator_noise = col("actuator_noise")
        self.sensor_noise = col("sensor_noise")
        self._noisy_sensors = bool(self.sensor_noise.any())
        self._noisy_actuators = bool(self.actuator_noise.any())
        self.robot_kinds = [s.kind for s in specs]
        self.copy_of = np.arange(self.n_agents) // self.per_copy

        objs = self.object_specs
        self.obj_radius = np.array([o.radius for o in objs], dtype=float)
        self.obj_speed = np.array([o.speed for o in objs], dtype=float)
        self.obj_reach = np.array([o.reach for o in objs], dtype=float)
        self._motion = np.array([MOTIONS.index(o.motion) for o in objs], dtype=np.int64)
        self._capturable = [k for k, o in enumerate(objs) if o.capturable]
        self._bases = [k for k, o in enumerate(objs) if o.base]
        self._kickable = [k for k, o in enumerate(objs) if o.kickable]
        self._reaching = [k for k, o in enumerate(objs) if o.reach > 0]
        self._wanderers = [k for k, o in enumerate(objs) if o.motion == "wander"]
        self._visitors = [k for k, o in enumerate(objs) if o.motion == "visit"]
        self._moving = [k for k, o in enumerate(objs) if o.motion != "still" or o.kickable or o.respawn is not None]
        self._respawn = [None if o.respawn is None else int(o.respawn) for o in objs]
        self._targets = [*names, *(f"nearest({k})" for k in kinds)]
        self.tick = 0
        self.reset(seed)

    # ------------------------------------------------------------------ episode

    def reset(self, seed: int | None = None) -> None:
        ss = np.random.SeedSequence(seed)
        self.seed = seed
        self._noise_key = int(ss.generate_state(1)[0])
        self.rng = np.random.default_rng(ss)
        self.tick = 0
        W, K, N = self.copies, len(self.object_specs), self.n_agents
        rng = self.rng
        # Obstacles: the fixed ones, then random ones away from the walls.
        m = self.random_obstacles
        fixed = np.broadcast_to(self.fixed_obstacles, (W, *self.fixed_obstacles.shape))
        if m:
            self.obstacles = np.concatenate([fixed, self._random_obstacles(m, fixed)], axis=1)
        else:
            self.obstacles = np.array(fixed, dtype=float)
        cp = self.copy_of
        self._copy_obstacles: Circles = [
            (self.obstacles[:, j, 0].copy(), self.obstacles[:, j, 1].copy(), self.obstacles[:, j, 2].copy())
            for j in range(self.obstacles.shape[1])
        ]
        self._robot_obstacles: Circles = [
            (self.obstacles[cp, j, 0].copy(), self.obstacles[cp, j, 1].copy(), self.obstacles[cp, j, 2].copy())
            for j in range(self.obstacles.shape[1])
        ]
        # Objects.
        self.obj_pos = np.zeros((W, K, 2))
        self.obj_heading = rng.uniform(-math.pi, math.pi, (W, K))
        self.obj_vel = np.zeros((W, K, 2))
        self.present = np.zeros((W, K), dtype=bool)
        self.phase = np.zeros((W, K), dtype=np.int64)
        self.waypoint = np.zeros((W, K, 2))
        self.visits_left = np.array([o.visits for o in self.object_specs], dtype=np.int64)[None, :].repeat(W, 0)
        self.appear_at = np.zeros((W, K), dtype=np.int64)
        placed: list[tuple[np.ndarray, float]] = []
        for k, o in enumerate(self.object_specs):
            self.appear_at[:, k] = rng.integers(o.appear[0], o.appear[1] + 1, W)
            if o.at is not None:
                self.obj_pos[:, k] = o.at
            elif o.motion != "visit":
                self.obj_pos[:, k] = self._free_points(o.radius, placed, clear=1.0)
            if o.motion != "visit":
                placed.append((self.obj_pos[:, k].copy(), o.radius))
        start_now = (self.appear_at == 0) & (self._motion != 2)[None, :]
        self.present[:] = start_now
        self.appear_at[start_now] = _NEVER
        # Robots, placed copy by copy in parallel, clear of objects and of each other.
        self.x = np.zeros(N)
        self.y = np.zeros(N)
        self.heading = np.zeros(N)
        P = self.per_copy
        for j in range(P):
            idx = np.arange(W) * P + j
            fixed_pose = np.array([self.robot_specs[i].start is not None for i in idx])
            pts = self._free_points(float(self.radius[idx].max()), placed, clear=1.0)
            h = rng.uniform(-math.pi, math.pi, W)
            if fixed_pose.any():
                poses = np.array([self.robot_specs[i].start or (0.0, 0.0, 0.0) for i in idx])
                pts = np.where(fixed_pose[:, None], poses[:, :2], pts)
                h = np.where(fixed_pose, poses[:, 2], h)
            self.x[idx], self.y[idx], self.heading[idx] = pts[:, 0], pts[:, 1], wrap_angle(h)
            placed.append((pts, float(self.radius[idx].max())))
        self.hc, self.hs = cos_sin(self.heading)
        self.v = np.zeros(N)
        self.w = np.zeros(N)
        self.carrying = np.zeros(N, dtype=np.int64)
        self.captures = np.zeros(N, dtype=np.int64)
        self.delivered = np.zeros(N, dtype=np.int64)
        self.violations = np.zeros(N, dtype=np.int64)
        self.bumps = np.zeros(N, dtype=np.int64)
        self.first_delivery = np.full(N, -1, dtype=np.int64)
        self.bumped = np.zeros(N, dtype=bool)
        self._cache: dict[str, object] = {}

    def _random_obstacles(self, m: int, fixed: np.ndarray, tries: int = 32) -> np.ndarray:
        """``m`` random obstacles per copy, ``obstacle_gap`` clear of the walls, of each other and of ``fixed``.

        Each is the first of ``tries`` candidates that fits; when none fits, the one with most room.
        """
        W, gap = self.copies, self.obstacle_gap
        lo, hi = self.obstacle_radius
        out = np.zeros((W, m, 3))
        others = [fixed[:, j] for j in range(fixed.shape[1])]
        i = np.arange(W)
        for j in range(m):
            r = self.rng.uniform(lo, hi, (W, tries))
            x = r + gap + self.rng.uniform(0.0, 1.0, (W, tries)) * (self.width - 2 * (r + gap))
            y = r + gap + self.rng.uniform(0.0, 1.0, (W, tries)) * (self.height - 2 * (r + gap))
            slack = np.full((W, tries), np.inf)
            for ob in others:
                d = np.sqrt((x - ob[:, 0:1]) ** 2 + (y - ob[:, 1:2]) ** 2)
                slack = np.minimum(slack, d - ob[:, 2:3] - r - gap)
            ok = slack >= 0
            pick = np.where(ok.any(axis=1), ok.argmax(axis=1), slack.argmax(axis=1))
            out[:, j] = np.stack([x[i, pick], y[i, pick], r[i, pick]], axis=-1)
            others.append(out[:, j])
        return out

    def _free_points(
        self,
        radius: float,
        avoid: Sequence[tuple[np.ndarray, float]],
        *,
        clear: float,
        tries: int = 48,
        inner: float = 0.0,
        rows: np.ndarray | None = None,
    ) -> np.ndarray:
        """One random point per copy inside the walls, off the obstacles, ``clear`` of ``avoid``.

        ``rows`` are the copies to place in (default all); ``avoid`` holds one
        point per row. ``inner`` keeps the points that fraction of the arena
        away from each wall. When no try is free, the freest one is taken.
        """
        W = self.copies if rows is None else len(rows)
        mx = max(radius + 0.1, inner * self.width)
        my = max(radius + 0.1, inner * self.height)
        cx = self.rng.uniform(mx, self.width - mx, (W, tries))
        cy = self.rng.uniform(my, self.height - my, (W, tries))
        ob = self.obstacles if rows is None else self.obstacles[rows]
        slack = np.full((W, tries), np.inf)
        for j in range(ob.shape[1]):
            ox, oy, orad = ob[:, j, 0:1], ob[:, j, 1:2], ob[:, j, 2:3]
            slack = np.minimum(slack, np.sqrt((cx - ox) ** 2 + (cy - oy) ** 2) - orad - radius - 0.1)
        for pts, r in avoid:
            d = np.sqrt((cx - pts[:, 0:1]) ** 2 + (cy - pts[:, 1:2]) ** 2)
            slack = np.minimum(slack, d - r - radius - clear)
        ok = slack >= 0
        pick = np.where(ok.any(axis=1), ok.argmax(axis=1), slack.argmax(axis=1))
        i = np.arange(W)
        return np.stack([cx[i, pick], cy[i, pick]], axis=-1)

    # ------------------------------------------------------------------ the interface

    def targets(self) -> list[str]:
        return list(self._targets)

    def check_target(self, target: str) -> None:
        if target not in self._targets:
            raise WorldError(f"unknown target {target!r}; this arena has {self._targets}")

    def feature_names(self) -> list[str]:
        return list(self.FEATURES)

    def feature_parameters(self, feature: str) -> tuple[str, ...]:
        if feature not in self.FEATURES:
            raise WorldError(f"the arena has no feature {feature!r}; it has {list(self.FEATURES)}")
        return self.FEATURES[feature]

    def compute(self, feature: str, agents: np.ndarray, args: Mapping[str, str]) -> np.ndarray:
        params = self.feature_parameters(feature)
        agents = np.asarray(agents, dtype=np.int64)
        if params:
            if "T" not in args:
                raise WorldError(f"feature {feature!r} needs its parameter 'T' bound to a target")
            t = args["T"]
            if feature == "present":  # where T is does not matter: no need for a full sighting
                return (self.resolve(t)[0][agents] >= 0).astype(float)
            s = self.sight(t)
            if feature == "visible":
                return self.visible(t)[agents].astype(float)
            if feature == "distance_to":
                return s.distance[agents]
            if feature == "bearing_to":
                return s.bearing[agents]
            if feature == "near":
                return (s.present[agents] & (s.distance[agents] <= self.near_radius[agents])).astype(float)
            return self.touching(t)[agents].astype(float)
        if feature in SONARS:
            return self.sonar(agents, (SONARS.index(feature),))[:, 0]
        if feature == "obstacle_ahead":
            return (self.sonar(agents, (0,))[:, 0] < AHEAD).astype(float)
        if feature == "carrying":
            return (self.carrying[agents] > 0).astype(float)
        return self.bumped[agents].astype(float)

    # ------------------------------------------------------------------ sensing

    def _noise(self, what: str, shape: tuple[int, ...]) -> np.ndarray:
        # Keyed by (seed, tick, what): readings do not depend on the order they are asked for.
        key = [self._noise_key, self.tick, *what.encode()]
        return np.random.default_rng(key).standard_normal(shape)

    def _obj(self, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """x, y and presence of object ``k`` of each robot's copy (views when each copy has one robot)."""
        if self.per_copy == 1:
            return self.obj_pos[:, k, 0], self.obj_pos[:, k, 1], self.present[:, k]
        cp = self.copy_of
        return self.obj_pos[cp, k, 0], self.obj_pos[cp, k, 1], self.present[cp, k]

    def _locate(self, target: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """For every robot: ``target``'s index in its copy (-1 when absent), true distance, x and y."""
        key = "locate:" + target
        hit = self._cache.get(key)
        if hit is not None:
            return hit  # type: ignore[return-value]
        if target in self.object_names:
            ks = [self.object_names.index(target)]
        else:
            m = _NEAREST.match(target)
            if not m or m.group(1) not in self._kind_index:
                raise WorldError(f"unknown target {target!r}; this arena has {self._targets}")
            ks = self._kind_index[m.group(1)]
        if len(ks) == 1:
            k = ks[0]
            px, py, here = self._obj(k)
            dx, dy = px - self.x, py - self.y
            best = np.sqrt(dx * dx + dy * dy)
            idx = here * (k + 1) - 1
            best = best + ~here * (self.far - best)
        else:
            best = np.full(self.n_agents, _BIG)
            idx = np.full(self.n_agents, -1, dtype=np.int64)
            px, py = np.zeros(self.n_agents), np.zeros(self.n_agents)
            for k in ks:
                ox, oy, here = self._obj(k)
                dx, dy = ox - self.x, oy - self.y
                d = np.sqrt(dx * dx + dy * dy) + ~here * _BIG
                closer = d < best
                best = np.minimum(best, d)
                idx += closer * (k - idx)
                px += closer * (ox - px)
                py += closer * (oy - py)
        # No true distance exceeds the diagonal: an absent target reads exactly ``far``.
        out = (idx, np.minimum(best, self.far), px, py)
        self._cache[key] = out
        return out

    def resolve(self, target: str) -> tuple[np.ndarray, np.ndarray]:
        """For every robot, the index of ``target`` in its copy (-1 when absent) and its true distance."""
        idx, d, _, _ = self._locate(target)
        return idx, d

    def sight(self, target: str) -> Sighting:
        """What every robot's sensors read of ``target`` this tick (computed once per tick)."""
        key = "sight:" + target
        hit = self._cache.get(key)
        if hit is not None:
            return hit  # type: ignore[return-value]
        idx, d, px, py = self._locate(target)
        present = idx >= 0
        dx, dy = px - self.x, py - self.y
        # The bearing is the angle of (dx, dy) in the robot's frame.
        fwd = dx * self.hc + dy * self.hs
        left = dy * self.hc - dx * self.hs
        bearing = np.arctan2(left, fwd)
        dist = d
        if self._noisy_sensors:
            z = self._noise("sight:" + target, (2, self.n_agents))
            dist = np.maximum(d * (1.0 + self.sensor_noise * z[0]), 0.0)
            bearing = wrap_angle(bearing + self.sensor_noise * z[1])
            c, s_ = cos_sin(bearing)
            ux, uy = c * self.hc - s_ * self.hs, s_ * self.hc + c * self.hs
        else:
            inv = 1.0 / np.maximum(d, 1e-12)
            ux, uy = dx * inv, dy * inv
        s = Sighting(
            present=present,
            distance=dist + ~present * (self.far - dist),
            bearing=bearing * present,
            ux=self.hc + present * (ux - self.hc),
            uy=self.hs + present * (uy - self.hs),
            true_distance=d,
            slot=idx,
        )
        self._cache[key] = s
        return s

    def visible(self, target: str) -> np.ndarray:
        """Whether each robot's camera sees ``target`` (bool, length ``n_agents``)."""
        key = "visible:" + target
        hit = self._cache.get(key)
        if hit is not None:
            return hit  # type: ignore[return-value]
        s = self.sight(target)
        vis = s.present & (s.true_distance <= self.camera_range) & (np.abs(s.bearing) <= self.fov / 2 + 1e-9)
        if self.occlusion and self._robot_obstacles and vis.any():
            who = np.flatnonzero(vis)
            q = self.obj_pos[self.copy_of[who], s.slot[who]]
            cols = [(ox[who], oy[who], r[who]) for ox, oy, r in self._robot_obstacles]
            vis[who] = ~_blocked(self.x[who], self.y[who], q[:, 0], q[:, 1], cols)
        self._cache[key] = vis
        return vis

    def touching(self, target: str) -> np.ndarray:
        """Whether each robot touches ``target`` as its sensors read the distance (bool)."""
        s = self.sight(target)
        return s.present & (s.distance <= self.contact_distance(target))

    def contact_distance(self, target: str) -> np.ndarray:
        """Centre distance at which each robot touches ``target`` (for every robot)."""
        idx, _ = self.resolve(target)
        return self.radius + self.obj_radius[np.maximum(idx, 0)] + CONTACT

    def sonar(self, agents: np.ndarray | None = None, rays: Sequence[int] = (0, 1, 2, 3)) -> np.ndarray:
        """Sonar readings of ``agents`` (default all), ``(k, len(rays))``; rays 0-3 are front, left, right, back.

        Rays are cast only for the robots and rays asked, once per tick.
        """
        full = self._cache.get("sonar")
        have = self._cache.get("sonar_have")
        if not isinstance(full, np.ndarray) or not isinstance(have, np.ndarray):
            full = np.zeros((self.n_agents, 4))
            have = np.zeros((4, self.n_agents), dtype=bool)
            self._cache["sonar"], self._cache["sonar_have"] = full, have
        idx = np.arange(self.n_agents) if agents is None else np.asarray(agents, dtype=np.int64)
        for j in rays:
            need = idx[np.flatnonzero(~have[j, idx])]
            if need.size:
                full[need, j] = self._cast(need, j)
                have[j, need] = True
        return full[np.ix_(idx, np.asarray(rays, dtype=np.int64))] if len(rays) < 4 else full[idx]

    def proximity(self, agents: np.ndarray, rays: Sequence[int], cap: float) -> np.ndarray:
        """Sonar readings of ``agents`` for ``rays`` clipped at ``cap`` metres: cheaper than ``sonar``.

        Only what is within ``cap`` matters, so far obstacles are never looked at;
        not cached (the one user per tick is a behaviour).
        """
        agents = np.asarray(agents, dtype=np.int64)
        return np.minimum(self._cast_rays(agents, rays, cap), cap)

    def _cast(self, idx: np.ndarray, ray: int, cap: float | None = None) -> np.ndarray:
        return self._cast_rays(idx, (ray,), cap)[:, 0]

    def _cast_rays(self, idx: np.ndarray, rays: Sequence[int], cap: float | None = None) -> np.ndarray:
        """Sonar rays ``rays`` of the robots ``idx``, ``(len(idx), len(rays))``; circles looked at once for all rays."""
        every = idx.size == self.n_agents  # the runtime hands batches in ascending order
        x, y = (self.x, self.y) if every else (self.x[idx], self.y[idx])
        hc, hs = (self.hc, self.hs) if every else (self.hc[idx], self.hs[idx])
        circles = self._robot_obstacles if every else [(ox[idx], oy[idx], r[idx]) for ox, oy, r in self._robot_obstacles]
        if self.per_copy > 1:
            P = self.per_copy
            circles = list(circles)
            base = idx - idx % P
            for j in range(P):
                other = base + j
                circles.append((self.x[other], self.y[other], np.where(other == idx, 0.0, self.radius[other])))
        # Circles farther than the longest reading (noise included) cannot change it.
        longest = float(self.sonar_range.max()) if cap is None else cap
        reach = longest * (1.0 + 5.0 * float(self.sensor_noise.max())) + float(self.radius.max())
        close = []
        dense = []
        for ox, oy, r in circles:
            rx, ry = ox - x, oy - y
            lim = reach + r
            d2 = rx * rx + ry * ry
            inside = d2 < lim * lim
            near = np.flatnonzero(inside)
            if 4 * near.size > idx.size:
                # Near most robots: arithmetic over all of them beats gathering the near ones.
                dense.append((rx, ry, d2 - r * r, inside & (r > 0)))
            elif near.size:
                rn = r[near]
                close.append((near, rx[near], ry[near], d2[near] - rn * rn, rn > 0))
        rng = self.sonar_range[idx]
        rad = self.radius[idx]
        out = np.empty((idx.size, len(rays)))
        for col, ray in enumerate(rays):
            c, s = _SONAR_ROT[ray]
            ux, uy = hc * c - hs * s, hs * c + hc * s
            with np.errstate(divide="ignore"):
                # abs() turns -0.0 into +0.0, so a ray along a wall reaches it at +inf.
                t = np.minimum(
                    (x + (ux >= 0) * (self.width - 2 * x)) / np.abs(ux),
                    (y + (uy >= 0) * (self.height - 2 * y)) / np.abs(uy),
                )
            t = np.minimum(t, _BIG)
            for rx, ry, cn, solid in dense:
                b = rx * ux + ry * uy
                disc = b * b - cn
                hit = np.maximum(b - np.sqrt(np.maximum(disc, 0.0)), 0.0)
                t = np.minimum(t, hit + ~((disc >= 0) & (b >= 0) & solid) * _BIG)
            for near, rxn, ryn, cn, solid in close:
                b = rxn * ux[near] + ryn * uy[near]  # how far along the ray the circle's centre lies
                disc = b * b - cn
                hit = np.maximum(b - np.sqrt(np.maximum(disc, 0.0)), 0.0)  # inside a circle: 0
                tn = t[near]
                t[near] = np.where((disc >= 0) & (b >= 0) & solid & (hit < tn), hit, tn)
            o = np.clip(t - rad, 0.0, rng)
            if self._noisy_sensors:
                z = self._noise(f"sonar{ray}", (self.n_agents,))[idx]
                o = np.clip(o * (1.0 + self.sensor_noise[idx] * z), 0.0, rng)
            out[:, col] = o
        return out

    def gone(self, name: str) -> np.ndarray:
        """Per copy: whether the visitor ``name`` has made its last visit and left."""
        return self.phase[:, self.object_names.index(name)] == _GONE

    # ------------------------------------------------------------------ steering help for behaviours

    def steer(self, agents: np.ndarray, gx: np.ndarray, gy: np.ndarray, goal_distance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A direction (arena frame) toward the unit vectors ``(gx, gy)`` that goes around obstacles.

        Obstacles ahead and nearer than the goal add a push along their tangent
        on the goal's side, so a robot circles a round obstacle instead of
        stopping against it.
        """
        cols = [(ox[agents], oy[agents], r[agents]) for ox, oy, r in self._robot_obstacles]
        return _steer(self.x[agents], self.y[agents], gx, gy, goal_distance, self.radius[agents], cols)

    def relative(self, agents: np.ndarray, ux: np.ndarray, uy: np.ndarray) -> np.ndarray:
        """The angle of the arena-frame directions ``(ux, uy)`` relative to each robot's heading."""
        hc, hs = self.hc[agents], self.hs[agents]
        return np.arctan2(uy * hc - ux * hs, ux * hc + uy * hs)

    # ------------------------------------------------------------------ the step

    def apply(self, actions: np.ndarray) -> None:
        actions = np.asarray(actions, dtype=float)
        if actions.shape != (self.n_agents, self.action_size):
            raise WorldError(
                f"actions must have shape ({self.n_agents}, {self.action_size}): one (v, w) per robot. "
                f"Got {actions.shape}."
            )
        self._events()
        a = np.nan_to_num(actions, nan=0.0, posinf=0.0, neginf=0.0)
        v = np.clip(a[:, 0], -self.max_speed, self.max_speed)
        w = np.clip(a[:, 1], -self.max_turn, self.max_turn)
        if self._noisy_actuators:
            z = self.rng.standard_normal((2, self.n_agents))
            v = v * (1.0 + self.actuator_noise * z[0])
            w = w + self.actuator_noise * self.max_turn * z[1]
        self.v, self.w = v, w
        dt = self.dt
        mc, ms = cos_sin(self.heading + 0.5 * w * dt)
        x = self.x + v * mc * dt
        y = self.y + v * ms * dt
        self.heading = wrap_angle(self.heading + w * dt)
        self.hc, self.hs = cos_sin(self.heading)
        x, y, bumped = self._collide(x, y)
        self.x, self.y = x, y
        self.bumped = bumped
        self.bumps += bumped
        self._move_objects()
        self.tick += 1
        self._cache = {}
        # Violations: robots within the reach of a present object, after everyone moved.
        if self._reaching:
            inside = np.zeros(self.n_agents, dtype=bool)
            for k in self._reaching:
                ox, oy, here = self._obj(k)
                dx, dy = ox - self.x, oy - self.y
                inside |= here & (dx * dx + dy * dy <= self.obj_reach[k] ** 2)
            self.violations += inside

    def _collide(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r = self.radius
        bumped = np.zeros(self.n_agents, dtype=bool)
        for rnd in range(2):
            # A second round settles bodies pushed from one obstacle into another or into a wall.
            if rnd and not bumped.any():
                break
            for ox, oy, orad in self._robot_obstacles:
                x, y, over = _push_out(x, y, r, ox, oy, orad)
                bumped |= over
            if self.per_copy > 1:
                P = self.per_copy
                base = np.arange(self.n_agents) - np.arange(self.n_agents) % P
                dx_all = np.zeros(self.n_agents)
                dy_all = np.zeros(self.n_agents)
                for j in range(P):
                    other = base + j
                    dx, dy = x - x[other], y - y[other]
                    d = np.sqrt(dx * dx + dy * dy)
                    lim = r + r[other]
                    over = (other != np.arange(self.n_agents)) & (d < lim)
                    if over.any():
                        # Coincident robots part along x, the lower index to the left.
                        ux = np.where(d > 1e-9, dx / np.where(d > 1e-9, d, 1.0), np.sign(np.arange(self.n_agents) - other))
                        uy = np.where(d > 1e-9, dy / np.where(d > 1e-9, d, 1.0), 0.0)
                        push = np.where(over, (lim - d) / 2, 0.0)
                        dx_all += push * ux
                        dy_all += push * uy
                        bumped |= over
                x, y = x + dx_all, y + dy_all
            cx = np.clip(x, r, self.width - r)
            cy = np.clip(y, r, self.height - r)
            bumped |= (cx != x) | (cy != y)
            x, y = cx, cy
        return x, y, bumped

    def _events(self) -> None:
        """Captures, deliveries and kicks, judged on the positions the robots acted on."""
        cp = self.copy_of
        for k in self._capturable:
            ox, oy, here = self._obj(k)
            dx, dy = ox - self.x, oy - self.y
            reach = self.radius + self.obj_radius[k] + CONTACT
            hit = here & (dx * dx + dy * dy <= reach * reach)
            if not hit.any():
                continue
            who = np.flatnonzero(hit)
            # One capturer per copy: the robot with the lowest index.
            copies, first = np.unique(cp[who], return_index=True)
            i = who[first]
            self.carrying[i] += 1
            self.captures[i] += 1
            self.present[copies, k] = False
            gap = self._respawn[k]
            self.appear_at[copies, k] = _NEVER if gap is None else self.tick + gap
        if self._bases and (self.carrying > 0).any():
            at = np.zeros(self.n_agents, dtype=bool)
            for k in self._bases:
                ox, oy, here = self._obj(k)
                dx, dy = ox - self.x, oy - self.y
                reach = self.radius + self.obj_radius[k] + CONTACT
                at |= here & (dx * dx + dy * dy <= reach * reach)
            home = at & (self.carrying > 0)
            self.delivered[home] += self.carrying[home]
            self.carrying[home] = 0
            self.first_delivery[home & (self.first_delivery < 0)] = self.tick
        for k in self._kickable:
            ox, oy, here = self._obj(k)
            dx, dy = ox - self.x, oy - self.y
            d = np.sqrt(dx * dx + dy * dy)
            reach = self.radius + self.obj_radius[k] + CONTACT
            hit = here & (d <= reach) & (dx * self.hc + dy * self.hs > 0) & (self.v > 0)
            if hit.any():
                i = np.flatnonzero(hit)
                speed = 2.0 * self.v[i] / np.maximum(d[i], 1e-9)
                np.add.at(self.obj_vel[:, k, 0], cp[i], speed * dx[i])
                np.add.at(self.obj_vel[:, k, 1], cp[i], speed * dy[i])

    def _move_objects(self) -> None:
        if not self._moving:
            return
        rng, dt = self.rng, self.dt
        for k in self._wanderers:
            # A random walk of the heading at constant speed, bouncing off walls and obstacles.
            rows = np.flatnonzero(self.present[:, k])
            if not rows.size:
                continue
            sel: slice | np.ndarray = slice(None) if rows.size == self.copies else rows  # all: no gathers
            h = self.obj_heading[sel, k] + rng.normal(0.0, 0.3, rows.size)
            c, s = cos_sin(h)
            step = self.obj_speed[k] * dt
            x, y, h = self._bounce(rows, k, self.obj_pos[sel, k, 0] + step * c, self.obj_pos[sel, k, 1] + step * s, h)
            self.obj_pos[sel, k, 0], self.obj_pos[sel, k, 1] = x, y
            self.obj_heading[sel, k] = wrap_angle(h)
        for k in self._kickable:
            # Kicked objects roll, slow down and bounce.
            rows = np.flatnonzero(self.present[:, k] & (self.obj_vel[:, k] != 0).any(axis=1))
            if not rows.size:
                continue
            vx, vy = self.obj_vel[rows, k, 0], self.obj_vel[rows, k, 1]
            x = self.obj_pos[rows, k, 0] + vx * dt
            y = self.obj_pos[rows, k, 1] + vy * dt
            r = self.obj_radius[k]
            vx = np.where((x < r) | (x > self.width - r), -vx, vx)
            vy = np.where((y < r) | (y > self.height - r), -vy, vy)
            x, y, _ = self._bounce(rows, k, x, y, np.arctan2(vy, vx))
            slow = np.where(np.abs(vx) + np.abs(vy) < 1e-3, 0.0, 0.9)
            self.obj_pos[rows, k, 0], self.obj_pos[rows, k, 1] = x, y
            self.obj_vel[rows, k, 0], self.obj_vel[rows, k, 1] = vx * slow, vy * slow
        for k in self._visitors:
            ph = self.phase[:, k]
            rows = np.flatnonzero(self.present[:, k] & ((ph == _INBOUND) | (ph == _OUTBOUND)))
            if rows.size:
                self._walk(rows, k)
        # Appearances: respawns and first entries.
        due = ~self.present & (self.appear_at <= self.tick + 1) & (self.phase != _GONE)
        if due.any():
            self._appear(due)

    def _obstacles_of(self, rows: np.ndarray) -> Circles:
        """The obstacles of copies ``rows`` as columns (no copying when ``rows`` are all the copies)."""
        if rows.size == self.copies:
            return self._copy_obstacles
        return [(ox[rows], oy[rows], r[rows]) for ox, oy, r in self._copy_obstacles]

    def _bounce(
        self, rows: np.ndarray, k: int, x: np.ndarray, y: np.ndarray, h: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Object ``k`` of copies ``rows`` kept inside the walls and off the obstacles; headings turned away."""
        r = float(self.obj_radius[k])
        hit_x = (x < r) | (x > self.width - r)
        hit_y = (y < r) | (y > self.height - r)
        h = h + hit_x * (math.pi - 2 * h)  # mirror in a vertical wall
        h = h - hit_y * (2 * h)  # mirror in a horizontal wall
        x = np.clip(x, r, self.width - r)
        y = np.clip(y, r, self.height - r)
        x0, y0 = x, y
        for ox, oy, orad in self._obstacles_of(rows):
            x, y, _ = _push_out(x, y, r, ox, oy, orad)
        pushed = np.flatnonzero((x != x0) | (y != y0))
        if pushed.size:
            h = h.copy()
            h[pushed] = np.arctan2(y[pushed] - y0[pushed], x[pushed] - x0[pushed])
        return x, y, h

    def _walk(self, rows: np.ndarray, k: int) -> None:
        """Visitor ``k`` of copies ``rows`` steps toward its waypoint; at the exit it leaves."""
        px, py = self.obj_pos[rows, k, 0], self.obj_pos[rows, k, 1]
        wx, wy = self.waypoint[rows, k, 0], self.waypoint[rows, k, 1]
        tx, ty = wx - px, wy - py
        dist = np.sqrt(tx * tx + ty * ty)
        safe = np.maximum(dist, 1e-9)
        r = float(self.obj_radius[k])
        cols = self._obstacles_of(rows)
        hx, hy = _steer(px, py, tx / safe, ty / safe, dist, np.full(rows.size, r), cols)
        spd = self.obj_speed[k] * self.dt
        move = np.minimum(spd, dist)
        px, py = px + move * hx, py + move * hy
        for ox, oy, orad in cols:
            px, py, _ = _push_out(px, py, r, ox, oy, orad)
        self.obj_pos[rows, k, 0], self.obj_pos[rows, k, 1] = px, py
        self.obj_heading[rows, k] = np.arctan2(hy, hx)
        arrived = (wx - px) ** 2 + (wy - py) ** 2 <= max(spd, 0.1) ** 2
        if not arrived.any():
            return
        phase = self.phase[rows, k]
        out = rows[arrived & (phase == _OUTBOUND)]
        if out.size:
            self.present[out, k] = False
            again = self.visits_left[out, k] > 0
            self.phase[out, k] = np.where(again, _WAITING, _GONE)
            lo, hi = self.object_specs[k].appear
            for w_ in out[again]:
                self.appear_at[w_, k] = self.tick + 1 + int(self.rng.integers(lo, hi + 1))
        back = rows[arrived & (phase == _INBOUND)]
        if back.size:
            mask = np.zeros_like(self.present)
            mask[back, k] = True
            self.phase[back, k] = _OUTBOUND
            self.waypoint[back, k] = self._edge_points(mask)

    def _appear(self, due: np.ndarray) -> None:
        P = self.per_copy
        for k in np.flatnonzero(due.any(axis=0)):
            rows = np.flatnonzero(due[:, k])
            if self._motion[k] == 2:
                mask = np.zeros_like(due)
                mask[rows, k] = True
                self.obj_pos[rows, k] = self._edge_points(mask)
                inner = self._free_points(float(self.obj_radius[k]) + 0.2, (), clear=0.0, inner=0.3, rows=rows)
                self.waypoint[rows, k] = inner
                self.phase[rows, k] = _INBOUND
                self.visits_left[rows, k] -= 1
            else:
                robots = [
                    (np.stack([self.x[rows * P + j], self.y[rows * P + j]], axis=-1), float(self.radius.max()))
                    for j in range(P)
                ]
                self.obj_pos[rows, k] = self._free_points(float(self.obj_radius[k]), robots, clear=1.5, rows=rows)
                self.obj_heading[rows, k] = self.rng.uniform(-math.pi, math.pi, rows.size)
            self.present[rows, k] = True
            self.appear_at[rows, k] = _NEVER

    def _edge_points(self, mask: np.ndarray, tries: int = 12) -> np.ndarray:
        """For each True (copy, object) in ``mask``: the edge point farthest from that copy's robots."""
        w_idx, k_idx = np.nonzero(mask)
        n = len(w_idx)
        W, H = self.width, self.height
        per = 2 * (W + H)
        u = self.rng.uniform(0.0, per, (n, tries))
        r = self.obj_radius[k_idx][:, None]
        # Walk the perimeter counter-clockwise from (0, 0): bottom, right, top, left.
        x = np.where(u < W, u, np.where(u < W + H, W, np.where(u < 2 * W + H, 2 * W + H - u, 0.0)))
        y = np.where(u < W, 0.0, np.where(u < W + H, u - W, np.where(u < 2 * W + H, H, per - u)))
        x = np.clip(x, r, W - r)
        y = np.clip(y, r, H - r)
        P = self.per_copy
        d = np.full((n, tries), np.inf)
        for j in range(P):
            rx = self.x[w_idx * P + j][:, None]
            ry = self.y[w_idx * P + j][:, None]
            d = np.minimum(d, (x - rx) ** 2 + (y - ry) ** 2)
        best = d.argmax(axis=1)
        i = np.arange(n)
        return np.stack([x[i, best], y[i, best]], axis=-1)


# ----------------------------------------------------------------------------- geometry


def _push_out(
    x: np.ndarray, y: np.ndarray, r: np.ndarray | float, ox: np.ndarray, oy: np.ndarray, orad: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Bodies at (x, y) of radius r moved out of one circle each; and which were inside."""
    dx, dy = x - ox, y - oy
    lim = orad + r
    over = dx * dx + dy * dy < lim * lim
    if not over.any():
        return x, y, over
    # Few bodies overlap at a time: work on those alone.
    i = np.flatnonzero(over)
    dxi, dyi = dx[i], dy[i]
    d = np.sqrt(dxi * dxi + dyi * dyi)
    ok = d > 1e-9
    safe = np.where(ok, d, 1.0)
    push = (lim if np.ndim(lim) == 0 else lim[i]) - d
    x, y = x.copy(), y.copy()
    x[i] += push * np.where(ok, dxi / safe, 1.0)
    y[i] += push * np.where(ok, dyi / safe, 0.0)
    return x, y, over


def _blocked(px: np.ndarray, py: np.ndarray, qx: np.ndarray, qy: np.ndarray, circles: Circles) -> np.ndarray:
    """Whether the segments p→q pass through one of the circles."""
    dx, dy = qx - px, qy - py
    L2 = np.maximum(dx * dx + dy * dy, 1e-12)
    out = np.zeros(len(px), dtype=bool)
    for ox, oy, r in circles:
        t = np.clip(((ox - px) * dx + (oy - py) * dy) / L2, 0.0, 1.0)
        cx, cy = px + t * dx - ox, py + t * dy - oy
        out |= cx * cx + cy * cy < r * r
    return out


def _steer(
    px: np.ndarray,
    py: np.ndarray,
    gx: np.ndarray,
    gy: np.ndarray,
    goal_distance: np.ndarray,
    radius: np.ndarray,
    circles: Circles,
) -> tuple[np.ndarray, np.ndarray]:
    """Unit directions toward the unit vectors ``(gx, gy)``, bent around the circles in the way."""
    hx, hy = gx.astype(float), gy.astype(float)
    influence = 0.8
    for ox, oy, orad in circles:
        rx, ry = px - ox, py - oy  # from the obstacle's centre to the body
        d = np.sqrt(rx * rx + ry * ry)
        safe = np.maximum(d, 1e-9)
        nx, ny = rx / safe, ry / safe
        gap = d - orad - radius
        towards = -(nx * gx + ny * gy)  # > 0: the obstacle lies on the way to the goal
        relevant = (gap < influence) & (towards > 0) & (d - orad < goal_distance)
        wgt = relevant * np.clip(1.0 - gap / influence, 0.0, 1.0)
        # The tangent on the goal's side; exactly head-on, pass on the left.
        side = 2.0 * (-ny * gx + nx * gy >= 0) - 1.0
        push = np.clip(-gap / 0.1, 0.0, 1.0)  # pressed against it: also move out
        hx = hx + 2.0 * wgt * side * -ny + push * nx
        hy = hy + 2.0 * wgt * side * nx + push * ny
    inv = 1.0 / np.maximum(np.sqrt(hx * hx + hy * hy), 1e-12)
    return hx * inv, hy * inv

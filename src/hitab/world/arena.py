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

__all__ = ["CONTACT", "MOTIONS", "Arena", "ObjectSpec", "RobotSpec", "Sighting", "wrap_angle"]

TAU = 2.0 * math.pi
CONTACT = 0.05
"""Bodies closer than this (surface to surface, metres) touch."""
AHEAD = 0.5
"""``obstacle_ahead`` is true when the front sonar reads less than this (metres)."""
MOTIONS = ("still", "wander", "visit")
SONAR_ANGLES = np.array([0.0, math.pi / 4, -math.pi / 4, math.pi])
SONARS = ("sonar_front", "sonar_left", "sonar_right", "sonar_back")
_NEAREST = re.compile(r"^nearest\(([A-Za-z_][A-Za-z0-9_\-]*)\)$")
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_\-]*$")
_NEVER = np.iinfo(np.int64).max


def wrap_angle(a: np.ndarray | float) -> np.ndarray:
    """Angles wrapped into ``(-pi, pi]``."""
    w = np.mod(np.asarray(a, dtype=float) + math.pi, TAU) - math.pi
    return np.where(w == -math.pi, math.pi, w)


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
    bearing: np.ndarray
    true_distance: np.ndarray
    index: np.ndarray
    """The object index in the robot's copy, -1 when absent."""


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
        self._kind_index = {k: np.array([i for i, o in enumerate(self.object_kinds) if o == k]) for k in kinds}
        self.fixed_obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 3)
        self.random_obstacles = int(random_obstacles)
        self.obstacle_radius = (float(obstacle_radius[0]), float(obstacle_radius[1]))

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
        self.robot_kinds = [s.kind for s in specs]
        self.copy_of = np.arange(self.n_agents) // self.per_copy

        objs = self.object_specs
        self.obj_radius = np.array([o.radius for o in objs], dtype=float)
        self.obj_speed = np.array([o.speed for o in objs], dtype=float)
        self.obj_reach = np.array([o.reach for o in objs], dtype=float)
        self._motion = np.array([MOTIONS.index(o.motion) for o in objs], dtype=np.int64)
        self._capturable = np.array([o.capturable for o in objs], dtype=bool)
        self._base = np.array([o.base for o in objs], dtype=bool)
        self._kickable = np.array([o.kickable for o in objs], dtype=bool)
        self._respawn = np.array([_NEVER if o.respawn is None else o.respawn for o in objs], dtype=np.int64)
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
            lo, hi = self.obstacle_radius
            r = rng.uniform(lo, hi, (W, m))
            x = rng.uniform(hi + 0.5, self.width - hi - 0.5, (W, m))
            y = rng.uniform(hi + 0.5, self.height - hi - 0.5, (W, m))
            self.obstacles = np.concatenate([fixed, np.stack([x, y, r], axis=-1)], axis=1)
        else:
            self.obstacles = np.array(fixed, dtype=float)
        # Objects.
        self.obj_pos = np.zeros((W, K, 2))
        self.obj_heading = rng.uniform(-math.pi, math.pi, (W, K))
        self.obj_vel = np.zeros((W, K, 2))
        self.present = np.zeros((W, K), dtype=bool)
        self.phase = np.zeros((W, K), dtype=np.int64)  # visit: 0 waiting, 1 inbound, 2 outbound, 3 gone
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
            fixed_pose = np.array([s.start is not None for s in (self.robot_specs[i] for i in idx)])
            pts = self._free_points(self.radius[idx].max(), placed, clear=1.0)
            h = rng.uniform(-math.pi, math.pi, W)
            if fixed_pose.any():
                poses = np.array([self.robot_specs[i].start or (0.0, 0.0, 0.0) for i in idx])
                pts = np.where(fixed_pose[:, None], poses[:, :2], pts)
                h = np.where(fixed_pose, poses[:, 2], h)
            self.x[idx], self.y[idx], self.heading[idx] = pts[:, 0], pts[:, 1], wrap_angle(h)
            placed.append((pts, float(self.radius[idx].max())))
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

    def _free_points(
        self,
        radius: float,
        avoid: Sequence[tuple[np.ndarray, float]],
        *,
        clear: float,
        tries: int = 48,
        inner: float = 0.0,
    ) -> np.ndarray:
        """One random point per copy inside the walls, off the obstacles, ``clear`` of ``avoid`` (W, 2).

        ``inner`` keeps the points that fraction of the arena away from each wall.
        """
        W = self.copies
        mx = max(radius + 0.1, inner * self.width)
        my = max(radius + 0.1, inner * self.height)
        c = np.stack(
            [self.rng.uniform(mx, self.width - mx, (W, tries)), self.rng.uniform(my, self.height - my, (W, tries))],
            axis=-1,
        )
        ob = self.obstacles
        slack = np.full((W, tries), np.inf)
        if ob.shape[1]:
            d = np.linalg.norm(c[:, :, None, :] - ob[:, None, :, :2], axis=-1) - ob[:, None, :, 2] - radius - 0.1
            slack = np.minimum(slack, d.min(axis=2))
        for pts, r in avoid:
            d = np.linalg.norm(c - pts[:, None, :], axis=-1) - r - radius - clear
            slack = np.minimum(slack, d)
        ok = slack >= 0
        pick = np.where(ok.any(axis=1), ok.argmax(axis=1), slack.argmax(axis=1))
        return c[np.arange(W), pick]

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
            s = self.sight(args["T"])
            if feature == "present":
                return s.present[agents].astype(float)
            if feature == "visible":
                return self.visible(args["T"])[agents].astype(float)
            if feature == "distance_to":
                return s.distance[agents]
            if feature == "bearing_to":
                return s.bearing[agents]
            if feature == "near":
                return (s.present & (s.distance <= self.near_radius))[agents].astype(float)
            return self.touching(args["T"])[agents].astype(float)
        if feature in SONARS:
            return self.sonar()[agents, SONARS.index(feature)]
        if feature == "obstacle_ahead":
            return (self.sonar()[agents, 0] < AHEAD).astype(float)
        if feature == "carrying":
            return (self.carrying[agents] > 0).astype(float)
        return self.bumped[agents].astype(float)

    # ------------------------------------------------------------------ sensing

    def _noise(self, what: str, shape: tuple[int, ...]) -> np.ndarray:
        key = [self._noise_key, self.tick, *what.encode()]
        return np.random.default_rng(key).standard_normal(shape)

    def resolve(self, target: str) -> tuple[np.ndarray, np.ndarray]:
        """For every robot, the index of ``target`` in its copy (-1 when absent) and its true distance."""
        key = "resolve:" + target
        hit = self._cache.get(key)
        if hit is not None:
            return hit  # type: ignore[return-value]
        cp = self.copy_of
        if target in self.object_names:
            k = self.object_names.index(target)
            p = self.obj_pos[cp, k]
            d = np.hypot(p[:, 0] - self.x, p[:, 1] - self.y)
            idx = np.where(self.present[cp, k], k, -1)
        else:
            m = _NEAREST.match(target)
            if not m or m.group(1) not in self._kind_index:
                raise WorldError(f"unknown target {target!r}; this arena has {self._targets}")
            ks = self._kind_index[m.group(1)]
            p = self.obj_pos[cp][:, ks]
            dd = np.hypot(p[..., 0] - self.x[:, None], p[..., 1] - self.y[:, None])
            dd = np.where(self.present[cp][:, ks], dd, np.inf)
            j = dd.argmin(axis=1)
            d = dd[np.arange(self.n_agents), j]
            idx = np.where(np.isfinite(d), ks[j], -1)
        d = np.where(idx >= 0, d, self.far)
        out = (idx, d)
        self._cache[key] = out
        return out

    def sight(self, target: str) -> Sighting:
        """What every robot's sensors read of ``target`` this tick (computed once per tick)."""
        key = "sight:" + target
        hit = self._cache.get(key)
        if hit is not None:
            return hit  # type: ignore[return-value]
        idx, d = self.resolve(target)
        present = idx >= 0
        k = np.maximum(idx, 0)
        p = self.obj_pos[self.copy_of, k]
        bearing = wrap_angle(np.arctan2(p[:, 1] - self.y, p[:, 0] - self.x) - self.heading)
        dist = d
        if self.sensor_noise.any():
            z = self._noise("sight:" + target, (2, self.n_agents))
            dist = np.maximum(d * (1.0 + self.sensor_noise * z[0]), 0.0)
            bearing = wrap_angle(bearing + self.sensor_noise * z[1])
        s = Sighting(
            present=present,
            distance=np.where(present, dist, self.far),
            bearing=np.where(present, bearing, 0.0),
            true_distance=d,
            index=idx,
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
        half = self.fov / 2 + 1e-9
        vis = s.present & (s.true_distance <= self.camera_range) & (np.abs(s.bearing) <= half)
        if self.occlusion and self.obstacles.shape[1] and vis.any():
            who = np.flatnonzero(vis)
            p = np.stack([self.x[who], self.y[who]], axis=-1)
            q = self.obj_pos[self.copy_of[who], s.index[who]]
            vis[who] = ~_blocked(p, q, self.obstacles[self.copy_of[who]])
        self._cache[key] = vis
        return vis

    def touching(self, target: str) -> np.ndarray:
        """Whether each robot touches ``target`` as its sensors read the distance (bool)."""
        s = self.sight(target)
        return s.present & (s.distance <= self.contact_distance(target))

    def contact_distance(self, target: str) -> np.ndarray:
        """Centre distance at which each robot touches ``target`` (its object's radius; 0 when absent)."""
        idx, _ = self.resolve(target)
        return self.radius + self.obj_radius[np.maximum(idx, 0)] + CONTACT

    def sonar(self) -> np.ndarray:
        """The four sonar readings of every robot, ``(n_agents, 4)``: front, left, right, back."""
        hit = self._cache.get("sonar")
        if hit is not None:
            return hit  # type: ignore[return-value]
        ang = self.heading[:, None] + SONAR_ANGLES[None, :]
        ux, uy = np.cos(ang), np.sin(ang)
        x, y = self.x[:, None], self.y[:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            tx = np.where(ux > 1e-12, (self.width - x) / ux, np.where(ux < -1e-12, -x / ux, np.inf))
            ty = np.where(uy > 1e-12, (self.height - y) / uy, np.where(uy < -1e-12, -y / uy, np.inf))
        t = np.minimum(tx, ty)
        ob = self.obstacles[self.copy_of]  # (N, M, 3)
        if ob.shape[1]:
            t = np.minimum(t, _ray_circles(x, y, ux, uy, ob[:, None, :, 0], ob[:, None, :, 1], ob[:, None, :, 2]))
        if self.per_copy > 1:
            P = self.per_copy
            ox = self.x.reshape(self.copies, P)[self.copy_of]  # (N, P)
            oy = self.y.reshape(self.copies, P)[self.copy_of]
            orad = self.radius.reshape(self.copies, P)[self.copy_of]
            self_mask = (np.arange(self.n_agents) % P)[:, None] == np.arange(P)[None, :]
            orad = np.where(self_mask, 0.0, orad)
            t = np.minimum(t, _ray_circles(x, y, ux, uy, ox[:, None, :], oy[:, None, :], orad[:, None, :]))
        r = np.clip(t - self.radius[:, None], 0.0, self.sonar_range[:, None])
        if self.sensor_noise.any():
            z = self._noise("sonar", r.shape)
            r = np.clip(r * (1.0 + self.sensor_noise[:, None] * z), 0.0, self.sonar_range[:, None])
        self._cache["sonar"] = r
        return r

    # ------------------------------------------------------------------ steering help for behaviours

    def steer(self, agents: np.ndarray, goal: np.ndarray, goal_distance: np.ndarray) -> np.ndarray:
        """A heading (world frame) toward unit directions ``goal`` (k, 2) that goes around obstacles.

        Obstacles ahead and nearer than the goal add a push along their tangent
        on the goal's side, so a robot circles a round obstacle instead of
        stopping against it.
        """
        return _steer(
            np.stack([self.x[agents], self.y[agents]], axis=-1),
            goal,
            goal_distance,
            self.obstacles[self.copy_of[agents]],
            self.radius[agents],
        )

    # ------------------------------------------------------------------ the step

    def apply(self, actions: np.ndarray) -> None:
        actions = np.asarray(actions, dtype=float)
        if actions.shape != (self.n_agents, self.action_size):
            raise WorldError(
                f"actions must have shape ({self.n_agents}, {self.action_size}): one (v, w) per robot. "
                f"Got {actions.shape}."
            )
        self._events()
        rng = self.rng
        a = np.nan_to_num(actions, nan=0.0, posinf=0.0, neginf=0.0)
        v = np.clip(a[:, 0], -self.max_speed, self.max_speed)
        w = np.clip(a[:, 1], -self.max_turn, self.max_turn)
        if self.actuator_noise.any():
            z = rng.standard_normal((2, self.n_agents))
            v = v * (1.0 + self.actuator_noise * z[0])
            w = w + self.actuator_noise * self.max_turn * z[1]
        self.v, self.w = v, w
        dt = self.dt
        mid = self.heading + 0.5 * w * dt
        x = self.x + v * np.cos(mid) * dt
        y = self.y + v * np.sin(mid) * dt
        self.heading = wrap_angle(self.heading + w * dt)
        x, y, bumped = self._collide(x, y)
        self.x, self.y = x, y
        self.bumped = bumped
        self.bumps += bumped
        self._move_objects()
        self.tick += 1
        self._cache = {}
        # Violations: robots within the reach of a present object, after everyone moved.
        if len(self.obj_reach) and (self.obj_reach > 0).any():
            ks = np.flatnonzero(self.obj_reach > 0)
            p = self.obj_pos[self.copy_of][:, ks]
            d = np.hypot(p[..., 0] - self.x[:, None], p[..., 1] - self.y[:, None])
            inside = self.present[self.copy_of][:, ks] & (d <= self.obj_reach[ks][None, :])
            self.violations += inside.any(axis=1)

    def _collide(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        r = self.radius
        bumped = np.zeros(self.n_agents, dtype=bool)
        ob = self.obstacles[self.copy_of]
        for _ in range(2):
            if ob.shape[1]:
                dx, dy = x[:, None] - ob[..., 0], y[:, None] - ob[..., 1]
                d = np.hypot(dx, dy)
                lim = ob[..., 2] + r[:, None]
                over = d < lim
                if over.any():
                    safe = np.where(d > 1e-9, d, 1.0)
                    push = np.where(over, lim - d, 0.0)
                    ux = np.where(d > 1e-9, dx / safe, 1.0)
                    uy = np.where(d > 1e-9, dy / safe, 0.0)
                    x = x + (push * ux).sum(axis=1)
                    y = y + (push * uy).sum(axis=1)
                    bumped |= over.any(axis=1)
            if self.per_copy > 1:
                P = self.per_copy
                X, Y, R = x.reshape(-1, P), y.reshape(-1, P), r.reshape(-1, P)
                dx, dy = X[:, :, None] - X[:, None, :], Y[:, :, None] - Y[:, None, :]
                d = np.hypot(dx, dy)
                lim = R[:, :, None] + R[:, None, :]
                over = (d < lim) & ~np.eye(P, dtype=bool)[None]
                if over.any():
                    safe = np.where(d > 1e-9, d, 1.0)
                    # Coincident robots part along a fixed direction set by their order.
                    sign = np.sign(np.arange(P)[:, None] - np.arange(P)[None, :])[None]
                    ux = np.where(d > 1e-9, dx / safe, sign)
                    uy = np.where(d > 1e-9, dy / safe, 0.0)
                    push = np.where(over, (lim - d) / 2, 0.0)
                    x = x + (push * ux).sum(axis=2).reshape(-1)
                    y = y + (push * uy).sum(axis=2).reshape(-1)
                    bumped |= over.any(axis=2).reshape(-1)
            cx = np.clip(x, r, self.width - r)
            cy = np.clip(y, r, self.height - r)
            bumped |= (cx != x) | (cy != y)
            x, y = cx, cy
        return x, y, bumped

    def _events(self) -> None:
        """Captures and deliveries, judged on the positions the robots acted on."""
        if not len(self.object_specs):
            return
        cp = self.copy_of
        if self._capturable.any():
            ks = np.flatnonzero(self._capturable)
            p = self.obj_pos[cp][:, ks]
            d = np.hypot(p[..., 0] - self.x[:, None], p[..., 1] - self.y[:, None])
            hit = self.present[cp][:, ks] & (d <= (self.radius[:, None] + self.obj_radius[ks][None, :] + CONTACT))
            if hit.any():
                i, j = np.nonzero(hit)  # row-major: for one object, the lowest robot index comes first
                key = cp[i] * len(ks) + j
                _, first = np.unique(key, return_index=True)
                i, j = i[first], ks[j[first]]
                self.carrying[i] += 1
                self.captures[i] += 1
                self.present[cp[i], j] = False
                gap = self._respawn[j]
                self.appear_at[cp[i], j] = np.where(gap == _NEVER, _NEVER, self.tick + np.minimum(gap, _NEVER - self.tick))
        if self._base.any() and (self.carrying > 0).any():
            ks = np.flatnonzero(self._base)
            p = self.obj_pos[cp][:, ks]
            d = np.hypot(p[..., 0] - self.x[:, None], p[..., 1] - self.y[:, None])
            at = (self.present[cp][:, ks] & (d <= self.radius[:, None] + self.obj_radius[ks][None, :] + CONTACT)).any(axis=1)
            who = at & (self.carrying > 0)
            self.delivered[who] += self.carrying[who]
            self.carrying[who] = 0
            self.first_delivery[who & (self.first_delivery < 0)] = self.tick
        if self._kickable.any():
            ks = np.flatnonzero(self._kickable)
            p = self.obj_pos[cp][:, ks]
            dx, dy = p[..., 0] - self.x[:, None], p[..., 1] - self.y[:, None]
            d = np.hypot(dx, dy)
            ahead = (dx * np.cos(self.heading)[:, None] + dy * np.sin(self.heading)[:, None]) > 0
            hit = self.present[cp][:, ks] & ahead & (d <= self.radius[:, None] + self.obj_radius[ks][None, :] + CONTACT)
            hit &= (self.v > 0)[:, None]
            if hit.any():
                i, j = np.nonzero(hit)
                safe = np.maximum(d[i, j], 1e-9)
                speed = 2.0 * self.v[i]
                np.add.at(self.obj_vel, (cp[i], ks[j], 0), speed * dx[i, j] / safe)
                np.add.at(self.obj_vel, (cp[i], ks[j], 1), speed * dy[i, j] / safe)

    def _move_objects(self) -> None:
        K = len(self.object_specs)
        if not K:
            return
        rng, dt = self.rng, self.dt
        W = self.copies
        pos, mot = self.obj_pos, self._motion
        r = self.obj_radius[None, :]
        # Wanderers: a random walk of the heading at constant speed.
        wander = self.present & (mot == 1)[None, :]
        turn = rng.normal(0.0, 0.3, (W, K))
        self.obj_heading = wrap_angle(self.obj_heading + np.where(wander, turn, 0.0))
        step = np.where(wander, self.obj_speed[None, :] * dt, 0.0)
        # Kicked objects roll and slow down.
        roll = self.present & self._kickable[None, :]
        pos[..., 0] += step * np.cos(self.obj_heading) + np.where(roll, self.obj_vel[..., 0] * dt, 0.0)
        pos[..., 1] += step * np.sin(self.obj_heading) + np.where(roll, self.obj_vel[..., 1] * dt, 0.0)
        self.obj_vel *= 0.9
        # Visitors walk to their waypoint, then to an exit, then leave.
        walking = self.present & (mot == 2)[None, :] & ((self.phase == 1) | (self.phase == 2))
        if walking.any():
            to = self.waypoint - pos
            dist = np.hypot(to[..., 0], to[..., 1])
            spd = self.obj_speed[None, :] * dt
            safe = np.maximum(dist, 1e-9)
            ux, uy = to[..., 0] / safe, to[..., 1] / safe
            w_idx, k_idx = np.nonzero(walking)
            goal = np.stack([ux[w_idx, k_idx], uy[w_idx, k_idx]], axis=-1)
            h = _steer(pos[w_idx, k_idx], goal, dist[w_idx, k_idx], self.obstacles[w_idx], self.obj_radius[k_idx])
            move = np.minimum(spd[0, k_idx], dist[w_idx, k_idx])
            pos[w_idx, k_idx, 0] += move * np.cos(h)
            pos[w_idx, k_idx, 1] += move * np.sin(h)
            arrived = np.zeros((W, K), dtype=bool)
            arrived[w_idx, k_idx] = np.hypot(*(self.waypoint[w_idx, k_idx] - pos[w_idx, k_idx]).T) <= spd[0, k_idx] + 1e-9
            out = arrived & (self.phase == 2)
            if out.any():
                self.present[out] = False
                again = out & (self.visits_left > 0)
                self.phase[out] = 3
                if again.any():
                    lo = np.array([o.appear[0] for o in self.object_specs])[None, :].repeat(W, 0)[again]
                    hi = np.array([o.appear[1] for o in self.object_specs])[None, :].repeat(W, 0)[again]
                    self.phase[again] = 0
                    self.appear_at[again] = self.tick + 1 + rng.integers(lo, hi + 1)
            turn_back = arrived & (self.phase == 1)
            if turn_back.any():
                self.phase[turn_back] = 2
                self.waypoint[turn_back] = self._edge_points(turn_back)
        # Walls and obstacles bounce wanderers and rollers; everything stays inside.
        lo_x, hi_x = r, self.width - r
        lo_y, hi_y = r, self.height - r
        hit_x = (pos[..., 0] < lo_x) | (pos[..., 0] > hi_x)
        hit_y = (pos[..., 1] < lo_y) | (pos[..., 1] > hi_y)
        self.obj_heading = np.where(hit_x, wrap_angle(math.pi - self.obj_heading), self.obj_heading)
        self.obj_heading = np.where(hit_y, wrap_angle(-self.obj_heading), self.obj_heading)
        self.obj_vel[..., 0] = np.where(hit_x, -self.obj_vel[..., 0], self.obj_vel[..., 0])
        self.obj_vel[..., 1] = np.where(hit_y, -self.obj_vel[..., 1], self.obj_vel[..., 1])
        pos[..., 0] = np.clip(pos[..., 0], lo_x, hi_x)
        pos[..., 1] = np.clip(pos[..., 1], lo_y, hi_y)
        ob = self.obstacles
        if ob.shape[1]:
            dx = pos[:, :, None, 0] - ob[:, None, :, 0]
            dy = pos[:, :, None, 1] - ob[:, None, :, 1]
            d = np.hypot(dx, dy)
            lim = ob[:, None, :, 2] + r[..., None]
            over = d < lim
            if over.any():
                safe = np.where(d > 1e-9, d, 1.0)
                push = np.where(over, lim - d, 0.0)
                pos[..., 0] += (push * np.where(d > 1e-9, dx / safe, 1.0)).sum(axis=2)
                pos[..., 1] += (push * np.where(d > 1e-9, dy / safe, 0.0)).sum(axis=2)
                bounced = over.any(axis=2)
                nx = (np.where(over, dx, 0.0)).sum(axis=2)
                ny = (np.where(over, dy, 0.0)).sum(axis=2)
                self.obj_heading = np.where(bounced, np.arctan2(ny, nx), self.obj_heading)
        # Appearances: respawns and first entries.
        due = ~self.present & (self.appear_at <= self.tick + 1) & (self.phase != 3)
        if due.any():
            self._appear(due)

    def _appear(self, due: np.ndarray) -> None:
        W = self.copies
        robots = [(np.stack([self.x, self.y], axis=-1).reshape(W, self.per_copy, 2)[:, j], float(self.radius.max()))
                  for j in range(self.per_copy)]
        for k in np.flatnonzero(due.any(axis=0)):
            rows = due[:, k]
            if self._motion[k] == 2:
                mask = np.zeros((W, len(self.object_specs)), dtype=bool)
                mask[:, k] = rows
                self.obj_pos[rows, k] = self._edge_points(mask)
                inner = self._free_points(float(self.obj_radius[k]) + 0.2, (), clear=0.0, inner=0.3)
                self.waypoint[rows, k] = inner[rows]
                self.phase[rows, k] = 1
                self.visits_left[rows, k] -= 1
            else:
                pts = self._free_points(float(self.obj_radius[k]), robots, clear=1.5)
                self.obj_pos[rows, k] = pts[rows]
                self.obj_heading[rows, k] = self.rng.uniform(-math.pi, math.pi, int(rows.sum()))
            self.present[rows, k] = True
            self.appear_at[rows, k] = _NEVER

    def _edge_points(self, mask: np.ndarray, tries: int = 12) -> np.ndarray:
        """For each True (copy, object) in ``mask``: the edge point farthest from that copy's robots."""
        w_idx, k_idx = np.nonzero(mask)
        n = len(w_idx)
        per = 2 * (self.width + self.height)
        u = self.rng.uniform(0.0, per, (n, tries))
        r = self.obj_radius[k_idx][:, None]
        x = np.where(u < self.width, u, np.where(u < self.width + self.height, self.width,
                     np.where(u < 2 * self.width + self.height, per - self.height - u, 0.0)))
        y = np.where(u < self.width, 0.0, np.where(u < self.width + self.height, u - self.width,
                     np.where(u < 2 * self.width + self.height, self.height, per - u)))
        x = np.clip(x, r, self.width - r)
        y = np.clip(y, r, self.height - r)
        P = self.per_copy
        rx = self.x.reshape(self.copies, P)[w_idx]
        ry = self.y.reshape(self.copies, P)[w_idx]
        d = np.hypot(x[:, :, None] - rx[:, None, :], y[:, :, None] - ry[:, None, :]).min(axis=2)
        best = d.argmax(axis=1)
        return np.stack([x[np.arange(n), best], y[np.arange(n), best]], axis=-1)


# ----------------------------------------------------------------------------- geometry


def _ray_circles(x: np.ndarray, y: np.ndarray, ux: np.ndarray, uy: np.ndarray,
                 cx: np.ndarray, cy: np.ndarray, cr: np.ndarray) -> np.ndarray:
    """Distance along each ray to the first of the circles (inf if none); rays broadcast against circles."""
    ox, oy = cx - x[..., None], cy - y[..., None]
    b = ox * ux[..., None] + oy * uy[..., None]
    c = ox * ox + oy * oy - cr * cr
    disc = b * b - c
    root = np.sqrt(np.maximum(disc, 0.0))
    t = np.where(c <= 0, np.where(cr > 0, 0.0, np.inf), b - root)
    t = np.where((disc >= 0) & (t >= 0) & (cr > 0), t, np.inf)
    return t.min(axis=-1)


def _blocked(p: np.ndarray, q: np.ndarray, ob: np.ndarray) -> np.ndarray:
    """Whether the segment p→q (k, 2) passes through one of the circles ``ob`` (k, M, 3)."""
    d = q - p
    L2 = np.maximum((d * d).sum(axis=1), 1e-12)
    rel = ob[..., :2] - p[:, None, :]
    t = np.clip((rel * d[:, None, :]).sum(axis=2) / L2[:, None], 0.0, 1.0)
    closest = p[:, None, :] + t[..., None] * d[:, None, :]
    gap = np.hypot(*(ob[..., :2] - closest).transpose(2, 0, 1))
    return (gap < ob[..., 2]).any(axis=1)


def _steer(p: np.ndarray, goal: np.ndarray, goal_distance: np.ndarray, ob: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """Headings toward ``goal`` (unit vectors) bent around the circles ``ob`` (k, M, 3) in the way."""
    gx, gy = goal[:, 0], goal[:, 1]
    if ob.shape[1] == 0 or len(p) == 0:
        return np.arctan2(gy, gx)
    rel = p[:, None, :] - ob[..., :2]  # from obstacle centre to the body
    d = np.hypot(rel[..., 0], rel[..., 1])
    safe = np.maximum(d, 1e-9)
    nx, ny = rel[..., 0] / safe, rel[..., 1] / safe
    gap = d - ob[..., 2] - radius[:, None]
    influence = 0.8
    towards = -(nx * gx[:, None] + ny * gy[:, None])  # > 0: the obstacle lies on the way to the goal
    relevant = (gap < influence) & (towards > 0) & (d - ob[..., 2] < goal_distance[:, None])
    wgt = np.where(relevant, np.clip(1.0 - gap / influence, 0.0, 1.0), 0.0)
    # The tangent on the goal's side; exactly head-on, pass on the left.
    tx, ty = -ny, nx
    side = np.where(tx * gx[:, None] + ty * gy[:, None] >= 0, 1.0, -1.0)
    tx, ty = tx * side, ty * side
    push = np.clip(-gap / 0.1, 0.0, 1.0)  # pressed against it: also move out
    hx = gx + (wgt * 2.0 * tx + push * nx).sum(axis=1)
    hy = gy + (wgt * 2.0 * ty + push * ny).sum(axis=1)
    return np.arctan2(hy, hx)

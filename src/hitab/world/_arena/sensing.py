"""What robots sense: sightings of targets, cameras with occlusion, sonar rays; steering help for behaviours."""

from __future__ import annotations

import re
from collections.abc import Sequence

import numpy as np

from hitab.errors import WorldError
from hitab.world._arena import _kernels as kernels
from hitab.world._arena.geometry import (
    CONTACT,
    Circles,
    clip,
    cos_sin,
    wrap_angle,
)
from hitab.world._arena.specs import Sighting
from hitab.world._arena.state import GONE, ArenaState

SONARS = ("sonar_front", "sonar_left", "sonar_right", "sonar_back")
_RAYS = {r: np.array(r, dtype=np.int64) for r in [(0, 1, 2, 3), (0,), (1,), (2,), (3,), (0, 1, 2)]}
NEAREST = re.compile(r"^nearest\(([A-Za-z_][A-Za-z0-9_\-]*)\)$")


class ArenaSensing(ArenaState):
    """What robots sense: sightings of targets, cameras with occlusion, sonar rays; steering help for behaviours."""

    def _noise(self, what: str, shape: tuple[int, ...]) -> np.ndarray:
        # Keyed by (seed, tick, what): readings do not depend on the order they are asked for.
        key = [self._noise_key, self.tick, *what.encode()]
        return np.random.default_rng(key).standard_normal(shape)

    def _locate(self, target: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """For every robot: ``target``'s index in its copy (-1 when absent), true distance, x and y."""
        key = "locate:" + target
        hit = self._cache.get(key)
        if hit is not None:
            return hit  # type: ignore[return-value]
        ks = self._objects_of.get(target)
        if ks is None:
            if target in self.object_names:
                ks = np.array([self.object_names.index(target)], dtype=np.int64)
            else:
                m = NEAREST.match(target)
                if not m or m.group(1) not in self._kind_index:
                    raise WorldError(f"unknown target {target!r}; this arena has {self._targets}")
                ks = np.asarray(self._kind_index[m.group(1)], dtype=np.int64)
            self._objects_of[target] = ks
        out = kernels.locate(ks, self.obj_pos, self.present, self.copy_of, self.x, self.y,
                             self.far)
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
        if not self._noisy_sensors:
            fwd, left, distance, ux, uy = kernels.sight_geometry(idx, d, px, py, self.x, self.y, self.hc, self.hs,
                                                                 self.far)
            # The bearing is the angle of (dx, dy) in the robot's frame.
            s = Sighting(present=present, distance=distance, bearing=np.arctan2(left, fwd) * present, ux=ux, uy=uy,
                         true_distance=d, slot=idx)
            self._cache[key] = s
            return s
        dx, dy = px - self.x, py - self.y
        fwd = dx * self.hc + dy * self.hs
        left = dy * self.hc - dx * self.hs
        z = self._noise("sight:" + target, (2, self.n_agents))
        dist = np.maximum(d * (1.0 + self.sensor_noise * z[0]), 0.0)
        bearing = wrap_angle(np.arctan2(left, fwd) + self.sensor_noise * z[1])
        c, s_ = cos_sin(bearing)
        ux, uy = c * self.hc - s_ * self.hs, s_ * self.hc + c * self.hs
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
        if self.occlusion and self.obstacles.shape[1] and vis.any():
            who = np.nonzero(vis)[0]
            q = self.obj_pos[self.copy_of[who], s.slot[who]]
            vis[who] = ~kernels.occluded(who, q[:, 0], q[:, 1], self.x, self.y, self.obstacles, self.copy_of)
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

        Rays are cast only for the robots asked (all four rays of each), once per tick.
        """
        cache = self._cache
        full = cache.get("sonar")
        idx = self._all_agents if agents is None else np.asarray(agents, dtype=np.int64)
        if not isinstance(full, np.ndarray):
            full = cache["sonar"] = np.zeros((self.n_agents, 4))
            have = cache["sonar_have"] = np.zeros(self.n_agents, dtype=bool)
            need = idx  # the first reading this tick: cast for the robots asked (most often all of them)
        elif cache.get("sonar_all"):
            need = None
        else:
            have = cache["sonar_have"]  # type: ignore[assignment]
            need = idx[~have[idx]]
        if need is not None and need.size:
            # Every ray at once: a robot's reading of a ray is the same whichever rays and robots are cast with it.
            full[need] = self._cast_rays(need, (0, 1, 2, 3))
            have[need] = True
            cache["sonar_all"] = have.all()
        if len(rays) == 4:
            return full[idx]
        return full[idx][:, list(rays)] if len(rays) > 1 else full[idx, rays[0]][:, None]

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
        # Circles farther than the longest reading (noise included) cannot change it.
        longest = float(self.sonar_range.max()) if cap is None else cap
        reach = longest * (1.0 + 5.0 * float(self.sensor_noise.max())) + float(self.radius.max())
        ray_index = _RAYS.get(tuple(rays))
        if ray_index is None:
            ray_index = np.asarray(rays, dtype=np.int64)
        out = kernels.cast_rays(idx, ray_index, self.x, self.y, self.hc, self.hs, self.radius, self.sonar_range,
                                self.obstacles, self.copy_of, self.per_copy, self.width, self.height, reach)
        if self._noisy_sensors:
            rng = self.sonar_range[idx]
            for col, ray in enumerate(rays):
                z = self._noise(f"sonar{ray}", (self.n_agents,))[idx]
                out[:, col] = clip(out[:, col] * (1.0 + self.sensor_noise[idx] * z), 0.0, rng)
        return out

    @property
    def robot_obstacles(self) -> Circles:
        """Every obstacle as columns aligned with the robots: its x, y and radius in each robot's copy."""
        return self._robot_obstacles

    def gone(self, name: str) -> np.ndarray:
        """Per copy: whether the visitor ``name`` has made its last visit and left."""
        return self.phase[:, self.object_names.index(name)] == GONE

    # ------------------------------------------------------------------ steering help for behaviours

    def steer(self, agents: np.ndarray, gx: np.ndarray, gy: np.ndarray, goal_distance: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A direction (arena frame) toward the unit vectors ``(gx, gy)`` that goes around obstacles.

        Obstacles ahead and nearer than the goal add a push along their tangent
        on the goal's side, so a robot circles a round obstacle instead of
        stopping against it.
        """
        agents = np.asarray(agents, dtype=np.int64)
        return kernels.steer_around(self.x[agents], self.y[agents], np.asarray(gx, dtype=float),
                                    np.asarray(gy, dtype=float), np.asarray(goal_distance, dtype=float),
                                    self.radius[agents], self.obstacles, self.copy_of[agents])

    def relative(self, agents: np.ndarray, ux: np.ndarray, uy: np.ndarray) -> np.ndarray:
        """The angle of the arena-frame directions ``(ux, uy)`` relative to each robot's heading."""
        hc, hs = self.hc[agents], self.hs[agents]
        return np.arctan2(uy * hc - ux * hs, ux * hc + uy * hs)

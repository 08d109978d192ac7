"""The hand-coded swarm: the swarm-forage task written directly in NumPy, no HFA, no learning.

The rule, fixed before any run: every forager, every tick —

* attached to a box: pull it home (turn toward home, full speed once within
  ``TURN_AT`` radians of it);
* free, and its group is called to a box more than ``SIGHT`` away: head for
  that box;
* free, with a box in sight: head for the nearest and grip it within
  ``GRIP_AT`` of its edge;
* otherwise: wander (the same random walk as the ``wander`` behaviour).

Above them, every tick, the top coordinators lend free foragers of idle
groups to the groups that need help and give them back afterwards, by the
same swap rule as the trained coordinators (``swarm_logic``), over the same
hierarchy (groups of five). It shares with the trained swarm only the
world and that membership rule; its steering is its own (turn rate
proportional to the bearing).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hitab.scenarios.swarm_logic import give_back, lend
from hitab.scenarios.swarm_task import (
    GRIP_AT,
    TURN_AT,
    get_hierarchy,
    group_tops,
    regular_parents,
    swarm_field,
    trace,
)
from hitab.world.swarm import SIGHT, SwarmField, wander_turn

__all__ = ["HandCodedSwarm", "run_baseline"]


class HandCodedSwarm:
    """The hand-coded controller over a ``SwarmField`` with ``levels`` levels of coordinators (see the module docstring)."""

    def __init__(self, world: SwarmField, *, levels: int | None = None, seed: int = 0) -> None:
        self.world = world
        self.levels = world.levels if levels is None else int(levels)
        self.parents = regular_parents(world.n_agents, self.levels)
        self.home = self.parents[0].copy()
        self.groups = self.parents[0]  # changed in place by swaps
        world.set_groups(self.groups)
        self.rng = np.random.default_rng(seed)
        self.turn = np.zeros(world.n_agents)
        self.tops = group_tops(self.parents, self.levels) if self.levels >= 2 else None
        self.all_tops = np.arange(int(self.tops.max()) + 1) if self.tops is not None else None
        self.swaps = 0

    def _swap(self, a: np.ndarray, b: np.ndarray) -> None:
        g = self.groups
        g[a], g[b] = g[b].copy(), g[a].copy()
        self.world.invalidate()
        self.swaps += len(a)

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            self._tick()

    def _tick(self) -> None:
        w = self.world
        if self.tops is not None:
            assert self.all_tops is not None
            lend(w, self.groups, self.tops, self.all_tops, self._swap)
            give_back(w, self.groups, self.home, self.tops, self.all_tops, self._swap)
        k, d = w.nearest()
        att = w.attached >= 0
        call = w.calls_of_agents()
        act = np.zeros((w.n_agents, 3))
        tx = np.full(w.n_agents, np.nan)
        ty = np.full(w.n_agents, np.nan)
        # Attached: pull home.
        tx[att], ty[att] = w.home[0], w.home[1]
        free = ~att
        cb = np.maximum(call, 0)
        far_call = free & (call >= 0) & (np.hypot(w.bx[cb] - w.x, w.by[cb] - w.y) - w.radius[cb] > SIGHT)
        tx[far_call], ty[far_call] = w.bx[cb[far_call]], w.by[cb[far_call]]
        seen = free & ~far_call & (k >= 0)
        kb = np.maximum(k, 0)
        tx[seen], ty[seen] = w.bx[kb[seen]], w.by[kb[seen]]
        act[seen, 2] = (d[seen] <= GRIP_AT).astype(float)
        steer = ~np.isnan(tx)
        rel = np.arctan2(ty[steer] - w.y[steer], tx[steer] - w.x[steer]) - w.heading[steer]
        rel = (rel + math.pi) % (2 * math.pi) - math.pi
        act[steer, 0] = (np.abs(rel) < TURN_AT).astype(float)
        act[steer, 1] = np.clip(2.0 * rel, -1.0, 1.0)
        act[seen & (act[:, 2] > 0), :2] = 0.0
        roam = ~steer
        if roam.any():
            act[roam, 0] = 1.0
            act[roam, 1] = wander_turn(w, np.flatnonzero(roam), self.turn, self.rng)
        w.apply(act)


def run_baseline(h: str, seed: int, *, ticks: int | None = None, every: int = 50, **field: Any) -> dict[str, Any]:
    """The hand-coded swarm on hierarchy ``h``'s field from ``seed``: boxes and weight every ``every`` ticks."""
    cfg = get_hierarchy(h)
    world = swarm_field(cfg, seed, **field)
    swarm = HandCodedSwarm(world, seed=seed)
    out = trace(world, swarm.step, ticks or cfg.ticks, every)
    out["swaps"] = swarm.swaps
    return out

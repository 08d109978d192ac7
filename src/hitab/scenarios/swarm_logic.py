"""The swarm's help mechanism as plain NumPy over membership arrays: who needs help, lending, giving back.

Shared by the coordinators' team behaviour (``lend2``.. in ``swarm_forage``)
and by the hand-coded swarm (``swarm_baseline``), so both move foragers by
one rule. Membership is given as arrays: ``groups`` (each forager's level-1
group), ``tops`` (each level-1 group's ancestor at the lending level) and
``home`` (the groups the foragers started in).

A group is *needy* when it is called to a box (``SwarmField.calls``), none
of its members is free (all hold on), and the box is still *short*: it
needs more foragers than are attached to it or on their way (free foragers
of groups called to it). Help is lent by swapping, so that every group
keeps its size (one to five subordinates, always): a free forager of a
group without a call moves into the needy group, and one of the needy
group's holders moves to the lender's group in exchange. The holder keeps
holding, so the lender's group is called to the box too, and its free
members set out for it: one swap recruits a whole group. Once a group and
a forager's home group are both without a call and the forager is free, it
is given back: swapped with a free forager of its home group that is
itself away from home, preferring one whose home is the forager's current
group.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hitab.world.swarm import SwarmField

__all__ = ["PER_GROUP", "Help", "give_back", "help_state", "lend"]

PER_GROUP = 5
"""Foragers a group preferably has; a box short by ``s`` asks for ``ceil(s / PER_GROUP)`` lender groups."""

Swap = Callable[[np.ndarray, np.ndarray], None]


@dataclass(frozen=True)
class Help:
    """The state of help in one tick: per group and per box."""

    call: np.ndarray  # per group: its box (-1: none)
    free: np.ndarray  # per forager: not attached
    call_of: np.ndarray  # per forager: its group's box (-1: none)
    free_in_group: np.ndarray  # per group: free members
    short: np.ndarray  # per box: foragers still missing (need - attached - on their way)
    needy: np.ndarray  # per group


def help_state(world: SwarmField, groups: np.ndarray, n_groups: int) -> Help:
    """Who needs help now, given each forager's group (see the module docstring).

    Over the field's own groups it is made once per tick (several coordinators' features and behaviours
    ask), and its arrays are read-only.
    """
    own = world.groups
    if groups.shape == own.shape and groups.strides == own.strides and groups.ctypes.data == own.ctypes.data:
        return world.per_tick(("help_state", int(n_groups)), lambda: _frozen(_help_state(world, own, n_groups)))
    return _help_state(world, groups, n_groups)


def _frozen(h: Help) -> Help:
    for a in (h.call, h.free, h.call_of, h.free_in_group, h.short, h.needy):
        a.setflags(write=False)
    return h


def _help_state(world: SwarmField, groups: np.ndarray, n_groups: int) -> Help:
    calls = world.calls
    call = np.full(n_groups, -1, dtype=np.int64)
    m = min(n_groups, calls.size)
    call[:m] = calls[:m]
    g = np.maximum(groups, 0)
    call_of = np.where(groups >= 0, call[g], -1)
    free = world.attached < 0
    b = len(world.need)
    coming = free & (call_of >= 0)
    en_route = np.bincount(call_of[coming], minlength=b)
    short = world.need - world.n_attached - en_route
    free_in_group = np.bincount(g[free & (groups >= 0)], minlength=n_groups)
    needy = (call >= 0) & (free_in_group == 0) & (short[np.maximum(call, 0)] > 0)
    return Help(call, free, call_of, free_in_group, short, needy)


def _among(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.isin(a, b)`` for arrays of small integers, by a table instead of a sort (every tick asks)."""
    if a.size == 0 or b.size == 0:
        return np.zeros(a.shape, dtype=bool)
    lo = min(int(a.min()), int(b.min()))
    table = np.zeros(max(int(a.max()), int(b.max())) - lo + 1, dtype=bool)
    table[b - lo] = True
    return table[a - lo]


def lend(world: SwarmField, groups: np.ndarray, tops: np.ndarray, coords: np.ndarray, swap: Swap) -> int:
    """Coordinators ``coords`` lend free foragers of their own subtrees to the needy groups there; swaps made."""
    h = help_state(world, groups, len(tops))
    wanted = h.needy & _among(tops, coords)
    if not wanted.any():
        return 0
    g = np.maximum(groups, 0)
    # Lenders: free members of groups without a call, below one of the coordinators.
    lender = np.flatnonzero(h.free & (h.call_of < 0) & (groups >= 0) & _among(tops[g], coords))
    used = np.zeros(len(tops), dtype=bool)
    short = h.short.copy()
    swaps = 0
    for grp in np.flatnonzero(wanted).tolist():
        box = int(h.call[grp])
        if short[box] <= 0 or lender.size == 0:
            continue
        holders = np.flatnonzero((groups == grp) & (world.attached == box))
        cand = lender[(tops[g[lender]] == tops[grp]) & ~used[g[lender]]]
        if holders.size == 0 or cand.size == 0:
            continue
        d = np.hypot(world.x[cand] - world.bx[box], world.y[cand] - world.by[box])
        order = np.argsort(d, kind="stable")
        # The nearest free member of each lender group, the nearest groups first.
        _, first = np.unique(g[cand[order]], return_index=True)
        picks = cand[order[np.sort(first)]]
        want = -(-int(short[box]) // PER_GROUP)
        k = min(holders.size, want, picks.size)
        if k <= 0:
            continue
        a, b_ = picks[:k], holders[:k]
        lenders = g[a].copy()
        swap(a, b_)
        used[lenders] = True
        for lg in lenders.tolist():
            world.call_group(lg, box)
        short[box] -= int(h.free_in_group[lenders].sum())
        swaps += k
    return swaps


def give_back(world: SwarmField, groups: np.ndarray, home: np.ndarray, tops: np.ndarray, coords: np.ndarray,
              swap: Swap, *, limit: int = 256) -> int:
    """Coordinators ``coords`` send free foragers away from home back to their home groups; swaps made."""
    h = help_state(world, groups, len(tops))
    g = np.maximum(groups, 0)
    quiet = (h.call < 0)
    away = (groups != home) & (groups >= 0) & h.free & quiet[g] & quiet[np.maximum(home, 0)]
    away &= _among(tops[g], coords)
    todo = np.flatnonzero(away)
    if todo.size == 0:
        return 0
    cur = groups.copy()
    done = np.zeros(len(groups), dtype=bool)
    swaps = 0
    for u in todo[:limit].tolist():
        if done[u] or cur[u] == home[u]:
            continue
        there = np.flatnonzero((cur == home[u]) & away & ~done & (cur != home))
        if there.size == 0:
            continue
        best = there[home[there] == cur[u]]
        v = int(best[0] if best.size else there[0])
        swap(np.array([u]), np.array([v]))
        cur[u], cur[v] = cur[v], cur[u]
        done[u] = True
        if cur[v] == home[v]:
            done[v] = True
        swaps += 1
    return swaps


def displaced(groups: np.ndarray, home: np.ndarray, tops: np.ndarray, n_coords: int) -> np.ndarray:
    """Per coordinator of the lending level: how many foragers below it are away from their home group."""
    g = np.maximum(groups, 0)
    away = (groups != home) & (groups >= 0)
    return np.bincount(tops[g[away]], minlength=n_coords)

"""The swarm-forage task itself, as both swarms do it: the published hierarchies, their fields and group trees.

The trained swarm (``swarm_forage``) and the hand-coded one
(``swarm_baseline``) stand on this module and on ``swarm_logic``, so the
two are measured on one field by one trace, and neither needs the other.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from hitab.errors import DefinitionError
from hitab.scenarios.swarm_logic import PER_GROUP
from hitab.world.swarm import SwarmField

__all__ = [
    "GRIP_AT",
    "HIERARCHIES",
    "TURN_AT",
    "Hierarchy",
    "get_hierarchy",
    "group_tops",
    "regular_parents",
    "swarm_field",
    "trace",
]

TURN_AT = 0.2
"""``goto`` turns when the target is more than this many radians off the heading, and goes straight within it.

One threshold both ways (no dead band): what the demonstrator shows on each side of it is what it wants
there, so a learned split needs few corrections; a turn step (``TURN``) is wider than the threshold, so it
does not dither."""
GRIP_AT = 1.0
"""``return_with_box`` grips within this distance of the box's edge."""


@dataclass(frozen=True)
class Hierarchy:
    """One of the published configurations."""

    name: str
    size: float
    foragers: int
    levels: int
    boxes: tuple[tuple[int, int], ...]  # (count, need)
    ticks: int

    @property
    def needs(self) -> list[int]:
        return [need for count, need in self.boxes for _ in range(count)]

    @property
    def tops(self) -> int:
        return -(-self.foragers // PER_GROUP ** self.levels)


HIERARCHIES: dict[str, Hierarchy] = {
    "L1": Hierarchy("L1", 200.0, 50, 1, ((9, 5), (1, 25)), 3000),
    "L2": Hierarchy("L2", 200.0, 50, 2, ((9, 5), (1, 25)), 3000),
    "L3": Hierarchy("L3", 300.0, 625, 3, ((25, 5), (5, 25), (1, 125)), 3000),
    "L4": Hierarchy("L4", 500.0, 3125, 4, ((125, 5), (25, 25), (10, 125), (1, 625)), 3000),
}


def get_hierarchy(name: str) -> Hierarchy:
    """The published configuration called ``name`` (L1..L4)."""
    if name not in HIERARCHIES:
        raise DefinitionError(f"unknown swarm hierarchy {name!r}; choose one of {sorted(HIERARCHIES)}")
    return HIERARCHIES[name]


def swarm_field(h: str | Hierarchy, seed: int, *, foragers: int | None = None, size: float | None = None,
                boxes: list[int] | None = None, levels: int | None = None, **kw: Any) -> SwarmField:
    """The field of hierarchy ``h`` (any of its numbers can be overridden, e.g. for a scaled benchmark)."""
    cfg = get_hierarchy(h) if isinstance(h, str) else h
    return SwarmField(foragers or cfg.foragers, size=size or cfg.size, boxes=boxes or cfg.needs, seed=seed,
                      levels=cfg.levels if levels is None else levels, **kw)


def regular_parents(n: int, levels: int) -> list[np.ndarray]:
    """Parents of a tree over ``n`` foragers: groups of five at every level (the last group of a level may be smaller)."""
    out = []
    for _ in range(levels):
        out.append(np.arange(n) // PER_GROUP)
        n = -(-n // PER_GROUP)
    return out


def group_tops(parents: list[np.ndarray], level: int) -> np.ndarray:
    """For each level-1 group, its coordinator at ``level`` (``parents[j]``: the parents of level ``j``)."""
    if level < 1:
        raise DefinitionError(f"groups have coordinators from level 1 up; got level {level}")
    top = np.arange(int(parents[0].max(initial=-1)) + 1 if len(parents) == 1 else len(parents[1]))
    for j in range(1, level):
        top = parents[j][top]
    return top


def trace(world: SwarmField, step: Any, ticks: int, every: int) -> dict[str, Any]:
    """Run ``step(1)`` for ``ticks`` ticks: the boxes and weight ``world`` has collected every ``every`` ticks, and the needs delivered."""
    out: dict[str, Any] = {"ticks": [0], "boxes": [0], "weight": [0]}
    for t in range(1, ticks + 1):
        step(1)
        if t % every == 0 or t == ticks:
            out["ticks"].append(t)
            out["boxes"].append(world.collected)
            out["weight"].append(world.weight)
    out["delivered"] = {str(k): int(v) for k, v in zip(*np.unique(world.delivered_need, return_counts=True),
                                                        strict=True)} if world.delivered_need else {}
    return out

"""Simulated worlds to teach in: the 2D arena, its basic behaviours and features, scenarios, rendering."""

from hitab.world.arena import Arena, ObjectSpec, RobotSpec
from hitab.world.basics import arena_basics

__all__ = ["Arena", "ObjectSpec", "RobotSpec", "arena_basics"]

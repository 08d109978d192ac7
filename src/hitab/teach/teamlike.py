"""What a teaching session needs of an agent hierarchy: ``TeamLike`` (``hitab.team.Team`` is one).

A session that trains coordinators (``Session.attach_team``) reads the
hierarchy through this protocol only, so any hierarchy with these methods
can be taught through a session.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any, Protocol

from hitab.model.runtime import Runtime

__all__ = ["TeamLike"]


class TeamLike(Protocol):
    """What a session needs of an agent hierarchy (``hitab.team.Team`` is one)."""

    def layer(self, level: int) -> Runtime:
        """The runtime of one level: 0 is the world's agents, 1 their coordinators, and so on."""
        ...

    @property
    def levels(self) -> int: ...

    def step(self, n: int = 1) -> None: ...

    def reset(self, seed: int | None = None) -> None: ...

    def parent(self, level: int) -> Any:
        """For each unit of ``level``, its coordinator's index at ``level + 1`` (-1: none)."""
        ...

    def role_of(self, level: int, unit: int) -> str | None:
        """The role of ``unit`` of ``level`` (None: none)."""
        ...

    def assign(self, level: int, units: Iterable[int], behaviour: str,
               bindings: Mapping[str, str] | None = None) -> None:
        """Give ``units`` of ``level`` their own top-level behaviour, free of any command."""
        ...

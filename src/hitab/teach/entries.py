"""Entry states: where parents actually enter their sub-behaviours, kept to check a sub-behaviour there again.

While the trained agent runs an HFA whose states run trained sub-HFAs, every
time one of them is started (the runtime's ``Entered`` event) the session
keeps an :class:`Entry`: which sub-HFA, which parent, its parameters' targets
as the parent binds them, the features it sees as it starts, and a snapshot
of the world at that moment (``World.snapshot(fresh=True)``: an episode can
start there, judged on what happens from then on). ``Session.entries(hfa)``
lists them, most recent last; ``Session.use_entry(entry)`` starts an episode
from one. A lesson's check episodes are drawn from them when there are any
(``hitab.teach.demonstrator``).

Entries live in memory for the session, ``keep`` per sub-HFA (the most recent
ones): a world snapshot is a Python object, not something a project file holds.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from hitab.model.runtime import Entered, Runtime
from hitab.model.world import World

__all__ = ["Entry", "EntryBook"]


@dataclass(frozen=True)
class Entry:
    """One moment a parent started a sub-HFA, with what it takes to start an episode there."""

    hfa: str
    """The sub-HFA entered."""
    parent: str
    """The HFA whose state runs it."""
    bindings: Mapping[str, str]
    """Its parameters' targets, as the parent binds them there (``{"T": "ball"}``)."""
    level: int
    """Its depth in the trained agent's stack (1: a state of the trained HFA runs it)."""
    lesson: str | None
    """The HFA being trained when it was entered."""
    tick: int
    episode: int
    features: Mapping[str, float]
    """What the sub-HFA sees as it starts, by its own column names."""
    world: World = field(repr=False, compare=False)
    """The world as it was then, its records cleared: copy it (``snapshot()``) to start an episode."""

    def to_json(self) -> dict[str, Any]:
        return {"hfa": self.hfa, "parent": self.parent, "bindings": dict(self.bindings), "level": self.level,
                "lesson": self.lesson, "tick": self.tick, "episode": self.episode, "features": dict(self.features)}


class EntryBook:
    """The entries of one session's trained agent, ``keep`` per sub-HFA (0: none are kept)."""

    def __init__(self, keep: int = 32) -> None:
        if isinstance(keep, bool) or not isinstance(keep, int) or keep < 0:
            raise ValueError(f"the entries kept per sub-HFA must be a number >= 0. Got {keep!r}.")
        self.keep = keep
        self._by_hfa: dict[str, deque[Entry]] = {}
        self._snap: tuple[int, int, World] | None = None  # (id of the world, tick, its snapshot)

    def record(self, event: Entered, runtime: Runtime, *, lesson: str | None, episode: int) -> Entry | None:
        """Keep the entry ``event`` reports (its features read now, before the world moves)."""
        if not self.keep:
            return None
        world = runtime.world
        # Entries into nested sub-HFAs in one tick (a parent starting a child starting its own) share one snapshot.
        if self._snap is None or self._snap[0] != id(world) or self._snap[1] != world.tick:
            self._snap = (id(world), world.tick, world.snapshot(fresh=True))
        entry = Entry(
            hfa=event.hfa, parent=event.parent, bindings=dict(event.bindings), level=event.level + 1,
            lesson=lesson, tick=event.tick, episode=episode, features=runtime.features(event.agent, event.level + 1),
            world=self._snap[2],
        )
        self._by_hfa.setdefault(event.hfa, deque(maxlen=self.keep)).append(entry)
        return entry

    def of(self, hfa: str) -> list[Entry]:
        """The entries kept for ``hfa``, oldest first."""
        return list(self._by_hfa.get(hfa, ()))

    def hfas(self) -> list[str]:
        """The sub-HFAs with entries kept."""
        return [h for h, q in self._by_hfa.items() if q]

    def clear(self, hfa: str | None = None) -> None:
        if hfa is None:
            self._by_hfa.clear()
        else:
            self._by_hfa.pop(hfa, None)

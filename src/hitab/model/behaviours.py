"""Basic behaviours: hand-written Python that turns the world into actions for a batch of agents."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from enum import IntEnum
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from hitab.errors import DefinitionError
from hitab.model.params import valid_name

if TYPE_CHECKING:
    from hitab.model.world import World

__all__ = ["FLAG_BEHAVIOURS", "FLAG_RAISED_BY", "RAISING_FLAGS", "Behaviour", "Context", "Flag", "FlagBehaviour", "Idle"]


class Flag(IntEnum):
    """A flag a behaviour raises to the HFA that runs it."""

    NONE = 0
    DONE = 1
    FAILED = 2


@dataclass
class Context:
    """What a behaviour sees when the framework drives it.

    ``args`` maps each of the behaviour's parameters to the target it is bound
    to here; ``memory`` is scratch space kept for this use of the behaviour
    (one state of one HFA) across ticks, for per-agent arrays of length
    ``world.n_agents``.
    """

    world: World
    args: Mapping[str, str]
    rng: np.random.Generator
    tick: int
    memory: dict[str, Any]
    _raised: list[tuple[np.ndarray, Flag]] = field(default_factory=list, repr=False)

    def raise_flag(self, agents: np.ndarray, flag: Flag) -> None:
        """Raise ``done`` or ``failed`` for these agents to the HFA running this behaviour."""
        if flag is Flag.NONE:
            return
        self._raised.append((np.asarray(agents, dtype=np.int64), Flag(flag)))

    @property
    def raised(self) -> Sequence[tuple[np.ndarray, Flag]]:
        """The flags raised through this context so far, as ``(agents, flag)`` pairs (the framework reads them)."""
        return self._raised


class Behaviour:
    """A basic behaviour. Subclass it and write ``tick``; ``start`` and ``stop`` are optional.

    The framework calls ``start`` for the agents entering a state that runs
    this behaviour, ``tick`` every tick for the agents in it, and ``stop`` for
    those leaving it. Each call gets the batch of agents as an index array.
    """

    name: ClassVar[str] = ""
    parameters: ClassVar[tuple[str, ...]] = ()
    doc: ClassVar[str] = ""

    def start(self, ctx: Context, agents: np.ndarray) -> None:
        """Called once for the agents entering a state that runs this behaviour."""

    def tick(self, ctx: Context, agents: np.ndarray) -> np.ndarray | None:
        """The actions for ``agents``: shape ``(len(agents), world.action_size)``; None means idle."""
        raise NotImplementedError(f"behaviour {self.name!r} must implement tick()")

    def stop(self, ctx: Context, agents: np.ndarray) -> None:
        """Called once for the agents leaving a state that runs this behaviour."""

    def signature(self) -> dict[str, Any]:
        return {"parameters": list(self.parameters)}

    @classmethod
    def check_definition(cls) -> None:
        if not valid_name(cls.name):
            raise DefinitionError(f"behaviour class {cls.__name__} needs an identifier 'name'. Got {cls.name!r}.")
        for p in cls.parameters:
            if not valid_name(p):
                raise DefinitionError(f"behaviour {cls.name!r}: parameter {p!r} is not an identifier")

    def __repr__(self) -> str:
        params = f"({', '.join(self.parameters)})" if self.parameters else ""
        return f"<behaviour {self.name}{params}>"


class Idle(Behaviour):
    """Does nothing: the world's idle action."""

    name = "idle"
    doc = "Do nothing."

    def tick(self, ctx: Context, agents: np.ndarray) -> np.ndarray | None:
        return None


class FlagBehaviour(Behaviour):
    """``start``, ``done`` and ``failed``: the behaviours the framework itself interprets."""

    flag: Flag = Flag.NONE

    def __init__(self, name: str, flag: Flag, doc: str) -> None:
        self.name = name  # type: ignore[misc]
        self.flag = flag
        self.doc = doc  # type: ignore[misc]

    def tick(self, ctx: Context, agents: np.ndarray) -> np.ndarray | None:
        return None


START = FlagBehaviour("start", Flag.NONE, "Every HFA begins here; does nothing.")
DONE = FlagBehaviour("done", Flag.DONE, "Raise done to the parent, then return to start.")
FAILED = FlagBehaviour("failed", Flag.FAILED, "Raise failed to the parent, then return to start.")
FLAG_BEHAVIOURS: dict[str, FlagBehaviour] = {b.name: b for b in (START, DONE, FAILED)}
"""The behaviours the framework interprets, by name: ``start``, ``done``, ``failed``."""
FLAG_RAISED_BY: dict[str, Flag] = {n: b.flag for n, b in FLAG_BEHAVIOURS.items() if b.flag is not Flag.NONE}
"""The flag each raising behaviour raises (``done``: ``Flag.DONE``); the built-in features named alike read it."""
RAISING_FLAGS: tuple[str, ...] = tuple(FLAG_RAISED_BY)
"""The flag behaviours that raise a flag to the parent: ``done`` and ``failed`` (nothing is learned from them)."""

"""What a teaching session tells whoever listens: the events of ``Session.subscribe``.

Every event is a frozen dataclass of public values. The web trainer draws
from them, the episode recorder (``hitab.teach.recorder``) and the trace
that finds the level at fault (``hitab.teach.unlearning``) are built on them
alone, and a script may listen too::

    s.subscribe(lambda e: print(e) if isinstance(e, ExamplesRecorded) else None)

Besides its own events, a session forwards the trained agent's runtime
events (:class:`~hitab.model.runtime.StateChanged`,
:class:`~hitab.model.runtime.FlagRaised`,
:class:`~hitab.model.runtime.Entered`) as they are, and, while a
coordinator is trained, those of the level below it wrapped in
:class:`ChildEvent`.
"""

from __future__ import annotations

from dataclasses import dataclass

from hitab.learn.trainer import LearnReport
from hitab.model.examples import Example, ExampleKind, ExampleStatus, Mode
from hitab.model.runtime import Event as RuntimeEvent
from hitab.model.runtime import Runtime

__all__ = [
    "ChildEvent",
    "EpisodeEnding",
    "EpisodeReset",
    "ExamplesChanged",
    "ExamplesRecorded",
    "Learned",
    "Mode",
    "ModeChanged",
    "Saved",
    "SessionEvent",
    "Ticking",
]


@dataclass(frozen=True)
class ExamplesRecorded:
    """Examples were recorded (a choice or correction and its default, or a replayed episode's)."""

    examples: tuple[Example, ...]

    def describe(self) -> str:
        e = self.examples[0]
        where = f" in {e.hfa}" if e.lesson is not None else ""  # recorded in a sub-HFA at fault
        return f"recorded {e.from_state} → {e.to_state}{where}" + (
            " (correction)" if e.kind is ExampleKind.CORRECTION else "")


@dataclass(frozen=True)
class ExamplesChanged:
    """Examples undone, redone or deleted."""

    ids: tuple[int, ...]
    status: ExampleStatus
    why: str


@dataclass(frozen=True)
class ModeChanged:
    mode: Mode


@dataclass(frozen=True)
class Learned:
    report: LearnReport


@dataclass(frozen=True)
class EpisodeReset:
    """A new episode began (``Session.reset`` or ``use_world``): the world as ``seed`` makes it."""

    episode: int
    seed: int | None


@dataclass(frozen=True)
class Saved:
    name: str
    parameters: tuple[str, ...]


@dataclass(frozen=True)
class Ticking:
    """A tick is about to run, nothing has moved yet: the trained agent and who chooses its state.

    ``runtime`` is the runtime of the level being trained (at ``tick``);
    ``hfa`` is the HFA trained on ``agent`` (None when none is); ``seed`` is
    the one episode ``episode``'s world was reset from (None if not known).
    """

    tick: int
    runtime: Runtime
    agent: int
    level: int
    hfa: str | None
    mode: Mode
    episode: int
    seed: int | None


@dataclass(frozen=True)
class EpisodeEnding:
    """What the trained agent was doing ends now, before anything changes.

    Sent when the world is reset or replaced, another HFA is trained,
    training stops, or the session closes: ``runtime.features(agent)`` still
    reads what the agent observed at the end.
    """

    runtime: Runtime
    agent: int
    episode: int


@dataclass(frozen=True)
class ChildEvent:
    """While a coordinator is trained: an event of the level below it, in that level's ``runtime``."""

    runtime: Runtime
    event: RuntimeEvent


SessionEvent = (
    ExamplesRecorded | ExamplesChanged | ModeChanged | Learned | EpisodeReset | Saved | Ticking | EpisodeEnding
    | ChildEvent | RuntimeEvent
)

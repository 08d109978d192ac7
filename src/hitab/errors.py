"""Errors raised by hitab, one hierarchy for the whole package.

::

    HitabError
    ├── DefinitionError        an HFA, state, feature or parameter that cannot be defined
    ├── LibraryFormatError     a library file that is not valid hitab JSON
    ├── NotFittedError         a learner or transition used before it was fitted
    ├── StoreError             a project file that cannot be opened, read or written
    ├── SessionError           a teaching command that does not fit the session's state
    ├── WorldError             a world asked for something it does not have
    ├── ExperimentError        an experiment, its options, its runs or its results folder that is not right
    └── ProtocolError          a trainer page's message that does not fit the protocol (``hitab.web.protocol``)

Errors carry the context that locates the problem (file, HFA, state, JSON path)
as attributes as well as in their message.
"""

from __future__ import annotations

from collections.abc import Iterable

__all__ = [
    "DefinitionError",
    "ExperimentError",
    "HitabError",
    "LibraryFormatError",
    "NotFittedError",
    "SessionError",
    "StoreError",
    "WorldError",
    "unknown_name",
]


class HitabError(Exception):
    """Base class of every error hitab raises on purpose."""


class DefinitionError(HitabError, ValueError):
    """An HFA, state, behaviour, feature or parameter that cannot be defined as given."""

    def __init__(self, message: str, *, hfa: str | None = None, state: str | None = None) -> None:
        where = []
        if hfa is not None:
            where.append(f"HFA {hfa!r}")
        if state is not None:
            where.append(f"state {state!r}")
        prefix = ", ".join(where)
        super().__init__(f"{prefix}: {message}" if prefix else message)
        self.hfa = hfa
        self.state = state
        self.problem = message


class LibraryFormatError(HitabError, ValueError):
    """A library document that is not valid: names the file, the JSON path and what was expected."""

    def __init__(self, message: str, *, path: str = "$", file: str | None = None) -> None:
        loc = f"{file}: {path}" if file and path else file or path  # path "": the file as a whole
        super().__init__(f"{loc}: {message}")
        self.file = file
        self.path = path
        self.problem = message


class NotFittedError(HitabError, ValueError, AttributeError):
    """A learner or learned transition used before it was fitted."""


class StoreError(HitabError, OSError):
    """A project file that cannot be opened, read or written; the file is left as it was."""

    def __init__(self, message: str, *, file: str | None = None) -> None:
        super().__init__(f"{file}: {message}" if file else message)
        self.file = file
        self.problem = message


class SessionError(HitabError, RuntimeError):
    """A teaching command that does not fit the session's current state."""


class WorldError(HitabError, KeyError):
    """A world asked for an agent, target or feature it does not have."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class ExperimentError(HitabError, ValueError):
    """An unknown experiment, bad options, a run that failed, or a results folder that does not fit."""


def unknown_name(kind: str, name: str, known: Iterable[object], *, where: str | None = None) -> str:
    """The one way hitab says a name is not there: ``unknown HFA 'nosuch' in P.hitab; it has: a, b``.

    ``known`` is what there is (any iterable of names, listed in its order); ``where`` the file or thing
    that has them (None: the names hitab itself knows).
    """
    names = [str(n) for n in known]
    listed = ", ".join(names) if names else "none"
    return f"unknown {kind} {name!r} in {where}; it has: {listed}" if where else f"unknown {kind} {name!r}; known: {listed}"

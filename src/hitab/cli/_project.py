"""What the commands over a project file share: opening it, holding it, and reading scenario and --bind arguments."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import TYPE_CHECKING

from hitab.cli.argtypes import names_of
from hitab.errors import HitabError, StoreError, unknown_name

if TYPE_CHECKING:
    from hitab.model.library import Library
    from hitab.store.inuse import Claim
    from hitab.store.project import Project

__all__ = ["CLAIM_WAIT", "claim_project", "is_project", "known_bindings", "known_hfa", "known_state", "open_project", "parse_bindings",
           "scenario_arg", "scenario_names"]

# How long a command that changes a project waits for another such command (not a trainer) to finish.
CLAIM_WAIT = 60.0


def is_project(path: str | Path) -> bool:
    """Whether ``path`` is a SQLite file (a hitab project) rather than a library JSON file."""
    from hitab.model.fileio import is_sqlite

    return is_sqlite(path)


def open_project(path: str, *, readonly: bool) -> Project:
    """The project at ``path``, which must exist (a command never creates one by mistake)."""
    from hitab.store.project import Project

    if not Path(path).exists():
        raise StoreError("does not exist; give the path of a hitab project file (.hitab)", file=path)
    return Project.open(path, create=False, readonly=readonly)


def known_hfa(lib: Library, name: str, where: str) -> str:
    """``name`` when it is an HFA of ``lib`` (the library of the file ``where``), else the error every command gives.

    ``unknown HFA 'nosuch' in P.hitab; it has: fetch, patrol_line, shuttle`` (sorted, as every command lists them).
    """
    if not lib.is_hfa(name):
        raise HitabError(unknown_name("HFA", name, sorted(lib.order()), where=where))
    return name


def known_state(lib: Library, hfa: str, state: str, where: str) -> str:
    """``state`` when it is a state of the HFA ``hfa`` of ``lib``, else ``unknown state ... in HFA 'h' of P; it has: ...``."""
    names = lib.hfa(known_hfa(lib, hfa, where)).state_names
    if state not in names:
        raise HitabError(unknown_name("state", state, names, where=f"HFA {hfa!r} of {where}"))
    return state


def known_bindings(lib: Library, hfa: str, bindings: dict[str, str], where: str) -> dict[str, str]:
    """``bindings`` (``--bind PARAM=TARGET``) when each PARAM is a parameter of the HFA ``hfa``, else the error."""
    params = lib.hfa(known_hfa(lib, hfa, where)).parameters
    for name in bindings:
        if name not in params:
            raise HitabError(f"--bind: {unknown_name('parameter', name, params, where=f'HFA {hfa!r} of {where}')}")
    return bindings


def claim_project(path: str, command: str) -> Claim:
    """Hold ``path`` for this command: refused at once while a trainer has it, waits for a short command."""
    from hitab.store.inuse import Holder, claim

    def waiting(who: Holder) -> None:
        print(f"hitab: {path} is in use by {who.describe()}; waiting up to {CLAIM_WAIT:.0f} s for it to finish",
              file=sys.stderr)

    return claim(path, command, wait=CLAIM_WAIT, waiting=waiting)


def parse_bindings(pairs: list[str]) -> dict[str, str]:
    """``--bind PARAM=TARGET`` arguments as a mapping, or a one-line error naming the first bad one."""
    bad = [kv for kv in pairs if "=" not in kv]
    if bad:
        raise HitabError(f"--bind takes PARAM=TARGET, such as T=home. Got {bad[0]!r}.")
    return dict(kv.split("=", 1) for kv in pairs)


def scenario_names() -> list[str]:
    from hitab.scenarios import scenario_names as names

    return names()


def scenario_arg(text: str) -> str:
    """A scenario's name, or one of a family's (gymnasium:ID, pettingzoo:MODULE: checked when it is made)."""
    from hitab.scenarios.registry import scenario_forms, scenario_prefixes

    if ":" in text and text.partition(":")[0] in scenario_prefixes():
        return text
    return names_of("scenario", scenario_forms)(text)

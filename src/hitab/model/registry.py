"""Tables of things known by name, filled by plugins: basics, transition kinds, classifiers, scenarios.

A ``Registry`` maps names to values. A distribution (hitab itself
included) declares what it provides as entry points of the registry's
group in its ``pyproject.toml``, the way pytest finds its ``pytest11``
plugins and Gymnasium its environments::

    [project.entry-points."hitab.scenarios"]
    mine = "my_package.tasks:MyScenario"

The first time a name is asked for, the entry point of that name is loaded
(its module imported) and its object registered. So nothing in
``hitab.model`` names a module above it, not even in a string, and
``import hitab.model`` alone can load a library saved on the arena's basics
with learned trees in it: the file's names lead to the entry points.

A name ``PREFIX:REST`` (``gymnasium:MountainCar-v0``) belongs to a family:
when no entry point has that name, the registry's ``prefixes`` group is
asked for an entry point named ``PREFIX``, whose object is called with the
whole name and gives the value (``register_prefix`` adds one at run time).

``register`` adds a value at run time. A name already taken by another
value, registered or declared by an entry point, is an error unless
``replace=True``; registering the same value again is a no-op.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from functools import cache
from importlib.metadata import EntryPoint, EntryPoints, entry_points
from typing import Generic, TypeVar

from hitab.errors import HitabError

__all__ = ["Registry"]

T = TypeVar("T")


@cache
def _installed(group: str) -> EntryPoints:
    """The entry points of ``group`` in the installed distributions, read once per process."""
    return entry_points(group=group)


class Registry(Generic[T]):
    """Values by name, found through entry points on a miss (see the module docstring)."""

    def __init__(
        self,
        what: str,
        *,
        error: Callable[[str], HitabError],
        group: str | None = None,
        prefixes: str | None = None,
    ) -> None:
        self.what = what
        """What the values are, for messages: "basics", "transition kind", "classifier"."""
        self.group = group
        """The entry-point group whose names are this registry's (``hitab.basics``)."""
        self.prefixes = prefixes
        """The entry-point group of families: a name ``PREFIX:REST`` is asked of the entry point ``PREFIX``."""
        self._error = error
        self._values: dict[str, T] = {}
        self._sources: dict[str, Callable[[str], T]] = {}
        self._declared: dict[str, dict[str, EntryPoint]] = {}

    # ------------------------------------------------------------------ entry points

    def _entry_points(self, group: str | None) -> dict[str, EntryPoint]:
        """The entry points of ``group`` by name, read from the installed distributions once."""
        if group is None:
            return {}
        found = self._declared.get(group)
        if found is None:
            found = {}
            for ep in _installed(group):
                found.setdefault(ep.name, ep)  # the first distribution on the path wins, as Python's imports do
            self._declared[group] = found
        return found

    def _load(self, ep: EntryPoint) -> object:
        try:
            return ep.load()
        except Exception as e:  # a plugin that does not import is named, with what it raised
            dist = f" of {ep.dist.name} {ep.dist.version}" if ep.dist is not None else ""
            raise self._error(
                f"the {self.what} {ep.name!r} declared by the entry point '{ep.name} = {ep.value}'{dist} "
                f"(group {ep.group}) cannot be loaded: {type(e).__name__}: {e}"
            ) from e

    # ------------------------------------------------------------------ names

    def register(self, name: str, value: T, *, replace: bool = False) -> None:
        """Make ``name`` mean ``value``; a name taken by another value is an error unless ``replace``."""
        if not replace:
            old = self.get(name)
            if old is not None and old is not value and old != value:
                raise self._error(
                    f"a {self.what} named {name!r} is already registered; choose another name, "
                    "or pass replace=True to replace it"
                )
        self._values[name] = value

    def register_prefix(self, prefix: str, source: Callable[[str], T], *, replace: bool = False) -> None:
        """Make every name ``PREFIX:REST`` mean ``source("PREFIX:REST")`` (asked once per name)."""
        old = self._sources.get(prefix)
        if old is None and not replace:
            ep = self._entry_points(self.prefixes).get(prefix)
            old = self._load(ep) if ep is not None else None  # type: ignore[assignment]
        if old is not None and old is not source and old != source and not replace:
            raise self._error(
                f"the {self.what} names {prefix}:… are already provided; pass replace=True to replace them"
            )
        self._sources[prefix] = source

    def get(self, name: str) -> T | None:
        """The value of ``name``, loading its entry point (or its family's) the first time; None if there is none."""
        if name in self._values:
            return self._values[name]
        ep = self._entry_points(self.group).get(name)
        if ep is not None:
            value: T = self._load(ep)  # type: ignore[assignment]
        else:
            prefix, sep, _ = name.partition(":")
            source = self._source(prefix) if sep else None
            if source is None:
                return None
            value = source(name)
        self._values.setdefault(name, value)
        return self._values[name]

    def _source(self, prefix: str) -> Callable[[str], T] | None:
        if prefix not in self._sources:
            ep = self._entry_points(self.prefixes).get(prefix)
            if ep is None:
                return None
            self._sources[prefix] = self._load(ep)  # type: ignore[assignment]
        return self._sources[prefix]

    def __getitem__(self, name: str) -> T:
        value = self.get(name)
        if value is None:
            raise self._error(f"unknown {self.what} {name!r}; known: {self.names()}{self._hint()}")
        return value

    def __contains__(self, name: object) -> bool:
        return isinstance(name, str) and self.get(name) is not None

    def _hint(self) -> str:
        if self.group is None or self._entry_points(self.group):
            return ""
        return (f" (nothing is declared in the entry-point group {self.group!r}: hitab's own names are read from "
                "its installed metadata; reinstall it, e.g. pip install -e .)")

    def names(self) -> list[str]:
        """Every name, declared or registered, sorted (the families' names are not listed: they are open)."""
        return sorted(set(self._entry_points(self.group)) | set(self._values))

    def prefix_names(self) -> list[str]:
        """The prefixes of the families: ``gymnasium`` for ``gymnasium:ID``."""
        return sorted(set(self._entry_points(self.prefixes)) | set(self._sources))

    def in_order(self) -> list[str]:
        """Every name: the registered ones in the order they were registered, then the other declared ones."""
        return list(dict.fromkeys([*self._values, *self._entry_points(self.group)]))

    def items(self) -> Iterator[tuple[str, T]]:
        """Every (name, value), loading every declared entry point."""
        return iter([(n, self[n]) for n in self.in_order()])

    def copy(self) -> Registry[T]:
        """A registry with the same values and entry points, to change without touching this one (tests)."""
        out: Registry[T] = Registry(self.what, error=self._error, group=self.group, prefixes=self.prefixes)
        out._values = dict(self._values)
        out._sources = dict(self._sources)
        out._declared = self._declared
        return out

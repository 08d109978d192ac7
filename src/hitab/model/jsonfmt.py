"""The library's JSON format: versioned, validated field by field, and never executed.

A library document::

    {
      "hitab": "library",
      "version": 1,
      "basics": "line",                       # the registered basic behaviours it builds on
      "signatures": {"behaviours": {...}, "features": {...}},   # what the basics looked like
      "behaviours": {                         # trained HFAs, by name
        "fetch": {
          "parameters": ["T"],
          "doc": "",
          "states": [{"name": "start", "behaviour": "start"},
                     {"name": "go", "behaviour": "goto", "bind": {"T": {"param": "T"}}}],
          "features": [{"feature": "at", "bind": {"T": {"param": "T"}}}],
          "transitions": {"start": {"kind": "rules", "rules": [...], "otherwise": "go"}}
        }
      }
    }

Every problem is a ``LibraryFormatError`` that names the file, the JSON path
(``$.behaviours.fetch.states[1].bind.T``) and what was expected.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hitab.errors import DefinitionError, LibraryFormatError
from hitab.model.features import FeatureUse
from hitab.model.fileio import write_text_atomically
from hitab.model.hfa import HFA, State, transition_from_json
from hitab.model.library import Library, basics
from hitab.model.params import binding_from_json, binding_to_json

__all__ = [
    "FORMAT_VERSION",
    "check_library",
    "hfa_from_json",
    "hfa_to_json",
    "library_from_json",
    "library_to_json",
    "load_library",
    "read_json",
    "save_library",
]

FORMAT_VERSION = 1


def hfa_to_json(h: HFA) -> dict[str, Any]:
    """One HFA as JSON data."""
    return {
        "parameters": list(h.parameters),
        "doc": h.doc,
        "states": [
            {"name": s.name, "behaviour": s.behaviour}
            | ({"bind": {k: binding_to_json(v) for k, v in s.bindings.items()}} if s.bindings else {})
            | (
                {
                    "roles": {
                        r: {"behaviour": b} | ({"bind": {k: binding_to_json(v) for k, v in bb.items()}} if bb else {})
                        for r, (b, bb) in s.roles.items()
                    }
                }
                if s.roles
                else {}
            )
            for s in h.states
        ],
        "features": [
            {"feature": f.feature}
            | ({"bind": {k: binding_to_json(v) for k, v in f.bindings.items()}} if f.bindings else {})
            for f in h.features
        ],
        "transitions": {s: fn.to_json() for s, fn in h.transitions.items()},
    }


def hfa_from_json(name: str, doc: Any, *, file: str | None = None) -> HFA:
    """One HFA from JSON data (structure only; ``Library.add`` checks it against the rest)."""
    return _Reader(file).hfa(name, doc, "$")


def library_to_json(lib: Library) -> dict[str, Any]:
    """The library's HFAs (bottom-up) and the signatures of the basics they rest on."""
    return {
        "hitab": "library",
        "version": FORMAT_VERSION,
        "basics": lib.basics,
        "signatures": {
            "behaviours": {n: b.signature() for n, b in sorted(lib.basic_behaviours.items())},
            "features": {n: f.signature() for n, f in sorted(lib.features.items()) if not f.builtin},
        },
        "behaviours": {n: hfa_to_json(lib.hfa(n)) for n in lib.order()},
    }


class _Reader:
    """Walks a JSON document, raising LibraryFormatError with the path of whatever is wrong."""

    def __init__(self, file: str | None) -> None:
        self.file = file

    def fail(self, path: str, msg: str) -> LibraryFormatError:
        return LibraryFormatError(msg, path=path, file=self.file)

    def obj(self, v: Any, path: str, keys: set[str], required: set[str] = frozenset()) -> dict[str, Any]:  # type: ignore[assignment]
        if not isinstance(v, dict):
            raise self.fail(path, f"expected an object, got {_kind(v)}")
        extra = sorted(set(v) - keys)
        if extra:
            raise self.fail(path, f"unknown field {extra[0]!r}; expected only {sorted(keys)}")
        for k in sorted(required):
            if k not in v:
                raise self.fail(path, f"missing field {k!r}")
        return v

    def string(self, v: Any, path: str) -> str:
        if not isinstance(v, str):
            raise self.fail(path, f"expected a string, got {_kind(v)}")
        return v

    def strings(self, v: Any, path: str) -> list[str]:
        if not isinstance(v, list):
            raise self.fail(path, f"expected a list of strings, got {_kind(v)}")
        return [self.string(x, f"{path}[{i}]") for i, x in enumerate(v)]

    def guarded(self, path: str, fn: Callable[[], Any]) -> Any:
        try:
            return fn()
        except DefinitionError as e:
            raise self.fail(path, e.problem if hasattr(e, "problem") else str(e)) from None
        except (TypeError, ValueError, KeyError, AttributeError, IndexError) as e:
            raise self.fail(path, f"invalid value ({e})") from None

    def bindings(self, v: Any, path: str) -> dict[str, Any]:
        if v is None:
            return {}
        if not isinstance(v, dict):
            raise self.fail(path, f"expected an object of bindings, got {_kind(v)}")
        return {
            self.string(k, path): self.guarded(f"{path}.{k}", lambda x=x: binding_from_json(x))  # type: ignore[misc]
            for k, x in v.items()
        }

    def hfa(self, name: str, v: Any, path: str) -> HFA:
        d = self.obj(v, path, {"parameters", "doc", "states", "features", "transitions"}, {"states"})
        params = self.strings(d.get("parameters", []), f"{path}.parameters")
        doc = self.string(d.get("doc", ""), f"{path}.doc")
        raw_states = d["states"]
        if not isinstance(raw_states, list) or not raw_states:
            raise self.fail(f"{path}.states", f"expected a non-empty list of states, got {_kind(raw_states)}")
        states = []
        for i, s in enumerate(raw_states):
            sp = f"{path}.states[{i}]"
            sd = self.obj(s, sp, {"name", "behaviour", "bind", "roles"}, {"name", "behaviour"})
            sn = self.string(sd["name"], f"{sp}.name")
            sb = self.string(sd["behaviour"], f"{sp}.behaviour")
            binds = self.bindings(sd.get("bind"), f"{sp}.bind")
            roles: dict[str, Any] = {}
            raw_roles = sd.get("roles", {})
            if not isinstance(raw_roles, dict):
                raise self.fail(f"{sp}.roles", f"expected an object of roles, got {_kind(raw_roles)}")
            for role, use in raw_roles.items():
                rp = f"{sp}.roles.{role}"
                ud = self.obj(use, rp, {"behaviour", "bind"}, {"behaviour"})
                roles[role] = (self.string(ud["behaviour"], f"{rp}.behaviour"), self.bindings(ud.get("bind"), f"{rp}.bind"))
            states.append(self.guarded(sp, lambda sn=sn, sb=sb, binds=binds, roles=roles: State(sn, sb, binds, roles)))  # type: ignore[misc]
        raw_f = d.get("features", [])
        if not isinstance(raw_f, list):
            raise self.fail(f"{path}.features", f"expected a list, got {_kind(raw_f)}")
        feats = []
        for i, f in enumerate(raw_f):
            fp = f"{path}.features[{i}]"
            fd = self.obj(f, fp, {"feature", "bind"}, {"feature"})
            fname = self.string(fd["feature"], f"{fp}.feature")
            binds = self.bindings(fd.get("bind"), f"{fp}.bind")
            feats.append(FeatureUse(fname, binds))
        raw_t = d.get("transitions", {})
        if not isinstance(raw_t, dict):
            raise self.fail(f"{path}.transitions", f"expected an object by state name, got {_kind(raw_t)}")
        trans = {
            self.string(k, f"{path}.transitions"): self.guarded(
                f"{path}.transitions.{k}", lambda t=t: transition_from_json(t)  # type: ignore[misc]
            )
            for k, t in raw_t.items()
        }
        return self.guarded(path, lambda: HFA(name, tuple(states), tuple(feats), tuple(params), trans, doc))


def library_from_json(doc: Any, *, base: Library | None = None, file: str | None = None) -> Library:
    """A library from its JSON document, validated as it is built.

    ``base`` supplies the basic behaviours and features; without it the
    registered basics the document names are used.
    """
    lib, problems = _read_library(doc, base=base, file=file, collect=False)
    assert lib is not None and not problems
    return lib


def check_library(doc: Any, *, base: Library | None = None, file: str | None = None) -> list[LibraryFormatError]:
    """Every problem in a library document, each HFA checked as far as it can be (for ``hitab check``)."""
    try:
        _, problems = _read_library(doc, base=base, file=file, collect=True)
    except LibraryFormatError as e:
        return [e]
    return problems


def _read_library(
    doc: Any, *, base: Library | None, file: str | None, collect: bool
) -> tuple[Library | None, list[LibraryFormatError]]:
    r = _Reader(file)
    problems: list[LibraryFormatError] = []
    d = r.obj(doc, "$", {"hitab", "version", "basics", "signatures", "behaviours"}, {"hitab", "version", "behaviours"})
    if d["hitab"] != "library":
        raise r.fail("$.hitab", f'expected "library", got {d["hitab"]!r}')
    v = d["version"]
    if not isinstance(v, int) or isinstance(v, bool):
        raise r.fail("$.version", f"expected an integer, got {_kind(v)}")
    if v > FORMAT_VERSION:
        raise r.fail("$.version", f"this file is format version {v}; this hitab reads up to {FORMAT_VERSION} (upgrade hitab)")
    if v < 1:
        raise r.fail("$.version", f"expected a version from 1 to {FORMAT_VERSION}, got {v}")
    name = d.get("basics")
    if name is not None and not isinstance(name, str):
        raise r.fail("$.basics", f"expected a string or null, got {_kind(name)}")
    if base is None:
        if name is None:
            lib = Library()
        else:
            lib = r.guarded("$.basics", lambda: basics(name))
    else:
        lib = base.copy()
    if "signatures" in d:
        _check_signatures(r, d["signatures"], lib, base)
    hfas = d["behaviours"]
    if not isinstance(hfas, dict):
        raise r.fail("$.behaviours", f"expected an object of HFAs by name, got {_kind(hfas)}")
    parsed = {}
    broken: set[str] = set()
    for n, h in hfas.items():
        try:
            parsed[n] = r.hfa(n, h, f"$.behaviours.{n}")
        except LibraryFormatError as e:
            if not collect:
                raise
            problems.append(e)
            broken.add(n)
    # Add bottom-up, whatever order the file lists them in.
    pending = dict(parsed)
    while pending:
        ready = [n for n, h in pending.items() if not any(b in pending and b != n for s in h.states for b, _ in s.uses())]
        if not ready:
            n = sorted(pending)[0]
            cycle = r.fail(f"$.behaviours.{n}", f"HFAs {sorted(pending)} run each other in a cycle")
            if not collect:
                raise cycle
            problems.append(cycle)
            break
        for n in ready:
            h = pending.pop(n)
            bad = sorted({b for s in h.states for b, _ in s.uses()} & broken)
            if bad:
                problems.append(r.fail(f"$.behaviours.{n}", f"runs {bad}, which have problems of their own"))
                broken.add(n)
                continue
            try:
                r.guarded(f"$.behaviours.{n}", lambda h=h: lib.add(h))  # type: ignore[misc]
            except LibraryFormatError as e:
                if not collect:
                    raise
                problems.append(e)
                broken.add(n)
    return lib, problems


def _check_signatures(r: _Reader, sig: Any, lib: Library, base: Library | None) -> None:
    d = r.obj(sig, "$.signatures", {"behaviours", "features"})
    for kind, table in (("behaviours", lib.basic_behaviours), ("features", lib.features)):
        got = d.get(kind, {})
        if not isinstance(got, dict):
            raise r.fail(f"$.signatures.{kind}", f"expected an object, got {_kind(got)}")
        absent = sorted(n for n in got if n not in table)
        if absent and lib.basics is None and base is None:
            raise r.fail("$.basics", f"expected the name of the basics that provide {kind} {absent}")
        if absent:
            raise r.fail(
                f"$.signatures.{kind}.{absent[0]}",
                f"the file needs basic {kind} {absent}, which the basics {lib.basics!r} do not provide "
                f'(is "basics" right?)',
            )
        for n, s in got.items():
            if n in table:
                now = table[n].signature()
                if s != now:
                    raise r.fail(
                        f"$.signatures.{kind}.{n}",
                        f"the file was made with {n} as {s}, but it is now {now}",
                    )


def save_library(lib: Library, path: str | os.PathLike[str]) -> None:
    """Write the library as JSON, atomically (a crash never leaves half a file)."""
    write_text_atomically(path, json.dumps(library_to_json(lib), indent=1, allow_nan=False) + "\n")


def load_library(path: str | os.PathLike[str], *, base: Library | None = None) -> Library:
    """Read a library JSON file; every problem names the file and the place in it."""
    return library_from_json(read_json(path), base=base, file=str(path))


def read_json(path: str | os.PathLike[str]) -> Any:
    """Parse a JSON file strictly (no NaN or Infinity); ``LibraryFormatError`` naming the file."""
    p = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise LibraryFormatError("no such file; give the path of a library JSON file", path="", file=p) from None
    except IsADirectoryError:
        raise LibraryFormatError("is a folder, not a library JSON file", path="", file=p) from None
    except (OSError, UnicodeDecodeError) as e:
        raise LibraryFormatError(f"cannot read it as UTF-8 text ({e})", path="", file=p) from None
    try:
        doc = json.loads(text, parse_constant=_no_constant)
    except json.JSONDecodeError as e:
        raise LibraryFormatError(f"not valid JSON: {e.msg} at line {e.lineno} column {e.colno}", file=p) from None
    except ValueError as e:
        raise LibraryFormatError(str(e), file=p) from None
    except RecursionError:
        raise LibraryFormatError("not a library: arrays or objects nested too deep to read", file=p) from None
    return doc


def _no_constant(name: str) -> float:
    raise ValueError(f"{name} is not valid JSON")


def _kind(v: Any) -> str:
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "a boolean"
    if isinstance(v, int | float):
        return "a number" if not (isinstance(v, float) and math.isnan(v)) else "NaN"
    if isinstance(v, str):
        return f"the string {v!r}"
    if isinstance(v, list):
        return "a list"
    if isinstance(v, dict):
        return "an object"
    return type(v).__name__

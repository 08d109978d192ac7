"""The trainer's read views: the JSON documents the page reads over HTTP (library, diagram, examples, rules).

Each is a pure function of the session (and the scenario's lessons), run on the session's thread by
``Trainer``; ``create_app`` serves them under ``/api``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

from hitab.errors import HitabError
from hitab.model.behaviours import FLAG_BEHAVIOURS
from hitab.model.examples import ExampleKind
from hitab.model.jsonfmt import hfa_to_json
from hitab.model.library import Library
from hitab.model.params import Param, binding_text
from hitab.model.render import to_text
from hitab.scenarios.base import Lesson
from hitab.teach.checks import check_count
from hitab.teach.session import Session
from hitab.team.aggregates import TeamFeature
from hitab.team.command import behaviour_level

__all__ = [
    "LEVEL_KEY", "examples_doc", "finite", "hfa_doc", "library_doc", "remember_level", "rules_doc", "team_doc",
    "untaught_hfas", "why_doc",
]

_FLAGS = tuple(FLAG_BEHAVIOURS)  # start, done, failed


def _template_bindings(doc: Mapping[str, Any]) -> dict[str, Any]:
    """The ``bind`` object of a state, a role or a feature in the library JSON, as the page's bindings."""
    return {k: (v.get("target") or {"param": v.get("param")}) for k, v in doc.get("bind", {}).items()}


def _binding_json(b: Any) -> str | dict[str, str]:
    return {"param": b.name} if isinstance(b, Param) else str(b)



def library_doc(session: Session, lessons: Mapping[str, Lesson]) -> dict[str, Any]:
    """The Library tab's document: trained HFAs, basics, features, the scenario's lessons (ready "new HFA"s), the targets."""
    s = session
    lib = s.library
    level = _levels(s, lessons)
    hfas = []
    for name in lib.order():
        h = lib.hfa(name)
        params_of = lib.parameters_of
        hfas.append({
            "name": name,
            "parameters": list(h.parameters),
            "doc": h.doc,
            "states": [{"name": st.name, "behaviour": st.behaviour,
                        "bindings": {k: _binding_json(v) for k, v in st.bindings.items()},
                        "signature": st.behaviour + binding_text(st.bindings, params_of(st.behaviour))}
                       for st in h.states],
            "features": [f.column(lib.feature(f.feature).parameters) for f in h.features],
            "feature_uses": [{"feature": f.feature, "bindings": {k: _binding_json(v) for k, v in f.bindings.items()}}
                             for f in h.features],
            # What it is built from; the flags and the built-in done/failed features every HFA has are left out.
            "uses": sorted(u for u in lib.uses(name)
                           if u not in _FLAGS and not (u in lib.features and lib.feature(u).builtin)),
            "used_by": sorted(lib.used_by(name)),
            "learned": sorted(h.transitions),
            "examples": s.project.count(name),
            "lesson": name in lessons,
            "level": level(name),
            # Check episodes passed (hitab.teach.checks): a behaviour that never passed one is marked.
            "checks": check_count(s.project, name).to_json(),
        })
    basics = [{"name": n, "parameters": list(b.parameters), "doc": b.doc,
               "used_by": sorted(lib.used_by(n)), "level": level(n)}
              for n, b in lib.basic_behaviours.items()]
    # The level whose units read a feature: a team feature's own, none for the built-in flags (every level
    # has them), 0 for the world's sensors.
    feats = [{"name": n, "kind": f.kind.value, "parameters": list(f.parameters), "doc": f.doc,
              "builtin": f.builtin,
              "level": None if f.builtin else (f.level if isinstance(f, TeamFeature) else 0)}
             for n, f in lib.features.items()]
    templates = []
    for name, t in lessons.items():
        needs = sorted({b for st in t.hfa.states for b, _ in st.uses()} - set(_FLAGS))
        missing = [b for b in needs if b not in lib]
        untaught = untaught_hfas(lib, needs)
        doc = hfa_to_json(t.hfa)
        templates.append({
            "name": name, "doc": t.hfa.doc, "parameters": list(t.hfa.parameters),
            "states": [{"name": st["name"], "behaviour": st["behaviour"],
                        "bindings": _template_bindings(st),
                        "roles": {r: {"behaviour": use["behaviour"], "bindings": _template_bindings(use)}
                                  for r, use in st.get("roles", {}).items()}}
                       for st in doc["states"]],
            "features": [{"feature": f["feature"],
                          "bindings": {k: (v.get("target") or {"param": v.get("param")})
                                       for k, v in f.get("bind", {}).items()}}
                         for f in doc["features"]],
            "bindings": dict(t.bindings), "missing": missing, "untaught": untaught, "exists": name in lib,
            "level": t.level, "checks": check_count(s.project, name).to_json(),
        })
    return {
        "hfas": hfas, "basics": basics, "features": feats, "templates": templates,
        "targets": list(s.world.targets()),
        "training": {"hfa": s.hfa, "bindings": s.bindings, "agent": s.agent, "level": s.level,
                     "mode": s.mode.value},
    }


LEVEL_KEY = "level:"
"""A project's meta key for the level of the team an HFA was made or trained at (``level:<hfa>``)."""


def remember_level(session: Session, name: str) -> None:
    """Keep in the project the level of the team ``name`` is made or trained at (no team: nothing to keep)."""
    if session.team is not None:
        session.project.set_meta(LEVEL_KEY + name, str(session.level))


def _levels(session: Session, lessons: Mapping[str, Lesson]) -> Any:
    """The level of the team a behaviour runs at (None: every level, as the flags and idle), by name.

    A lesson's HFA is at the level the lesson trains; any other HFA at the level it was made or trained at,
    as the project keeps it (an HFA whose states are the robots' behaviours and that reads only done and
    failed may be the robots' own or their coordinator's: its definition cannot say); else at the level its
    features and states say (``hitab.team.command.behaviour_level``: a team feature's level, a team
    behaviour's own).
    """
    lib = session.library
    memo: dict[str, int] = {}

    def level(name: str) -> int | None:
        if name in lessons:
            return lessons[name].level
        if lib.is_hfa(name):
            kept = session.project.meta(LEVEL_KEY + name)
            if kept is not None and kept.isdigit():
                return int(kept)
        lv = behaviour_level(lib, name, memo)
        return None if lv < 0 else lv

    return level


def untaught_hfas(lib: Library, names: Iterable[str]) -> list[str]:
    """The HFAs among ``names`` (and the HFAs they run) that have no learned transition yet.

    Such an HFA never leaves its start state, so a lesson built on it would
    show a robot standing still: its lesson comes first.
    """
    hfas = {n for n in names if lib.is_hfa(n)}
    for n in list(hfas):
        hfas |= lib.requires(n)
    return sorted(n for n in hfas if not lib.hfa(n).transitions)


def hfa_doc(session: Session, name: str) -> dict[str, Any]:
    """An HFA's diagram: its states (kind, signature, learned), its edges learned or demonstrated, its text."""
    s = session
    lib = s.library
    h = lib.hfa(name)
    edges: dict[tuple[str, str], dict[str, Any]] = {}
    for src, fn in h.transitions.items():
        for t in sorted(fn.targets() - {src}):
            edges[(src, t)] = {"from": src, "to": t, "learned": True, "examples": 0}
    for e in s.project.examples(name):
        if e.kind is ExampleKind.DEFAULT or e.from_state == e.to_state:
            continue
        edge = edges.setdefault((e.from_state, e.to_state),
                                {"from": e.from_state, "to": e.to_state, "learned": False, "examples": 0})
        edge["examples"] += 1
    return {
        "name": name,
        "parameters": list(h.parameters),
        "doc": h.doc,
        "states": [{"name": st.name, "behaviour": st.behaviour,
                    "signature": st.behaviour + binding_text(st.bindings, lib.parameters_of(st.behaviour)),
                    "kind": "flag" if st.behaviour in _FLAGS else ("hfa" if lib.is_hfa(st.behaviour) else "basic"),
                    "learned": st.name in h.transitions}
                   for st in h.states],
        "features": [f.column(lib.feature(f.feature).parameters) for f in h.features],
        "edges": list(edges.values()),
        "text": to_text(lib, name, recursive=False),
    }


def examples_doc(session: Session, hfa: str | None, state: str | None, limit: int) -> dict[str, Any]:
    """The active examples of an HFA (the one trained by default), newest ``limit`` first."""
    s = session
    name = hfa or s.hfa
    if name is None:
        return {"hfa": None, "rows": [], "total": 0, "columns": []}
    s.library.hfa(name)
    rows = s.examples(state, hfa=name)
    cols = sorted({k for e in rows for k in e.features})
    shown = rows[-limit:][::-1]
    return {
        "hfa": name, "state": state, "total": len(rows), "columns": cols,
        "rows": [{"id": e.id, "from": e.from_state, "to": e.to_state, "kind": e.kind.value, "tick": e.tick,
                  "episode": e.episode, "agent": e.agent, "pair": e.pair,
                  "features": {k: (round(v, 3) if math.isfinite(v) else None) for k, v in e.features.items()}}
                 for e in shown],
    }


def rules_doc(session: Session, hfa: str | None, state: str) -> dict[str, Any]:
    """What a state has learned, as rules, with a one-line summary of how many examples it came from."""
    s = session
    name = hfa or s.hfa
    if name is None:
        raise HitabError("no HFA is being trained: say which one (?hfa=NAME)")
    text = s.describe(state, name).strip("\n")
    if text.startswith(": "):  # a tree that is one leaf: whatever the features say
        text = "always" + text[1:]
    n = len(s.examples(state, hfa=name))
    learned = state in s.library.hfa(name).transitions
    summary = (f"{state} → … learned from {n} example{'s' if n != 1 else ''} with {s.classifier_for(name)}"
               if learned else f"{state}: {n} example{'s' if n != 1 else ''}, nothing learned yet")
    return {"hfa": name, "state": state, "rules": text, "summary": summary, "examples": n, "learned": learned}


def finite(doc: Any) -> Any:
    """``doc`` with every NaN or infinity (a missing feature value) as null, for JSON."""
    if isinstance(doc, float):
        return doc if math.isfinite(doc) else None
    if isinstance(doc, dict):
        return {k: finite(v) for k, v in doc.items()}
    if isinstance(doc, list | tuple):
        return [finite(v) for v in doc]
    return doc


def why_doc(session: Session) -> dict[str, Any]:
    """Why the trained agent's HFA decides what it decides now: its choice and the examples behind it."""
    if session.hfa is None:
        raise HitabError("no HFA is being trained: start a lesson or define a new HFA first")
    return finite(session.why().to_json())


def team_doc(session: Session) -> dict[str, Any]:
    """Who is whose in the team: each agent's role and level-1 coordinator, each such coordinator's role.

    Read by the page when a frame's ``team_rev`` changes (not sent with every frame: a swarm has thousands).
    """
    team = session.team
    if team is None:
        raise HitabError("this world has no team: there are no coordinators to draw")
    n = session.agents_runtime.n
    return {"n": n, "roles": [team.role_of(0, a) for a in range(n)], "groups": team.parent(0).tolist(),
            "group_roles": [team.role_of(1, g) for g in range(team.layer(1).n)]}

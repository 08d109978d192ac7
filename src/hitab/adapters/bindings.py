"""What the adapters and the scenarios over environments share: behaviours and features bound by name, their
parsing, and the missing-extra error."""

from __future__ import annotations

import importlib
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import ModuleType

import numpy as np

from hitab.errors import DefinitionError, HitabError
from hitab.model.behaviours import FLAG_BEHAVIOURS
from hitab.model.features import Feature, FeatureKind, FeatureUse
from hitab.model.library import Library
from hitab.model.params import Param, Target
from hitab.model.world import World

__all__ = ["BoundBehaviour", "BoundFeature", "bound_behaviours", "bound_features", "need", "parse_use"]

_USE = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:\((.*)\))?\s*$")


def need(module: str) -> ModuleType:
    """Import an optional dependency of the adapters, or say which extra installs it."""
    try:
        return importlib.import_module(module)
    except ImportError as e:  # pragma: no cover - the test extra installs them all
        raise HitabError(f"{module} is not installed ({e}); install the adapters' extra: pip install 'hitab[envs]'") from None


def parse_use(text: str, parameters: Sequence[str]) -> dict[str, str]:
    """``goto(ball)`` → {"T": "ball"} for a behaviour or feature taking ``parameters``, in order."""
    m = _USE.match(text)
    if not m:
        raise DefinitionError(f"expected NAME or NAME(TARGET, ...) such as 'goto(ball)'. Got {text!r} instead.")
    args = [a.strip() for a in m.group(2).split(",")] if m.group(2) and m.group(2).strip() else []
    # A selector such as nearest(intruder) contains a parenthesis: rejoin what the split cut.
    joined: list[str] = []
    for a in args:
        if joined and joined[-1].count("(") > joined[-1].count(")"):
            joined[-1] += "," + a
        else:
            joined.append(a)
    if len(joined) != len(parameters):
        raise DefinitionError(
            f"{m.group(1)!r} takes {len(parameters)} target(s) {list(parameters)}; {text!r} gives {len(joined)}"
        )
    return dict(zip(parameters, joined, strict=True))


@dataclass(frozen=True)
class BoundBehaviour:
    """A behaviour of a library with every parameter bound to a target: one action of an env."""

    behaviour: str
    bindings: Mapping[str, str] = field(default_factory=dict)

    @property
    def label(self) -> str:
        return self.behaviour + (f"({', '.join(self.bindings.values())})" if self.bindings else "")


@dataclass(frozen=True)
class BoundFeature:
    """A feature of a library with every parameter bound to a target: one column of an observation."""

    feature: Feature
    args: Mapping[str, str]
    column: str

    def read(self, world: World, agents: np.ndarray) -> np.ndarray:
        f = self.feature
        if f.compute is not None:
            return np.asarray(f.compute(world, agents, self.args), dtype=float)
        return np.asarray(world.compute(f.name, agents, self.args), dtype=float)

    def bounds(self) -> tuple[float, float]:
        """The interval a value of this feature lies in (what a learner's observation space says)."""
        f = self.feature
        if f.kind is FeatureKind.BOOLEAN:
            return 0.0, 1.0
        if f.kind is FeatureKind.CATEGORICAL:
            return 0.0, float(len(f.values or ()) - 1)
        if f.kind is FeatureKind.TOROIDAL:
            # Worlds report angles in (-period/2, period/2] or [0, period): both fit.
            p = float(f.period or 0.0)
            return -p, p
        return -np.inf, np.inf


def bound_behaviours(library: Library, world: World, wanted: Sequence[str | BoundBehaviour | tuple[str, Mapping[str, str]]]) -> list[BoundBehaviour]:
    """Resolve ``["turn_left", "goto(ball)", ("goto", {"T": "home"})]`` against a library and world."""
    out: list[BoundBehaviour] = []
    for w in wanted:
        if isinstance(w, BoundBehaviour):
            bb = w
        elif isinstance(w, tuple):
            bb = BoundBehaviour(w[0], dict(w[1]))
        else:
            m = _USE.match(w)
            name = m.group(1) if m else w
            b = library.get(name)
            params = tuple(getattr(b, "parameters", ()))
            bb = BoundBehaviour(name, parse_use(w, params))
        b = library.get(bb.behaviour)
        params = tuple(getattr(b, "parameters", ()))
        if set(params) != set(bb.bindings):
            raise DefinitionError(f"behaviour {bb.behaviour!r} takes parameters {list(params)}; got {dict(bb.bindings)}")
        for t in bb.bindings.values():
            world.check_target(t)
        if bb.behaviour in FLAG_BEHAVIOURS:
            raise DefinitionError(f"{bb.behaviour!r} is a flag state, not an action")
        out.append(bb)
    if not out:
        raise DefinitionError("an env needs at least one action (behaviour)")
    labels = [b.label for b in out]
    if len(set(labels)) != len(labels):
        raise DefinitionError(f"the actions repeat a behaviour: {labels}")
    return out


def bound_features(library: Library, world: World, wanted: Sequence[str | FeatureUse]) -> list[BoundFeature]:
    """Resolve ``["visible(ball)", FeatureUse("distance_to", {"T": "ball"})]`` into observation columns."""
    out: list[BoundFeature] = []
    for w in wanted:
        if isinstance(w, FeatureUse):
            f = library.feature(w.feature)
            args: dict[str, str] = {}
            for p in f.parameters:
                b = w.bindings.get(p)
                if not isinstance(b, Target):
                    what = "unbound" if b is None else f"bound to the parameter {b}" if isinstance(b, Param) else repr(b)
                    raise DefinitionError(f"feature {w.feature!r}: parameter {p!r} is {what}; an observation needs a target")
                args[p] = b.name
        else:
            m = _USE.match(w)
            f = library.feature(m.group(1) if m else w)
            args = parse_use(w, f.parameters)
        if f.builtin:
            raise DefinitionError(f"{f.name!r} is an HFA's own flag, not something the world observes")
        for t in args.values():
            world.check_target(t)
        column = f.name + (f"({', '.join(args[p] for p in f.parameters)})" if f.parameters else "")
        out.append(BoundFeature(f, args, column))
    if not out:
        raise DefinitionError("an observation needs at least one feature")
    return out

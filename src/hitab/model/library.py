"""The behaviour library: basic behaviours and features (Python, by name) and HFAs (data)."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping
from typing import Any

from hitab.errors import DefinitionError
from hitab.model.behaviours import FLAG_BEHAVIOURS, RAISING_FLAGS, Behaviour, FlagBehaviour, Idle
from hitab.model.features import DONE, FAILED, Feature
from hitab.model.hfa import HFA
from hitab.model.params import Param, valid_name
from hitab.model.registry import Registry

__all__ = ["Library", "basics", "basics_names", "register_basics"]

_BUILTIN_FEATURES = {DONE.name: DONE, FAILED.name: FAILED}


class Library:
    """All behaviours known to a project: basic ones (Python) and trained HFAs (data).

    The library refuses anything that would break it: a recursive HFA, an
    unknown or unbound parameter, an unknown behaviour or feature, duplicate
    state names, and removing or changing something others use in an
    incompatible way. Every refusal is a ``DefinitionError`` naming the HFA,
    the state and the problem.

    ``basics`` names the registered set of basic behaviours and features the
    library was built on (see ``register_basics``), so that a saved library
    can be loaded again with the same Python.
    """

    def __init__(
        self,
        behaviours: Iterable[Behaviour | type[Behaviour]] = (),
        features: Iterable[Feature] = (),
        hfas: Iterable[HFA] = (),
        *,
        basics: str | None = None,
    ) -> None:
        self.basics = basics
        self._basic: dict[str, Behaviour] = {}
        self._features: dict[str, Feature] = dict(_BUILTIN_FEATURES)
        self._hfas: dict[str, HFA] = {}
        self.add_behaviour(Idle())
        for b in behaviours:
            self.add_behaviour(b)
        for f in features:
            self.add_feature(f)
        for h in hfas:
            self.add(h)

    # ------------------------------------------------------------------ basics

    def add_behaviour(self, behaviour: Behaviour | type[Behaviour]) -> Behaviour:
        """Register a basic behaviour (an instance, or a class with a no-argument constructor)."""
        b = behaviour() if isinstance(behaviour, type) else behaviour
        if isinstance(b, FlagBehaviour) or b.name in FLAG_BEHAVIOURS:
            raise DefinitionError(f"{b.name!r} is a flag behaviour built into every library")
        type(b).check_definition() if not isinstance(b, FlagBehaviour) else None
        if b.name in self._hfas:
            raise DefinitionError(f"{b.name!r} is already an HFA in this library")
        old = self._basic.get(b.name)
        if old is not None and old.signature() != b.signature():
            self._check_users_compatible(b.name, tuple(b.parameters))
        self._basic[b.name] = b
        return b

    def add_feature(self, feature: Feature) -> Feature:
        """Register a feature by name."""
        if feature.name in _BUILTIN_FEATURES:
            raise DefinitionError(f"{feature.name!r} is a built-in feature")
        old = self._features.get(feature.name)
        if old is not None and old.signature() != feature.signature():
            users = sorted(self.used_by(feature.name))
            if users:
                raise DefinitionError(
                    f"feature {feature.name!r} is used by {users}; changing it from "
                    f"{old.signature()} to {feature.signature()} would break them"
                )
        self._features[feature.name] = feature
        return feature

    # ------------------------------------------------------------------ lookup

    def __contains__(self, name: object) -> bool:
        return name in FLAG_BEHAVIOURS or name in self._basic or name in self._hfas

    def get(self, name: str) -> Behaviour | HFA:
        """The behaviour called ``name``: a flag, a basic behaviour or an HFA."""
        if name in FLAG_BEHAVIOURS:
            return FLAG_BEHAVIOURS[name]
        if name in self._basic:
            return self._basic[name]
        if name in self._hfas:
            return self._hfas[name]
        raise DefinitionError(f"unknown behaviour {name!r}; the library has {sorted(self.names())}")

    def hfa(self, name: str) -> HFA:
        if name not in self._hfas:
            raise DefinitionError(f"no HFA {name!r} in the library; HFAs are {sorted(self._hfas)}")
        return self._hfas[name]

    def feature(self, name: str) -> Feature:
        if name not in self._features:
            raise DefinitionError(f"unknown feature {name!r}; the library has {sorted(self._features)}")
        return self._features[name]

    def names(self) -> list[str]:
        return [*FLAG_BEHAVIOURS, *self._basic, *self._hfas]

    @property
    def hfas(self) -> Mapping[str, HFA]:
        return dict(self._hfas)

    @property
    def basic_behaviours(self) -> Mapping[str, Behaviour]:
        return dict(self._basic)

    @property
    def features(self) -> Mapping[str, Feature]:
        return dict(self._features)

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    def parameters_of(self, name: str) -> tuple[str, ...]:
        b = self.get(name)
        return tuple(b.parameters)

    def is_hfa(self, name: str) -> bool:
        return name in self._hfas

    # ------------------------------------------------------------------ dependencies

    def uses(self, name: str) -> set[str]:
        """What ``name`` uses directly: the behaviours of its states and its features."""
        if name not in self._hfas:
            return set()
        h = self._hfas[name]
        return {b for s in h.states for b, _ in s.uses()} | {f.feature for f in h.features}

    def used_by(self, name: str) -> set[str]:
        """The HFAs that use ``name`` directly, as a state's behaviour or as a feature."""
        return {h for h in self._hfas if name in self.uses(h)}

    def requires(self, name: str) -> set[str]:
        """Every HFA that ``name`` runs, directly or through others (not itself)."""
        seen: set[str] = set()
        todo = [name]
        while todo:
            for dep in self.uses(todo.pop()):
                if dep in self._hfas and dep not in seen:
                    seen.add(dep)
                    todo.append(dep)
        return seen

    def depth(self, name: str) -> int:
        """How many HFA levels running ``name`` takes (a basic behaviour: 0)."""
        if name not in self._hfas:
            return 0
        return 1 + max((self.depth(s.behaviour) for s in self._hfas[name].states), default=0)

    def order(self) -> list[str]:
        """HFA names with every HFA after the HFAs it uses (bottom-up)."""
        out: list[str] = []
        done: set[str] = set()

        def visit(n: str) -> None:
            if n in done:
                return
            done.add(n)
            for d in sorted(self.uses(n)):
                if d in self._hfas:
                    visit(d)
            out.append(n)

        for n in self._hfas:
            visit(n)
        return out

    # ------------------------------------------------------------------ HFAs

    def add(self, hfa: HFA) -> HFA:
        """Validate ``hfa`` and put it in the library, replacing an HFA of the same name."""
        self.validate(hfa)
        old = self._hfas.get(hfa.name)
        if old is not None and old.parameters != hfa.parameters:
            self._check_users_compatible(hfa.name, hfa.parameters)
        self._hfas[hfa.name] = hfa
        return hfa

    def remove(self, name: str) -> None:
        """Remove a behaviour or feature; refused while others use it."""
        users = sorted(self.used_by(name))
        if users:
            raise DefinitionError(f"cannot remove {name!r}: it is used by {users}")
        if name in self._hfas:
            del self._hfas[name]
        elif name in self._basic:
            del self._basic[name]
        elif name in self._features and name not in _BUILTIN_FEATURES:
            del self._features[name]
        else:
            raise DefinitionError(f"cannot remove {name!r}: no such behaviour or feature")

    def _check_users_compatible(self, name: str, parameters: tuple[str, ...]) -> None:
        for user in sorted(self.used_by(name)):
            h = self._hfas[user]
            for s in h.states:
                if any(b == name and set(binds) != set(parameters) for b, binds in s.uses()):
                    raise DefinitionError(
                        f"changing {name!r} to take parameters {list(parameters)} would break this state, "
                        "which binds other parameters",
                        hfa=user,
                        state=s.name,
                    )
            for f in h.features:
                if f.feature == name and set(f.bindings) != set(parameters):
                    raise DefinitionError(
                        f"changing feature {name!r} would break this HFA's use of it", hfa=user
                    )

    def validate(self, hfa: HFA) -> None:
        """Raise ``DefinitionError`` unless ``hfa`` can be added to this library as it is."""
        name = hfa.name
        if name in FLAG_BEHAVIOURS or name in self._basic:
            raise DefinitionError(f"{name!r} is already a basic behaviour", hfa=name)
        seen_params: set[str] = set()
        for p in hfa.parameters:
            if not valid_name(p):
                raise DefinitionError(f"parameter {p!r} is not an identifier", hfa=name)
            if p in seen_params:
                raise DefinitionError(f"parameter {p!r} is declared twice", hfa=name)
            seen_params.add(p)
        names: set[str] = set()
        for s in hfa.states:
            if not valid_name(s.name):
                raise DefinitionError("a state name must be an identifier", hfa=name, state=str(s.name))
            if s.name in names:
                raise DefinitionError("duplicate state name", hfa=name, state=s.name)
            names.add(s.name)
            for role, (b, binds) in [(None, (s.behaviour, s.bindings)), *s.roles.items()]:
                what = f"behaviour {b!r}" + (f" (role {role!r})" if role is not None else "")
                if b == name:
                    raise DefinitionError("an HFA cannot run itself", hfa=name, state=s.name)
                if b not in self:
                    raise DefinitionError(
                        f"unknown {what}; the library has {sorted(self.names())}", hfa=name, state=s.name
                    )
                if b in self._hfas and name in self.requires(b) | {b}:
                    raise DefinitionError(
                        f"running {b!r} here would make {name!r} run itself through {b!r}", hfa=name, state=s.name
                    )
                if role is not None and b in FLAG_BEHAVIOURS:
                    raise DefinitionError(f"role {role!r} cannot run the flag behaviour {b!r}", hfa=name, state=s.name)
                self._check_bindings(hfa, self.parameters_of(b), binds, what, s.name)
        if hfa.states[0].name != "start" or hfa.states[0].behaviour != "start":
            raise DefinitionError("the first state must be 'start' running 'start'", hfa=name)
        columns: set[str] = set()
        for fu in hfa.features:
            if fu.feature not in self._features:
                raise DefinitionError(
                    f"unknown feature {fu.feature!r}; the library has {sorted(self._features)}", hfa=name
                )
            f = self._features[fu.feature]
            self._check_bindings(hfa, f.parameters, fu.bindings, f"feature {fu.feature!r}", None)
            col = fu.column(f.parameters)
            if col in columns:
                raise DefinitionError(f"feature {col!r} is listed twice", hfa=name)
            columns.add(col)
        for state, fn in hfa.transitions.items():
            if state not in names:
                raise DefinitionError("a transition function is given for a state the HFA does not have", hfa=name, state=state)
            if hfa.state(state).behaviour in RAISING_FLAGS:
                raise DefinitionError("a flag state returns to start at once and has no transitions", hfa=name, state=state)
            bad_t = sorted(fn.targets() - names)
            if bad_t:
                raise DefinitionError(f"its transitions lead to unknown states {bad_t}", hfa=name, state=state)
            bad_c = sorted(fn.columns() - columns)
            if bad_c:
                raise DefinitionError(
                    f"its transitions read features {bad_c} the HFA does not have (it has {sorted(columns)})",
                    hfa=name,
                    state=state,
                )

    def _check_bindings(
        self, hfa: HFA, wanted: tuple[str, ...], given: Mapping[str, Any], what: str, state: str | None
    ) -> None:
        missing = [p for p in wanted if p not in given]
        if missing:
            raise DefinitionError(f"{what} needs parameters {missing} bound", hfa=hfa.name, state=state)
        unknown = sorted(set(given) - set(wanted))
        if unknown:
            raise DefinitionError(
                f"{what} has no parameters {unknown} (it takes {list(wanted)})", hfa=hfa.name, state=state
            )
        for p, b in given.items():
            if isinstance(b, Param) and b.name not in hfa.parameters:
                raise DefinitionError(
                    f"{what} binds {p!r} to {b.name!r}, which is not a parameter of the HFA "
                    f"(it has {list(hfa.parameters)})",
                    hfa=hfa.name,
                    state=state,
                )

    def problems(self) -> list[DefinitionError]:
        """Every problem found by validating each HFA against the rest (for ``hitab check``)."""
        out: list[DefinitionError] = []
        for n in self.order():
            try:
                self.validate(self._hfas[n])
            except DefinitionError as e:
                out.append(e)
        return out

    def copy(self) -> Library:
        lib = Library(basics=self.basics)
        lib._basic = dict(self._basic)
        lib._features = dict(self._features)
        lib._hfas = dict(self._hfas)
        return lib

    def __repr__(self) -> str:
        return f"<Library basics={self.basics!r}: {len(self._basic)} basic, {len(self._hfas)} HFAs>"


_BASICS: Registry[Callable[[], Library]] = Registry(
    "basics",
    error=DefinitionError,
    # Found by name through entry points, hitab's own too: loading a library imports no world until it asks.
    group="hitab.basics",
    prefixes="hitab.basics.prefixes",
)


def register_basics(name: str, factory: Callable[[], Library], *, replace: bool = False) -> None:
    """Register a named set of basic behaviours and features (a world's or a scenario's).

    A name already registered with another factory is a DefinitionError unless ``replace``.
    """
    _BASICS.register(name, factory, replace=replace)


def basics(name: str) -> Library:
    """A fresh library holding the basic behaviours and features registered under ``name``."""
    lib = _BASICS[name]()
    lib.basics = name
    return lib


def basics_names() -> list[str]:
    return _BASICS.names()

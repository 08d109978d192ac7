"""Commands: how a coordinator's states become behaviours of its children.

Each layer of a team runs in its own ``Runtime`` over a ``TeamLibrary``, a
live, read-only view of the session's library:

* for the coordinators of level ``k``, a coordinator HFA of level ``k`` is
  returned with every state that runs a behaviour of level ``k - 1`` (or
  has ``roles``) bound to a ``Command``: a basic behaviour of the
  coordinator whose ``start`` switches every child of the coordinators
  entering the state, at once, to that behaviour (per role, if the state
  has roles). States that run another level-``k`` HFA or a
  ``TeamBehaviour`` are the coordinator's own and recurse as usual;
* a child runs a commanded behaviour ``B`` under a one-state HFA
  ``_team_run__B`` whose top level is held, so that the child does not
  leave ``B`` by its own top-level transitions while ``B``, if an HFA, runs
  its own learned transitions inside (DESIGN.md, Coordinators).

Which HFAs are coordinators' is read from the HFAs themselves: an HFA's
level is the highest level of the team features it reads and of the
behaviours its states run (``TeamFeature.level``, ``TeamBehaviour.level``);
agent HFAs read none and are level 0. A coordinator HFA must therefore read
at least one team feature of its level (an aggregate or a global feature)
or run a coordinator HFA or team behaviour of its level. The flag
behaviours and ``idle`` belong to every level: a coordinator state bound
to ``idle`` leaves its children running their last command.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from hitab.errors import DefinitionError
from hitab.model.behaviours import FLAG_BEHAVIOURS, Behaviour, Context
from hitab.model.features import Feature
from hitab.model.hfa import HFA, State
from hitab.model.library import Library
from hitab.model.params import Binding, Param
from hitab.team.aggregates import TeamFeature

if TYPE_CHECKING:
    from hitab.team.hierarchy import Team

__all__ = ["RUN_PREFIX", "Command", "TeamBehaviour", "TeamLibrary", "behaviour_level", "commanded", "is_wrapper",
           "run_name"]

RUN_PREFIX = "_team_run__"
"""A commanded child's top level runs the HFA ``RUN_PREFIX + behaviour``, held in its one state ``run``."""
_ANY = -1  # the level of the flag behaviours and idle: every level has them
_OWN = ("idle",)


class TeamBehaviour(Behaviour):
    """A basic behaviour of the coordinators at ``level`` themselves (not a command for their children).

    ``ctx.world`` is the layer's ``CoordinatorWorld`` and ``ctx.world.team``
    the ``Team``: a team behaviour may, for instance, move children between
    groups (``team.move``). Subclass it and write ``tick`` (and ``start``).
    """

    level: ClassVar[int] = 1

    def tick(self, ctx: Context, agents: np.ndarray) -> np.ndarray | None:
        return None


class Command(Behaviour):
    """A coordinator state's behaviour for its children: starting it switches every child at once.

    ``default`` is the (behaviour, bindings) for every child; ``roles`` gives
    children of a role their own. Bindings map the child behaviour's
    parameters to this command's parameters, which the coordinator's runtime
    resolves to targets.
    """

    def __init__(
        self,
        team: Team,
        level: int,
        name: str,
        default: tuple[str, Mapping[str, str]],
        roles: Mapping[str, tuple[str, Mapping[str, str]]] | None = None,
        parameters: Sequence[str] = (),
    ) -> None:
        self.name = name  # type: ignore[misc]
        self.parameters = tuple(parameters)  # type: ignore[misc]
        self.team = team
        self.level = level
        self.default = (default[0], dict(default[1]))
        self.roles = {r: (b, dict(m)) for r, (b, m) in (roles or {}).items()}
        parts = [f"{default[0]}"] + [f"{r}: {b}" for r, (b, _) in self.roles.items()]
        self.doc = "command the children: " + ", ".join(parts)  # type: ignore[misc]

    def use(self, role: str | None) -> tuple[str, dict[str, str]]:
        """The (behaviour, bindings to this command's parameters) for a child of ``role``."""
        if role is not None and role in self.roles:
            return self.roles[role]
        return self.default

    def start(self, ctx: Context, agents: np.ndarray) -> None:
        self.team.issue(self.level, agents, self, dict(ctx.args))

    def stop(self, ctx: Context, agents: np.ndarray) -> None:
        self.team.withdraw(self.level, agents, self)

    def tick(self, ctx: Context, agents: np.ndarray) -> np.ndarray | None:
        return None

    def same(self, other: Command) -> bool:
        return self.default == other.default and self.roles == other.roles and self.parameters == other.parameters

    def __repr__(self) -> str:
        return f"<command {self.doc[len('command the children: '):]}>"


def run_name(behaviour: str) -> str:
    """The name of the wrapper HFA a commanded child's top level runs to run ``behaviour``."""
    return RUN_PREFIX + behaviour


def commanded(name: str) -> str | None:
    """The behaviour the wrapper HFA ``name`` runs; None if ``name`` is not a wrapper (``run_name`` undone)."""
    return name[len(RUN_PREFIX):] if name.startswith(RUN_PREFIX) else None


def is_wrapper(name: str) -> bool:
    """Whether ``name`` is the wrapper HFA of a commanded behaviour."""
    return commanded(name) is not None


def behaviour_level(lib: Library, name: str, memo: dict[str, int] | None = None) -> int:
    """The level of the agents that run ``name``: 0 for the world's agents, k for level-k coordinators.

    -1 for the flag behaviours and ``idle``, which every level has.
    """
    if name in FLAG_BEHAVIOURS or name in _OWN:
        return _ANY
    memo = {} if memo is None else memo
    if name in memo:
        return memo[name]
    b = lib.get(name)
    lv = 0
    if isinstance(b, HFA):
        for fu in b.features:
            f = lib.feature(fu.feature)
            if isinstance(f, TeamFeature):
                lv = max(lv, f.level)
        for s in b.states:
            for beh, _ in s.uses():
                lv = max(lv, behaviour_level(lib, beh, memo))
    elif isinstance(b, TeamBehaviour):
        lv = int(type(b).level)
    memo[name] = lv
    return lv


class TeamLibrary(Library):
    """The library as the agents of one layer of a team see it: live and read-only (see the module docstring)."""

    def __init__(self, team: Team, layer: int) -> None:
        # Not Library.__init__: the view holds nothing of its own; every lookup goes to the team's library.
        self.team = team
        self.layer = layer
        self.basics = team.library.basics
        self._basic = {}
        self._features = {}
        self._hfas = {}
        self._wrappers: dict[str, tuple[tuple[str, ...], HFA]] = {}
        self._rewritten: dict[str, tuple[HFA, HFA]] = {}
        self._commands: dict[str, Command] = {}
        self._command_names: dict[tuple[str, str], str] = {}

    @property
    def base(self) -> Library:
        return self.team.library

    # ------------------------------------------------------------------ read-only

    def _refuse(self, *_: Any, **__: Any) -> Any:
        raise DefinitionError(
            "a team layer's library is a read-only view; add behaviours, features and HFAs to the session's library"
        )

    add = _refuse
    add_behaviour = _refuse
    add_feature = _refuse
    remove = _refuse

    # ------------------------------------------------------------------ lookup

    def level_of(self, name: str) -> int:
        return behaviour_level(self.base, name)

    def __contains__(self, name: object) -> bool:
        if not isinstance(name, str):
            return False
        try:
            self.get(name)
        except DefinitionError:
            return False
        return True

    def get(self, name: str) -> Behaviour | HFA:
        if name in FLAG_BEHAVIOURS or name in _OWN:
            return self.base.get(name)
        inner = commanded(name)
        if inner is not None:
            return self._wrapper(inner)
        if name in self._commands:
            return self._commands[name]
        if self.layer == 0:
            b = self.base.get(name)
            lv = self.level_of(name)
            if lv > 0:
                raise DefinitionError(f"{name!r} is a behaviour of level-{lv} coordinators; agents cannot run it")
            return b
        k = self.layer
        lv = self.level_of(name)
        if lv == k:
            b = self.base.get(name)
            return self._rewrite(b) if isinstance(b, HFA) else b
        if lv == k - 1:
            return self._plain_command(name)
        raise DefinitionError(
            f"{name!r} is a behaviour of level {lv}; level-{k} coordinators run level-{k} behaviours "
            f"and command level-{k - 1} ones"
        )

    def hfa(self, name: str) -> HFA:
        b = self.get(name)
        if not isinstance(b, HFA):
            raise DefinitionError(f"{name!r} is not an HFA here (level {self.layer} of the team)")
        return b

    def is_hfa(self, name: str) -> bool:
        try:
            return isinstance(self.get(name), HFA)
        except DefinitionError:
            return False

    def feature(self, name: str) -> Feature:
        return self.base.feature(name)

    def names(self) -> list[str]:
        return self.base.names()

    def __iter__(self) -> Iterator[str]:
        return iter(self.names())

    @property
    def hfas(self) -> Mapping[str, HFA]:
        return self.base.hfas

    @property
    def basic_behaviours(self) -> Mapping[str, Behaviour]:
        return self.base.basic_behaviours

    @property
    def features(self) -> Mapping[str, Feature]:
        return self.base.features

    def parameters_of(self, name: str) -> tuple[str, ...]:
        return tuple(self.get(name).parameters)

    def copy(self) -> Library:
        return self.base.copy()

    def __repr__(self) -> str:
        return f"<TeamLibrary level {self.layer} over {self.base!r}>"

    # ------------------------------------------------------------------ wrappers and commands

    def _wrapper(self, behaviour: str) -> HFA:
        lv = self.level_of(behaviour)
        if lv not in (_ANY, self.layer):
            raise DefinitionError(
                f"{behaviour!r} is a behaviour of level {lv}; it cannot be commanded to level {self.layer}"
            )
        params = tuple(self.base.parameters_of(behaviour))
        hit = self._wrappers.get(behaviour)
        if hit is not None and hit[0] == params:
            return hit[1]
        h = HFA(run_name(behaviour), (State("run", behaviour, {p: Param(p) for p in params}),), (), params,
                doc=f"run {behaviour!r} as commanded by a coordinator, without leaving it")
        self._wrappers[behaviour] = (params, h)
        return h

    def _register(self, key: tuple[str, str], cmd: Command) -> Command:
        name = self._command_names.get(key)
        if name is not None and self._commands[name].same(cmd):
            return self._commands[name]
        if name is None:
            name = f"_team_cmd{len(self._command_names)}__{key[0]}__{key[1]}"
            self._command_names[key] = name
        cmd.name = name  # type: ignore[misc]
        self._commands[name] = cmd
        return cmd

    def _plain_command(self, behaviour: str) -> Command:
        params = tuple(self.base.parameters_of(behaviour))
        cmd = Command(self.team, self.layer, "", (behaviour, {p: p for p in params}), parameters=params)
        return self._register(("", behaviour), cmd)

    def _rewrite(self, h: HFA) -> HFA:
        hit = self._rewritten.get(h.name)
        if hit is not None and hit[0] is h:
            return hit[1]
        k = self.layer
        for fu in h.features:
            f = self.base.feature(fu.feature)
            if f.builtin:
                continue
            if not isinstance(f, TeamFeature) or f.level != k:
                got = f"a team feature of level {f.level}" if isinstance(f, TeamFeature) else "a feature of the agents"
                raise DefinitionError(
                    f"a level-{k} coordinator reads only level-{k} team features (aggregates of its children or "
                    f"global features) and done/failed; {fu.feature!r} is {got}",
                    hfa=h.name,
                )
        states: list[State] = []
        for s in h.states:
            lv = self.level_of(s.behaviour)
            if not s.roles and (s.behaviour in FLAG_BEHAVIOURS or s.behaviour in _OWN or lv == k):
                states.append(s)  # the coordinator's own: a flag, idle, a coordinator HFA or team behaviour
                continue
            bindings: dict[str, Binding] = {}
            uses: list[tuple[str, dict[str, str]]] = []
            for role, (b, binds) in [(None, (s.behaviour, s.bindings)), *s.roles.items()]:
                blv = self.level_of(b)
                if blv not in (_ANY, k - 1) or b in FLAG_BEHAVIOURS:
                    what = f"role {role!r} runs" if role is not None else "it runs"
                    raise DefinitionError(
                        f"{what} {b!r}, a behaviour of level {blv}; a level-{k} coordinator's states run "
                        f"level-{k} behaviours or command level-{k - 1} ones",
                        hfa=h.name, state=s.name,
                    )
                m: dict[str, str] = {}
                for cp, binding in binds.items():
                    own = f"p{len(bindings)}"
                    bindings[own] = binding
                    m[cp] = own
                uses.append((b, m))
            role_uses = {r: uses[i + 1] for i, r in enumerate(s.roles)}
            cmd = self._register((h.name, s.name),
                                 Command(self.team, k, "", uses[0], role_uses, parameters=tuple(bindings)))
            states.append(State(s.name, cmd.name, bindings))
        new = HFA(h.name, tuple(states), h.features, h.parameters, dict(h.transitions), h.doc)
        self._rewritten[h.name] = (h, new)
        return new

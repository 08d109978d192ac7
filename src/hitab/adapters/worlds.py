"""Other people's environments as hitab worlds: any Gymnasium ``Env``, any PettingZoo ``ParallelEnv``.

A world over an env declares its features from the observation and its
basic behaviours from actions:

* ``Observed("velocity", 1)``: column 1 of the agent's (flattened)
  observation; ``Observed("dx", {"landmark_0": 4, "landmark_1": 6},
  parameters=("L",))`` takes the column by the target ``L`` is bound to;
  ``Observed("speed", fn)``: ``fn(obs, args)`` computes one value per row of
  a batch of observations. Each has a kind (``continuous``, ``toroidal`` with
  a period, ``categorical`` with its values, ``boolean``).
* ``Action("push_left", 0)``: a discrete action; ``Action("thrust", [1.0])``:
  a constant continuous action; ``Action("steer", fn)``: ``fn(obs, args)``
  gives the actions of a batch (continuous, or discrete indices).

Without declarations the observation's columns are ``obs_0`` …, the
discrete actions ``action_0`` … (well-known environments come with their
own names: ``MountainCar-v0`` reads ``position`` and ``velocity`` and has
``push_left``, ``coast``, ``push_right``).

``copies`` environments run side by side, one agent each (or one team each
for a ParallelEnv), so a batch of episodes is one world, as for the arena.
An agent whose episode has ended (terminated or truncated) stays where it
ended; ``episode_over`` says which copies are over, ``terminated`` which
ended by the environment's own verdict. Seeds: ``reset(seed)`` seeds copy
``i`` from ``numpy.random.SeedSequence(seed)``, so the same seed gives the
same episodes.
"""

from __future__ import annotations

import copy
import importlib
import os
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces

from hitab.errors import DefinitionError, WorldError
from hitab.model.behaviours import Behaviour, Context
from hitab.model.features import Feature, FeatureKind
from hitab.model.library import Library
from hitab.model.scene import Picture, Scene
from hitab.model.world import World

__all__ = [
    "KNOWN",
    "Action",
    "EnvWorld",
    "GymWorld",
    "Observed",
    "ParallelWorld",
    "make_env_world",
    "parse_env",
]

ObsFn = Callable[[np.ndarray, Mapping[str, str]], np.ndarray]


@dataclass(frozen=True)
class Observed:
    """A feature declared from the observation: a column, a column per target, or a function."""

    name: str
    source: int | Mapping[str, int] | ObsFn
    kind: FeatureKind | str = FeatureKind.CONTINUOUS
    parameters: tuple[str, ...] = ()
    period: float | None = None
    values: tuple[str, ...] | None = None
    doc: str = ""

    def feature(self) -> Feature:
        """The library's feature: the world computes it by name (``EnvWorld.compute``)."""
        return Feature(self.name, FeatureKind(self.kind), tuple(self.parameters), period=self.period,
                       values=self.values, doc=self.doc or f"{self.name}, read from the observation")


@dataclass(frozen=True)
class Action:
    """A basic behaviour declared from actions: a discrete index, a constant vector, or a function."""

    name: str
    action: int | Sequence[float] | ObsFn
    parameters: tuple[str, ...] = ()
    doc: str = ""


@dataclass(frozen=True)
class _Known:
    features: tuple[Observed, ...]
    actions: tuple[Action, ...]
    idle: str | None = None


KNOWN: dict[str, _Known] = {
    "MountainCar-v0": _Known(
        (Observed("position", 0, doc="The car's position along the valley (the flag is at 0.5)."),
         Observed("velocity", 1, doc="The car's velocity (positive: to the right).")),
        (Action("push_left", 0, doc="Accelerate to the left."), Action("coast", 1, doc="Do not accelerate."),
         Action("push_right", 2, doc="Accelerate to the right.")),
        idle="coast",
    ),
    "MountainCarContinuous-v0": _Known(
        (Observed("position", 0, doc="The car's position along the valley (the flag is at 0.45)."),
         Observed("velocity", 1, doc="The car's velocity (positive: to the right).")),
        (Action("push_left", [-1.0], doc="Full force to the left."), Action("coast", [0.0], doc="No force."),
         Action("push_right", [1.0], doc="Full force to the right.")),
        idle="coast",
    ),
    "CartPole-v1": _Known(
        (Observed("cart_position", 0), Observed("cart_velocity", 1), Observed("pole_angle", 2),
         Observed("pole_velocity", 3)),
        (Action("push_left", 0, doc="Push the cart to the left."),
         Action("push_right", 1, doc="Push the cart to the right.")),
    ),
}
"""Names for the observations and actions of well-known Gymnasium environments, by id."""


class _EnvAction(Behaviour):
    """A basic behaviour that sends one declared action of an env world."""

    spec: Action

    def tick(self, ctx: Context, agents: np.ndarray) -> np.ndarray:
        w = ctx.world
        if not isinstance(w, EnvWorld):
            raise WorldError(f"behaviour {self.name!r} acts on an env world, not on {type(w).__name__}")
        return w.action_rows(self.spec, agents, ctx.args)


def _behaviour(spec: Action) -> type[Behaviour]:
    return type(f"EnvAction_{spec.name}", (_EnvAction,), {
        "name": spec.name, "parameters": tuple(spec.parameters), "doc": spec.doc or f"Send the action {spec.name}.",
        "spec": spec,
    })


def _headless() -> None:
    # Environments draw with pygame (SDL): off-screen, with no display or sound device needed.
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    os.environ.setdefault("SDL_AUDIODRIVER", "dummy")


def _env_kwargs(world: str, copies: int, render: bool, env_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """The keyword arguments each env of a ``world`` is made with, once ``copies`` is checked."""
    if copies < 1:
        raise WorldError(f"a {world} needs at least one copy. Got {copies}.")
    kwargs = dict(env_kwargs)
    if render:
        _headless()
        kwargs["render_mode"] = "rgb_array"
    return kwargs


def _flat_size(space: spaces.Space[Any]) -> int:
    return int(spaces.flatdim(space))


class EnvWorld(World):
    """What a world over environments shares: observations per agent, declared features and actions."""

    def __init__(
        self,
        name: str,
        obs_space: spaces.Space[Any],
        act_space: spaces.Space[Any],
        features: Sequence[Observed] | None,
        actions: Sequence[Action] | None,
        *,
        targets: Sequence[str] = (),
        idle: str | None = None,
        known: _Known | None = None,
    ) -> None:
        self.name = name
        self.obs_space = obs_space
        self.act_space = act_space
        if not isinstance(act_space, spaces.Discrete | spaces.Box):
            raise DefinitionError(f"{name}: actions must be Discrete or Box; this env's are {act_space}")
        self.discrete = isinstance(act_space, spaces.Discrete)
        self.action_size = 1 if self.discrete else _flat_size(act_space)
        self.obs_size = _flat_size(obs_space)
        if features is None:
            features = known.features if known else tuple(Observed(f"obs_{i}", i) for i in range(self.obs_size))
        if actions is None:
            if known:
                actions = known.actions
                idle = idle if idle is not None else known.idle
            elif self.discrete:
                assert isinstance(act_space, spaces.Discrete)
                actions = tuple(Action(f"action_{i}", i) for i in range(int(act_space.n)))
            else:
                raise DefinitionError(
                    f"{name}: its actions are continuous ({act_space}); declare the behaviours, e.g. "
                    f"actions=[Action('push', [1.0]), Action('steer', fn)]"
                )
        self._targets = list(targets)
        self.observed = {f.name: f for f in features}
        self.declared = {a.name: a for a in actions}
        if len(self.observed) != len(features) or len(self.declared) != len(actions):
            raise DefinitionError(f"{name}: feature and behaviour names must be unique")
        for f in features:
            self._check_observed(f)
        for a in actions:
            self._check_action(a)
        if idle is not None and idle not in self.declared:
            raise DefinitionError(f"{name}: the idle behaviour {idle!r} is not one of {list(self.declared)}")
        self.idle = idle
        self.tick = 0

    # ------------------------------------------------------------------ declarations

    def _check_observed(self, f: Observed) -> None:
        src = f.source
        if isinstance(src, int | np.integer):
            if not 0 <= int(src) < self.obs_size:
                raise DefinitionError(f"{self.name}: feature {f.name!r} reads column {src}; observations have {self.obs_size}")
            if f.parameters:
                raise DefinitionError(f"{self.name}: feature {f.name!r} reads one column; it cannot take parameters")
        elif isinstance(src, Mapping):
            if len(f.parameters) != 1:
                raise DefinitionError(f"{self.name}: feature {f.name!r} picks a column by target: give it one parameter")
            for t, i in src.items():
                if t not in self._targets:
                    raise DefinitionError(f"{self.name}: feature {f.name!r} names target {t!r}; targets are {self._targets}")
                if not 0 <= int(i) < self.obs_size:
                    raise DefinitionError(f"{self.name}: feature {f.name!r} reads column {i}; observations have {self.obs_size}")
        elif not callable(src):
            raise DefinitionError(f"{self.name}: feature {f.name!r}: source must be a column, a mapping or a function")

    def _check_action(self, a: Action) -> None:
        act = a.action
        if callable(act):
            return
        if self.discrete:
            assert isinstance(self.act_space, spaces.Discrete)
            if not isinstance(act, int | np.integer) or not 0 <= int(act) - int(self.act_space.start) < int(self.act_space.n):
                raise DefinitionError(f"{self.name}: behaviour {a.name!r}: {act!r} is not one of the env's actions {self.act_space}")
        else:
            v = np.asarray(act, dtype=float).reshape(-1)
            if v.size != self.action_size:
                raise DefinitionError(f"{self.name}: behaviour {a.name!r}: an action has {self.action_size} numbers, got {v.size}")

    def library(self) -> Library:
        """A library of this world's declared features and behaviours, on basics named after the env."""
        lib = Library([_behaviour(a) for a in self.declared.values()],
                      [f.feature() for f in self.observed.values()], basics=self.name)
        return lib

    # ------------------------------------------------------------------ snapshots

    _make: Callable[[], Any]
    """Makes one more env like the world's (a snapshot's envs are made by it)."""
    _seed: int | None = None
    _log: list[np.ndarray]

    def snapshot(self, *, fresh: bool = False) -> World:
        """A copy by replay: envs made alike, reset with the episode's seed and given every action since.

        Environments cannot always be copied (wrappers, native state), but a
        seeded env given the same actions goes through the same states.
        """
        try:
            made = [self._make() for _ in self.envs]
        except Exception as e:  # any env maker's failure is this world's
            raise WorldError(f"{self.name} cannot be snapshotted: making its env again failed: {e}") from e
        out = copy.deepcopy(self, {id(old): new for old, new in zip(self.envs, made, strict=True)})
        log = list(self._log)
        out.reset(self._seed)
        for a in log:
            out.apply(a)
        if fresh:
            out.clear_records()
        return out

    returns: np.ndarray

    def clear_records(self) -> None:
        self.returns[:] = 0.0

    def _logged(self, seed: int | None) -> None:
        self._seed = seed
        self._log = []

    # ------------------------------------------------------------------ reading and acting

    obs: np.ndarray
    envs: list[Any]
    copies: int
    per_copy: int
    copy_of: np.ndarray

    @property
    def episode_over(self) -> np.ndarray:
        """Per copy: its episode is over."""
        raise NotImplementedError

    @property
    def episode_limit(self) -> int | None:
        """The most steps an episode takes by the env's own rule (a Gymnasium spec's ``max_episode_steps``);
        None when the env sets none."""
        return None

    def targets(self) -> list[str]:
        return list(self._targets)

    def feature_names(self) -> list[str]:
        return list(self.observed)

    def feature_parameters(self, feature: str) -> tuple[str, ...]:
        if feature not in self.observed:
            raise WorldError(f"{self.name} has no feature {feature!r}; it has {list(self.observed)}")
        return tuple(self.observed[feature].parameters)

    def compute(self, feature: str, agents: np.ndarray, args: Mapping[str, str]) -> np.ndarray:
        if feature not in self.observed:
            raise WorldError(f"{self.name} has no feature {feature!r}; it has {list(self.observed)}")
        return self.read(self.observed[feature], np.asarray(agents, dtype=np.int64), args)

    def read(self, f: Observed, agents: np.ndarray, args: Mapping[str, str]) -> np.ndarray:
        missing = [p for p in f.parameters if p not in args]
        if missing:
            raise WorldError(f"feature {f.name!r} needs {missing} bound")
        for p in f.parameters:
            self.check_target(args[p])
        rows = self.obs[agents]
        src = f.source
        if isinstance(src, int | np.integer):
            return rows[:, int(src)].astype(float)
        if isinstance(src, Mapping):
            t = args[f.parameters[0]]
            if t not in src:
                raise WorldError(f"feature {f.name!r} has no column for target {t!r}; it has {sorted(src)}")
            return rows[:, int(src[t])].astype(float)
        out = np.asarray(src(rows, args), dtype=float).reshape(-1)
        if out.shape != (len(agents),):
            raise WorldError(f"feature {f.name!r}: its function gave shape {out.shape} for {len(agents)} agents")
        return out

    def action_rows(self, a: Action, agents: np.ndarray, args: Mapping[str, str]) -> np.ndarray:
        act = a.action
        if callable(act):
            out = np.asarray(act(self.obs[agents], args), dtype=float)
            return out.reshape(len(agents), self.action_size)
        v = np.asarray([act] if self.discrete else act, dtype=float).reshape(1, self.action_size)
        return np.repeat(v, len(agents), axis=0)

    def idle_actions(self) -> np.ndarray:
        if self.idle is None:
            if self.discrete:
                assert isinstance(self.act_space, spaces.Discrete)
                return np.full((self.n_agents, 1), float(self.act_space.start))
            return np.zeros((self.n_agents, self.action_size))
        return self.action_rows(self.declared[self.idle], np.arange(self.n_agents), {})

    def env_action(self, row: np.ndarray) -> Any:
        """One agent's row of actions as the env takes it: a clipped integer, or a clipped vector."""
        row = np.nan_to_num(np.asarray(row, dtype=float))
        if self.discrete:
            assert isinstance(self.act_space, spaces.Discrete)
            lo = int(self.act_space.start)
            return np.int64(int(np.clip(np.rint(row[0]), lo, lo + int(self.act_space.n) - 1)))
        assert isinstance(self.act_space, spaces.Box)
        v = row.reshape(self.act_space.shape)
        return np.clip(v, self.act_space.low, self.act_space.high).astype(self.act_space.dtype)

    def _flat(self, obs: Any) -> np.ndarray:
        return np.asarray(spaces.flatten(self.obs_space, obs), dtype=float).reshape(-1)

    def _check_actions(self, actions: np.ndarray) -> np.ndarray:
        actions = np.asarray(actions, dtype=float)
        if actions.shape != (self.n_agents, self.action_size):
            raise WorldError(f"actions must have shape ({self.n_agents}, {self.action_size}); got {actions.shape}")
        return actions

    renders: bool

    def scene(self) -> Scene:
        """The env draws itself (a ``Picture``) when made with ``render=True``; else there is nothing to draw."""
        return Scene(layers=(Picture(),)) if self.renders else Scene()

    def picture(self) -> np.ndarray:
        """The first copy's picture as the env renders it (``rgb_array``)."""
        img = self.envs[0].render()
        if img is None:
            raise WorldError(f"{self.name} renders no picture: make the world with render=True")
        return np.asarray(img, dtype=np.uint8)

    def frame(self) -> np.ndarray:
        """The first copy's picture as the env renders it: ``picture()``."""
        return self.picture()

    def _copy_seeds(self, seed: int | None) -> list[int | None]:
        """One seed a copy, drawn from ``seed`` (None: each env seeds itself)."""
        if seed is None:
            return [None] * self.copies
        return [int(s) for s in np.random.SeedSequence(seed).generate_state(self.copies)]


class GymWorld(EnvWorld):
    """``copies`` Gymnasium environments side by side, one agent each.

    ``env`` is a Gymnasium id (``"MountainCar-v0"``) or a function making
    an env; ``features``/``actions`` declare what the agent reads and does
    (defaults: see the module). ``render=True`` makes the envs with
    ``render_mode="rgb_array"`` so ``frame()`` shows the first copy.
    """

    def __init__(
        self,
        env: str | Callable[..., gymnasium.Env[Any, Any]],
        *,
        features: Sequence[Observed] | None = None,
        actions: Sequence[Action] | None = None,
        copies: int = 1,
        idle: str | None = None,
        targets: Sequence[str] = (),
        render: bool = False,
        name: str | None = None,
        **env_kwargs: Any,
    ) -> None:
        kwargs = _env_kwargs("GymWorld", copies, render, env_kwargs)
        if isinstance(env, str):
            env_id = env
            self._make = lambda: gymnasium.make(env_id, **kwargs)
            try:
                self.envs = [self._make() for _ in range(copies)]
            except gymnasium.error.Error as e:
                raise WorldError(f"gymnasium cannot make {env_id!r}: {e}") from None
            known = KNOWN.get(env_id)
        else:
            env_id = str(name or getattr(env, "__name__", "env"))
            self._make = lambda: env(**kwargs)
            self.envs = [self._make() for _ in range(copies)]
            known = None
        self.copies = copies
        self.n_agents = copies
        self.per_copy = 1
        self.renders = render
        first = self.envs[0]
        super().__init__(name or f"gymnasium:{env_id}", first.observation_space, first.action_space, features, actions,
                         targets=targets, idle=idle, known=known)
        self.returns = np.zeros(copies)
        self.terminated = np.zeros(copies, dtype=bool)
        self.truncated = np.zeros(copies, dtype=bool)
        self.copy_of = np.arange(copies)
        self.reset(0)

    @property
    def episode_over(self) -> np.ndarray:
        """Per copy: its episode has ended (terminated or truncated)."""
        return self.terminated | self.truncated

    @property
    def episode_limit(self) -> int | None:
        spec = self.envs[0].spec
        return None if spec is None or spec.max_episode_steps is None else int(spec.max_episode_steps)

    def reset(self, seed: int | None = None) -> None:
        self._logged(seed)
        seeds = self._copy_seeds(seed)
        rows = []
        for env, s in zip(self.envs, seeds, strict=True):
            obs, _ = env.reset(seed=s)
            rows.append(self._flat(obs))
        self.obs = np.array(rows, dtype=float)
        self.tick = 0
        self.returns[:] = 0.0
        self.terminated[:] = False
        self.truncated[:] = False

    def apply(self, actions: np.ndarray) -> None:
        actions = self._check_actions(actions)
        self._log.append(actions.copy())
        for i, env in enumerate(self.envs):
            if self.terminated[i] or self.truncated[i]:
                continue
            obs, r, term, trunc, _ = env.step(self.env_action(actions[i]))
            self.obs[i] = self._flat(obs)
            self.returns[i] += float(r)
            self.terminated[i] = bool(term)
            self.truncated[i] = bool(trunc)
        self.tick += 1


class ParallelWorld(EnvWorld):
    """``copies`` PettingZoo ``ParallelEnv`` s side by side; agent ``c * m + j`` is agent ``j`` of copy ``c``.

    ``env`` is a module path (``"mpe2.simple_spread_v3"``, whose
    ``parallel_env(**kwargs)`` makes the env) or a function making one.
    Every agent must have the same observation and action spaces. An agent
    that leaves the env (terminated or truncated) stays where it was.
    """

    def __init__(
        self,
        env: str | Callable[..., Any],
        *,
        features: Sequence[Observed] | None = None,
        actions: Sequence[Action] | None = None,
        copies: int = 1,
        idle: str | None = None,
        targets: Sequence[str] = (),
        render: bool = False,
        name: str | None = None,
        **env_kwargs: Any,
    ) -> None:
        kwargs = _env_kwargs("ParallelWorld", copies, render, env_kwargs)
        if isinstance(env, str):
            try:
                module = importlib.import_module(env)
            except ImportError as e:
                raise WorldError(f"cannot import the PettingZoo env module {env!r}: {e}") from None
            maker = getattr(module, "parallel_env", None)
            if maker is None:
                raise WorldError(f"module {env!r} has no parallel_env(): it is not a PettingZoo environment module")
            label = env
        else:
            maker, label = env, str(name or getattr(env, "__name__", "env"))
        self._make = lambda: maker(**kwargs)
        self.envs = [self._make() for _ in range(copies)]
        first = self.envs[0]
        self.agent_names = list(first.possible_agents)
        m = len(self.agent_names)
        obs_space = first.observation_space(self.agent_names[0])
        act_space = first.action_space(self.agent_names[0])
        for a in self.agent_names[1:]:
            if first.observation_space(a) != obs_space or first.action_space(a) != act_space:
                raise DefinitionError(f"{label}: agent {a!r} has other spaces than {self.agent_names[0]!r}; "
                                      f"a ParallelWorld needs one observation and action space for all")
        self.copies = copies
        self.renders = render
        self.per_copy = m
        self.n_agents = copies * m
        self.copy_of = np.repeat(np.arange(copies), m)
        super().__init__(name or f"pettingzoo:{label}", obs_space, act_space, features, actions, targets=targets,
                         idle=idle)
        self.rewards = np.zeros(self.n_agents)
        self.returns = np.zeros(self.n_agents)
        self.left = np.zeros(self.n_agents, dtype=bool)
        self.reset(0)

    @property
    def episode_over(self) -> np.ndarray:
        """Per copy: every agent has left the env."""
        return np.asarray(self.left.reshape(self.copies, self.per_copy).all(axis=1))

    def reset(self, seed: int | None = None) -> None:
        self._logged(seed)
        seeds = self._copy_seeds(seed)
        self.obs = np.zeros((self.n_agents, self.obs_size))
        for c, (env, s) in enumerate(zip(self.envs, seeds, strict=True)):
            obs, _ = env.reset(seed=s)
            for j, a in enumerate(self.agent_names):
                self.obs[c * self.per_copy + j] = self._flat(obs[a])
        self.tick = 0
        self.rewards[:] = 0.0
        self.returns[:] = 0.0
        self.left[:] = False

    def apply(self, actions: np.ndarray) -> None:
        actions = self._check_actions(actions)
        self._log.append(actions.copy())
        self.rewards[:] = 0.0
        for c, env in enumerate(self.envs):
            live = list(env.agents)
            if not live:
                continue
            base = c * self.per_copy
            idx = {a: base + j for j, a in enumerate(self.agent_names)}
            obs, rew, term, trunc, _ = env.step({a: self.env_action(actions[idx[a]]) for a in live})
            for a in live:
                i = idx[a]
                if a in obs:
                    self.obs[i] = self._flat(obs[a])
                self.rewards[i] = float(rew.get(a, 0.0))
                self.returns[i] += self.rewards[i]
                if term.get(a, False) or trunc.get(a, False):
                    self.left[i] = True
        self.tick += 1


@dataclass
class _Spec:
    kind: str
    env: str
    kwargs: dict[str, Any] = field(default_factory=dict)


def parse_env(spec: str) -> _Spec:
    kind, sep, rest = spec.partition(":")
    if not sep or kind not in ("gymnasium", "pettingzoo") or not rest:
        raise WorldError(
            f"an env is named 'gymnasium:ID' (e.g. gymnasium:MountainCar-v0) or 'pettingzoo:MODULE' "
            f"(e.g. pettingzoo:mpe2.simple_spread_v3). Got {spec!r} instead."
        )
    return _Spec(kind, rest)


def make_env_world(spec: str, *, copies: int = 1, render: bool = False) -> EnvWorld:
    """The world of ``gymnasium:ID`` or ``pettingzoo:MODULE`` with its default declarations."""
    s = parse_env(spec)
    if s.kind == "gymnasium":
        return GymWorld(s.env, copies=copies, render=render)
    return ParallelWorld(s.env, copies=copies, render=render)

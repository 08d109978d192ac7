"""hitab scenarios as environments: a Gymnasium ``Env`` for one robot, a PettingZoo ``ParallelEnv`` for many.

An observation is the row of a scenario's features for one agent (by
default the features its flat HFA reads, every parameter bound as there); an
action picks one of a list of behaviours, each bound to its targets (by
default the flat HFA's states: the atomic behaviours the task is made of;
``actions="atomic"`` for the bare ``forward``/``turn_*``/``stop``;
``actions="library"`` adds the curriculum's HFAs, which then run as options:
choosing one again keeps it running, choosing another restarts from its
``start``). The hitab runtime drives the behaviours, so trained HFAs of a
project's library are actions like any other.

The reward is the task's: 1 for each agent that succeeded when its episode
ends (the scenario's task is over, ``terminated``; or its time limit,
``truncated``), 0 otherwise; pass ``reward=`` for another.

AEC: ``pettingzoo.utils.conversions.parallel_to_aec(ScenarioParallelEnv(...))``.

Importing the module registers every one-robot scenario with Gymnasium
(``gymnasium.make("hitab/servo-v1")``). Needs the adapters' extra:
``pip install 'hitab[envs]'``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any, ClassVar

from hitab.adapters.bindings import (
    BoundBehaviour,
    BoundFeature,
    bound_behaviours,
    bound_features,
    need,
)

need("gymnasium")
need("pettingzoo")

import gymnasium  # noqa: E402
import numpy as np  # noqa: E402
from gymnasium import spaces  # noqa: E402
from pettingzoo import ParallelEnv  # noqa: E402

from hitab.errors import DefinitionError  # noqa: E402
from hitab.model.behaviours import FLAG_BEHAVIOURS, RAISING_FLAGS  # noqa: E402
from hitab.model.features import FeatureUse  # noqa: E402
from hitab.model.library import Library  # noqa: E402
from hitab.model.params import Target  # noqa: E402
from hitab.model.runtime import Runtime  # noqa: E402
from hitab.model.world import World  # noqa: E402
from hitab.scenarios import Scenario, scenario_names  # noqa: E402
from hitab.scenarios import scenario as scenario_by_name  # noqa: E402
from hitab.scenarios.base import oracle_library  # noqa: E402

__all__ = [
    "ATOMIC",
    "Reward",
    "ScenarioEnv",
    "ScenarioParallelEnv",
    "default_actions",
    "default_features",
    "gymnasium_id",
    "register_gymnasium",
]

ATOMIC = ("forward", "backward", "turn_left", "turn_right", "stop")
"""The atomic behaviours of a robot, when its library has them (DESIGN.md's vocabulary)."""

Reward = Callable[[World, Runtime, int, bool], float]
"""``reward(world, runtime, agent, ended)``: the reward of one agent at one step."""

def _targets_only(bindings: Mapping[str, Any], env: Mapping[str, str] | None = None) -> dict[str, str] | None:
    """The bindings as targets, a parameter of the HFA taken from ``env``; None if one is left unbound."""
    out: dict[str, str] = {}
    for k, b in bindings.items():
        if isinstance(b, Target):
            out[k] = b.name
        elif env is not None and b.name in env:
            out[k] = env[b.name]
        else:
            return None
    return out


def default_features(scen: Scenario) -> list[FeatureUse]:
    """The features the scenario's flat HFA reads (or, without one, every target-bound feature of its lessons)."""
    lessons = [] if scen.no_monolithic else [scen.monolithic]
    lessons += [les for les in scen.curriculum if les.level == 0]
    out: list[FeatureUse] = []
    for les in lessons:
        for fu in les.hfa.features:
            b = _targets_only(fu.bindings, les.bindings)
            if fu.feature in RAISING_FLAGS or b is None:
                continue
            bound = FeatureUse(fu.feature, b)
            if bound not in out:
                out.append(bound)
        if out and les is not scen.curriculum[-1] and not scen.no_monolithic:
            break  # the flat HFA's features are the whole task's
    return out


def default_actions(scen: Scenario, library: Library, kind: str = "flat") -> list[BoundBehaviour]:
    """The actions of ``kind``: ``flat`` (the flat HFA's states), ``atomic`` or ``library`` (flat + the lessons' HFAs)."""
    if kind not in ("flat", "atomic", "library"):
        raise DefinitionError(f"actions must be 'flat', 'atomic', 'library' or a list of behaviours. Got {kind!r}.")
    atomic = [BoundBehaviour(n) for n in ATOMIC if n in library.basic_behaviours]
    if not atomic:
        atomic = [BoundBehaviour(n) for n, b in library.basic_behaviours.items() if not b.parameters and n != "idle"]
    if kind == "atomic":
        return atomic
    out: list[BoundBehaviour] = []
    if not scen.no_monolithic:
        for s in scen.monolithic.hfa.states:
            b = _targets_only(s.bindings)
            if s.behaviour in FLAG_BEHAVIOURS or b is None:
                continue
            bb = BoundBehaviour(s.behaviour, b)
            if bb not in out:
                out.append(bb)
    if not out:
        out = list(atomic)
    if kind == "library":
        for les in scen.curriculum:
            if les.level == 0 and les.name in library and set(les.hfa.parameters) <= set(les.bindings):
                bb = BoundBehaviour(les.name, dict(les.bindings))
                if bb not in out:
                    out.append(bb)
    return out


class _Core:
    """One scenario world with a hitab runtime that runs each agent's chosen behaviour."""

    def __init__(
        self,
        scen: Scenario | str,
        *,
        actions: str | Sequence[Any],
        features: Sequence[str | FeatureUse] | None,
        library: Library | None,
        max_ticks: int | None,
        reward: Reward | None,
    ) -> None:
        self.scenario = scenario_by_name(scen) if isinstance(scen, str) else scen
        if library is None:
            library = oracle_library(self.scenario) if actions == "library" else self.scenario.library()
        self.library = library
        self.world = self.scenario.make_world(0)
        self.n = self.world.n_agents
        if isinstance(actions, str):
            self.actions = default_actions(self.scenario, library, actions)
        else:
            self.actions = bound_behaviours(library, self.world, actions)
        for a in self.actions:
            library.get(a.behaviour)
        self.features: list[BoundFeature] = bound_features(
            library, self.world, default_features(self.scenario) if features is None else features
        )
        self.max_ticks = int(max_ticks if max_ticks is not None else self.scenario.max_ticks)
        if self.max_ticks < 1:
            raise DefinitionError(f"max_ticks must be at least 1. Got {self.max_ticks}.")
        self.reward_fn = reward
        self.runtime = Runtime(library, self.world, behaviour="idle")
        self.choice = np.full(self.n, -1, dtype=np.int64)
        self.ended = np.zeros(self.n, dtype=bool)

    def observation_space(self) -> spaces.Box:
        lo, hi = zip(*(f.bounds() for f in self.features), strict=True)
        return spaces.Box(np.array(lo, dtype=np.float32), np.array(hi, dtype=np.float32), dtype=np.float32)

    def reset(self, seed: int) -> None:
        self.world = self.scenario.make_world(seed)
        self.runtime = Runtime(self.library, self.world, behaviour="idle", seed=seed)
        self.choice[:] = -1
        self.ended[:] = False

    def observe(self) -> np.ndarray:
        agents = np.arange(self.n)
        X = np.empty((self.n, len(self.features)), dtype=np.float32)
        for j, f in enumerate(self.features):
            X[:, j] = f.read(self.world, agents)
        lo, hi = zip(*(f.bounds() for f in self.features), strict=True)
        return np.clip(np.nan_to_num(X, nan=0.0), np.array(lo, dtype=np.float32), np.array(hi, dtype=np.float32))

    def act(self, choice: np.ndarray) -> tuple[np.ndarray, bool, bool]:
        """Run one tick with agent i doing action ``choice[i]``: (rewards, terminated, truncated)."""
        choice = np.asarray(choice, dtype=np.int64)
        bad = (choice < 0) | (choice >= len(self.actions))
        if bad.any():
            raise DefinitionError(f"an action is an integer in [0, {len(self.actions)}). Got {choice[bad].tolist()}.")
        changed = np.flatnonzero(choice != self.choice)
        for k in np.unique(choice[changed]).tolist():
            who = changed[choice[changed] == k]
            a = self.actions[k]
            self.runtime.assign(who, a.behaviour, a.bindings)
        self.choice[:] = choice
        self.runtime.step()
        terminated = bool(np.asarray(self.scenario.episode_done(self.world)).all())
        truncated = not terminated and self.world.tick >= self.max_ticks
        ended = terminated or truncated
        rewards = np.zeros(self.n)
        for a in range(self.n):
            if self.reward_fn is not None:
                rewards[a] = float(self.reward_fn(self.world, self.runtime, a, ended))
            elif ended:
                rewards[a] = float(bool(self.scenario.success(self.world, self.runtime, a)))
        return rewards, terminated, truncated

    def frame(self) -> np.ndarray:
        from hitab.world.render import draw, snapshot

        scene = self.world.scene()
        if not scene.layers:
            raise DefinitionError(f"the scenario's world {type(self.world).__name__} has no picture to render")
        return np.asarray(draw(snapshot(self.world, self.runtime, scene=scene)).convert("RGB"))


class _OverCore:
    """What the Gymnasium and the PettingZoo face of a scenario share: its core, the names, rendering."""

    _core: _Core
    render_mode: str | None

    def _render_in(self, render_mode: str | None) -> None:
        if render_mode not in (None, "rgb_array"):
            raise DefinitionError(f"render_mode must be None or 'rgb_array'. Got {render_mode!r}.")
        self.render_mode = render_mode

    @property
    def action_names(self) -> list[str]:
        return [a.label for a in self._core.actions]

    @property
    def feature_names(self) -> list[str]:
        return [f.column for f in self._core.features]

    def render(self) -> np.ndarray | None:
        return self._core.frame() if self.render_mode == "rgb_array" else None


class ScenarioEnv(_OverCore, gymnasium.Env[np.ndarray, np.int64]):
    """A one-robot hitab scenario as a Gymnasium environment.

    ``ScenarioEnv("servo")``: observations are the scenario's features
    (``features=["visible(ball)", ...]`` to choose), actions index
    ``env.action_names`` (``actions="flat" | "atomic" | "library"`` or a
    list such as ``["turn_left", "goto(ball)"]``), ``library`` may be a
    project's own (its trained HFAs become actions too).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}  # noqa: RUF012  (Gymnasium's own shape)

    def __init__(
        self,
        scenario: Scenario | str,
        *,
        actions: str | Sequence[Any] = "flat",
        features: Sequence[str | FeatureUse] | None = None,
        library: Library | None = None,
        max_ticks: int | None = None,
        reward: Reward | None = None,
        render_mode: str | None = None,
    ) -> None:
        self._core = _Core(scenario, actions=actions, features=features, library=library, max_ticks=max_ticks,
                           reward=reward)
        if self._core.n != 1:
            raise DefinitionError(
                f"scenario {self._core.scenario.name!r} has {self._core.n} agents; use ScenarioParallelEnv for several"
            )
        self._render_in(render_mode)
        self.observation_space = self._core.observation_space()
        self.action_space = spaces.Discrete(len(self._core.actions))


    @property
    def world(self) -> World:
        return self._core.world

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        self._core.reset(int(self.np_random.integers(2**31 - 1)))
        return self._core.observe()[0], {"tick": 0}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        r, term, trunc = self._core.act(np.array([int(action)]))
        info = {"tick": self._core.world.tick, "behaviour": self._core.actions[int(action)].label}
        return self._core.observe()[0], float(r[0]), term, trunc, info



class ScenarioParallelEnv(_OverCore, ParallelEnv[str, np.ndarray, np.int64]):
    """A hitab scenario's robots as a PettingZoo ``ParallelEnv``: agents ``robot_0`` … ``robot_{n-1}``.

    Same observations, actions and rewards as ``ScenarioEnv``, one per robot;
    every robot's episode ends together when the scenario's task is over or
    at its time limit.
    """

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": ["rgb_array"], "name": "hitab_scenario_v0", "is_parallelizable": True,
    }

    def __init__(
        self,
        scenario: Scenario | str,
        *,
        actions: str | Sequence[Any] = "flat",
        features: Sequence[str | FeatureUse] | None = None,
        library: Library | None = None,
        max_ticks: int | None = None,
        reward: Reward | None = None,
        render_mode: str | None = None,
    ) -> None:
        self._core = _Core(scenario, actions=actions, features=features, library=library, max_ticks=max_ticks,
                           reward=reward)
        self._render_in(render_mode)
        self.possible_agents = [f"robot_{i}" for i in range(self._core.n)]
        self.agents: list[str] = []
        self._obs_space = self._core.observation_space()
        self._act_space = spaces.Discrete(len(self._core.actions))
        self.observation_spaces = dict.fromkeys(self.possible_agents, self._obs_space)
        self.action_spaces = dict.fromkeys(self.possible_agents, self._act_space)
        self._rng = np.random.default_rng()

    def observation_space(self, agent: str) -> spaces.Space[Any]:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space[Any]:
        return self.action_spaces[agent]


    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self._core.reset(int(self._rng.integers(2**31 - 1)))
        self.agents = list(self.possible_agents)
        X = self._core.observe()
        return {a: X[i] for i, a in enumerate(self.agents)}, {a: {} for a in self.agents}

    def step(self, actions: Mapping[str, Any]) -> tuple[dict[str, np.ndarray], dict[str, float], dict[str, bool], dict[str, bool], dict[str, dict[str, Any]]]:
        if not self.agents:
            raise DefinitionError("the episode is over: reset the env first")
        missing = [a for a in self.agents if a not in actions]
        if missing:
            raise DefinitionError(f"step needs an action for every agent; missing {missing}")
        idx = {a: i for i, a in enumerate(self.possible_agents)}
        choice = self._core.choice.copy()
        choice[choice < 0] = 0
        for a, k in actions.items():
            choice[idx[a]] = int(k)
        r, term, trunc = self._core.act(choice)
        X = self._core.observe()
        live = list(self.agents)
        obs = {a: X[idx[a]] for a in live}
        rewards = {a: float(r[idx[a]]) for a in live}
        terms = dict.fromkeys(live, term)
        truncs = dict.fromkeys(live, trunc)
        infos: dict[str, dict[str, Any]] = {a: {"behaviour": self._core.actions[choice[idx[a]]].label} for a in live}
        if term or trunc:
            self.agents = []
        return obs, rewards, terms, truncs, infos


    def close(self) -> None:
        pass


def _make_scenario_env(**kwargs: Any) -> ScenarioEnv:
    return ScenarioEnv(**kwargs)


def gymnasium_id(scen: Scenario) -> str:
    """The id a one-robot scenario has in Gymnasium's registry: ``hitab/servo-v1``."""
    return f"hitab/{scen.name}-v{scen.version}"


def register_gymnasium() -> list[str]:
    """Register every one-robot scenario with Gymnasium (``gymnasium.make("hitab/servo-v1")``); the ids."""
    ids = []
    for name in scenario_names():
        scen = scenario_by_name(name)
        if scen.n_agents != 1:
            continue
        env_id = gymnasium_id(scen)
        if env_id not in gymnasium.registry:
            gymnasium.register(env_id, entry_point=_make_scenario_env, kwargs={"scenario": name},
                               max_episode_steps=None, disable_env_checker=True)
        ids.append(env_id)
    return ids


register_gymnasium()

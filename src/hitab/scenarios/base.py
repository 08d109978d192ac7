"""Scenarios: a task to teach, as a world factory, a library, a curriculum of lessons and a success measure.

A ``Scenario`` makes seeded worlds, names the library of basic behaviours
and features, and lists its ``curriculum``: the ``Lesson`` s, bottom-up, each
one HFA to train (states and features, no transitions) with the scripted
demonstrator's ``policy`` — the next state it would choose, seeing what the
HFA sees. ``monolithic`` is the same task as one flat HFA of basic
behaviours, to compare against.

``oracle_library(scenario)`` puts every lesson's HFA in the library with
the policy itself as its transition function (``PolicyTransition``), so a
curriculum can be checked before any learning: ``evaluate`` runs seeded
episodes and measures the success rate.

A policy written as one ``Rules`` per state (``RulePolicy``) is decided for
a whole batch of agents at once; any other callable is asked agent by agent.

``Scenario`` declares every hook its callers use, each with a default: a
team scenario overrides ``team`` (and the default ``prepare_session`` gives
a teaching session that team), ``evaluate_library`` (how the demo and
``hitab run`` judge the whole task), ``demo_extra`` (more figures for the
demo's report); an environment overrides ``render_world``. ``options``
names the keyword options ``scenario(name, **options)`` may pass it, and
``option_values`` the ones it was made with.
``scenario_api_test`` (``hitab.scenarios.conformance``) checks all of it.
"""

from __future__ import annotations

import inspect
from abc import ABC, abstractmethod
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar, Protocol

import numpy as np

from hitab.errors import DefinitionError
from hitab.model.behaviours import RAISING_FLAGS, Flag
from hitab.model.hfa import HFA, Decide, Rules, TransitionFunction
from hitab.model.library import Library
from hitab.model.runtime import Runtime
from hitab.model.world import World
from hitab.team.hierarchy import Team

__all__ = [
    "Evaluation",
    "Lesson",
    "Policy",
    "PolicyTransition",
    "PolicyView",
    "RulePolicy",
    "Scenario",
    "Teachable",
    "TeamLesson",
    "evaluate",
    "lesson_world",
    "oracle_library",
    "raised_done",
    "run_episodes",
    "takes_copies",
]



@dataclass(frozen=True)
class PolicyView:
    """What the demonstrator sees of one agent when it chooses the next state of one HFA.

    ``features`` are the HFA's own columns as the runtime computes them
    (``Runtime.features(agent, level)``), ``done``/``failed`` included. Inside
    ``PolicyTransition`` (the oracle) the decision is made from the features
    alone: ``world`` is None and ``agent`` and ``tick`` are -1.
    """

    hfa: str
    state: str
    features: Mapping[str, float]
    world: World | None = None
    agent: int = -1
    tick: int = -1


Policy = Callable[[PolicyView], str]


class RulePolicy:
    """A demonstrator's policy written as hand rules, one ``Rules`` per state (a state without stays).

    Calling it on a ``PolicyView`` answers one agent; ``rules`` give the same
    decisions for a batch (``PolicyTransition`` uses them).
    """

    def __init__(self, rules: Mapping[str, Rules]) -> None:
        self.rules = dict(rules)
        self._compiled: dict[tuple[str, tuple[str, ...]], tuple[Decide, list[str]]] = {}

    def __call__(self, view: PolicyView) -> str:
        r = self.rules.get(view.state)
        if r is None:
            return view.state
        cols = tuple(view.features)
        key = (view.state, cols)
        if key not in self._compiled:
            states = sorted(r.targets() | {view.state})
            self._compiled[key] = (r.compile(cols, states, hfa="policy", state=view.state), states)
        decide, states = self._compiled[key]
        X = np.array([[float(view.features[c]) for c in cols]])
        return states[int(decide(X)[0])]

    def targets(self) -> set[str]:
        return set().union(*(r.targets() for r in self.rules.values())) if self.rules else set()

    def columns(self) -> set[str]:
        return set().union(*(r.columns() for r in self.rules.values())) if self.rules else set()

    def describe(self) -> str:
        return "\n".join(f"{s}:\n  " + r.describe().replace("\n", "\n  ") for s, r in self.rules.items())


class PolicyTransition(TransitionFunction):
    """A transition function that asks the demonstrator's policy: the oracle a learner should match.

    A ``RulePolicy`` is compiled to its vectorised rules; any other policy is
    called once per agent with a ``PolicyView`` built from the feature row.
    Saving one is possible only for a ``RulePolicy`` (it is saved as its
    rules); Python policies are code, and library files never hold code.
    """

    kind = "policy"

    def __init__(self, policy: Policy, hfa: str = "") -> None:
        self.policy = policy
        self.hfa = hfa
        self._state: str | None = None

    def for_state(self, state: str) -> PolicyTransition:
        p = PolicyTransition(self.policy, self.hfa)
        p._state = state
        return p

    def compile(self, columns: Sequence[str], states: Sequence[str], *, hfa: str, state: str) -> Decide:
        pol = self.policy
        if isinstance(pol, RulePolicy):
            r = pol.rules.get(state)
            if r is None:
                here = list(states).index(state)
                return lambda X: np.full(len(X), here, dtype=np.int64)
            return r.compile(columns, states, hfa=hfa, state=state)
        index = {s: i for i, s in enumerate(states)}
        cols = list(columns)

        def decide(X: np.ndarray) -> np.ndarray:
            out = np.empty(len(X), dtype=np.int64)
            for i, row in enumerate(X):
                nxt = pol(PolicyView(hfa, state, dict(zip(cols, row.tolist(), strict=True))))
                if nxt not in index:
                    raise DefinitionError(f"the policy chose unknown state {nxt!r}; states are {list(states)}", hfa=hfa, state=state)
                out[i] = index[nxt]
            return out

        return decide

    def to_json(self) -> dict[str, Any]:
        pol = self.policy
        if isinstance(pol, RulePolicy) and self._state is not None:
            r = pol.rules.get(self._state, Rules([]))
            return r.to_json()
        raise DefinitionError("a Python policy cannot be saved in a library; learn transitions from it instead")

    def targets(self) -> set[str]:
        pol = self.policy
        if isinstance(pol, RulePolicy) and self._state is not None and self._state in pol.rules:
            return pol.rules[self._state].targets()
        return set()

    def columns(self) -> set[str]:
        pol = self.policy
        if isinstance(pol, RulePolicy) and self._state is not None and self._state in pol.rules:
            return pol.rules[self._state].columns()
        return set()

    def describe(self) -> str:
        return f"the demonstrator's policy for {self.hfa}"


@dataclass(frozen=True)
class Lesson:
    """One HFA of the curriculum: what to train, and how the demonstrator decides.

    ``hfa`` has its states (bound to library behaviours and to earlier
    lessons' HFAs by name) and features, and no transitions. ``bindings`` are
    targets for its own parameters when it is trained or tested alone;
    ``make_world(seed, copies=1)`` is the lesson's own world (None: the
    scenario's; a factory taking only a seed runs one episode at a time), and
    ``success`` judges one agent at the end of a lesson's episode. ``level``
    is the level of the team it trains (0: the world's agents; 1 and up:
    coordinators, see ``Scenario.team``), on unit ``agent`` of that level.
    """

    hfa: HFA
    policy: Policy
    episode_ticks: int
    bindings: Mapping[str, str] = field(default_factory=dict)
    success: Callable[[World, Runtime, int], bool] | None = None
    make_world: Callable[..., World] | None = None
    level: int = 0
    agent: int = 0

    @property
    def name(self) -> str:
        return self.hfa.name


@dataclass(frozen=True)
class TeamLesson(Lesson):
    """A lesson for the coordinators at ``level`` (default 1) of a team, trained on coordinator ``agent``."""

    level: int = 1


class Teachable(Protocol):
    """What a scenario's hooks use of a teaching session (``hitab.teach.Session`` is one)."""

    agents_runtime: Runtime
    """The runtime of the world's own agents (level 0)."""
    library: Library
    team_factory: Callable[[Any], Any] | None
    """Builds the session's team again over every world it moves to (None: no team)."""

    def attach_team(self, team: Any) -> None: ...


class Scenario(ABC):
    """A task to teach: seeded worlds, a library, a curriculum (bottom-up; last = whole task), success."""

    name: str = ""
    version: int = 1
    description: str = ""
    n_agents: int = 1
    max_ticks: int = 1000
    curriculum: tuple[Lesson, ...] = ()
    monolithic: Lesson
    """The task as one flat HFA of basic behaviours (see ``flat``); with ``no_monolithic``, the task's own lesson."""
    no_monolithic: str = ""
    """Why the task has no flat form to compare with (empty: ``monolithic`` is one)."""
    curricula: tuple[str, ...] = ("basic",)
    """The curricula the scenario can be taught by: ``basic`` (from hand-written behaviours such as ``goto``)
    and, for single-robot tasks, ``atomic`` (from atomic behaviours only; see ``scenarios.atomic``)."""
    curriculum_name: str = "basic"
    options: ClassVar[tuple[str, ...]] = ()
    """The keyword options ``scenario(name, **options)`` may give the scenario (``hierarchy`` for swarm-forage)."""
    draws_itself: ClassVar[bool] = False
    """Whether ``render_world``'s worlds draw their own pictures (an environment's ``rgb_array`` frames,
    ``world.frame()``); otherwise hitab draws the world (``hitab.world.render``)."""

    @abstractmethod
    def make_world(self, seed: int, *, copies: int = 1) -> World:
        """A world with a randomised start drawn from ``seed``; ``copies`` independent episodes side by side."""

    def option_values(self) -> dict[str, str]:
        """The value of each of its ``options`` this scenario was made with, as text (``{"hierarchy": "L4"}``).

        ``scenario(self.name, self.curriculum_name, **self.option_values())`` makes the same scenario again; a
        project remembers them, so ``hitab serve`` and ``hitab run`` open it as it was made. The default reads
        each option as the attribute of the same name.
        """
        return {name: str(getattr(self, name)) for name in self.options}

    def render_world(self, seed: int, *, copies: int = 1) -> World:
        """A world to watch: like ``make_world``, and drawing itself when ``draws_itself`` (default: ``make_world``)."""
        return self.make_world(seed, copies=copies)

    def library(self) -> Library:
        """The basic behaviours and features the curriculum is built from."""
        from hitab.model.library import basics

        return basics("arena")

    def team(self, agents: Runtime) -> Team | None:
        """The team over ``agents`` (a runtime of one of this scenario's worlds); None: the agents act alone.

        A scenario whose lessons train coordinators (``Lesson.level`` > 0) builds the team they run in.
        """
        return None

    def prepare_session(self, session: Teachable) -> None:
        """Set up a new teaching session: by default, give it the scenario's team over every world it moves to."""
        first = self.team(session.agents_runtime)
        if first is None:
            return
        session.team_factory = lambda s: self.team(s.agents_runtime)
        session.attach_team(first)

    def evaluate_library(
        self, library: Library, *, episodes: int = 100, first_seed: int = 0,
        progress: Callable[[int], None] | None = None,
    ) -> Evaluation:
        """How well ``library`` does the whole task on ``episodes`` fresh episodes (the demo's and ``hitab run``'s measure).

        The default runs the task's lesson with ``evaluate``; a team scenario runs its whole team instead.
        """
        return evaluate(self, library, episodes=episodes, first_seed=first_seed, progress=progress)

    def demo_extra(self, session: Teachable, *, seed: int = 0, episodes: int = 100) -> dict[str, Any]:
        """More figures for ``hitab demo``'s report, measured on the taught ``session`` (default: none)."""
        return {}

    @abstractmethod
    def success(self, world: World, runtime: Runtime, agent: int = 0) -> bool:
        """Whether ``agent`` accomplished the whole task, judged at the end of an episode."""

    def episode_done(self, world: World) -> np.ndarray:
        """Per copy of ``world`` (see ``Arena.copies``): whether that episode's task is over.

        The default says so for every copy at once, when ``step_done`` does.
        """
        return np.full(int(getattr(world, "copies", 1)), self.step_done(world), dtype=bool)

    def step_done(self, world: World) -> bool:
        """Whether the episode may end early (the task is over for every agent)."""
        return False

    def _take_curriculum(self, curriculum: str) -> None:
        """Check that the scenario can be taught by ``curriculum`` and remember it (the subclass builds its lessons)."""
        if curriculum not in self.curricula:
            raise DefinitionError(f"scenario {self.name!r} has no curriculum {curriculum!r}; it has {list(self.curricula)}")
        self.curriculum_name = curriculum

    @property
    def task(self) -> Lesson:
        """The lesson of the whole task: the last of the curriculum."""
        return self.curriculum[-1]

    def lesson(self, name: str) -> Lesson:
        for les in (*self.curriculum, self.monolithic):
            if les.name == name:
                return les
        raise DefinitionError(
            f"scenario {self.name!r} has no lesson {name!r}; it has {[x.name for x in self.curriculum]} "
            f"and the monolithic {self.monolithic.name!r}"
        )

    def __repr__(self) -> str:
        return f"<scenario {self.name} v{self.version}: {' -> '.join(x.name for x in self.curriculum)}>"


def raised_done(world: World, runtime: Runtime, agent: int) -> bool:
    """A lesson's success when its HFA's job is to finish: it raised ``done``."""
    return bool(runtime.root_raised[agent] == Flag.DONE)


def with_policy(lesson: Lesson) -> HFA:
    """The lesson's HFA with the policy as the transition function of every non-flag state."""
    h = lesson.hfa
    base = PolicyTransition(lesson.policy, h.name)
    return h.with_transitions({s.name: base.for_state(s.name) for s in h.states if s.behaviour not in RAISING_FLAGS})


def oracle_library(scenario: Scenario, *, monolithic: bool = True) -> Library:
    """The scenario's library with every curriculum HFA (and the monolithic one) run by its policy."""
    lib = scenario.library()
    for les in scenario.curriculum:
        lib.add(with_policy(les))
    if monolithic:
        lib.add(with_policy(scenario.monolithic))
    return lib


@dataclass(frozen=True)
class Evaluation:
    """Seeded episodes of one behaviour: which succeeded, and after how many ticks each ended.

    Episodes run side by side as copies of one world: episode ``i`` is copy
    ``copies[i]`` of the world made from seed ``seeds[i]`` (a world that
    cannot hold copies runs one episode per seed, all copies 0).
    """

    behaviour: str
    seeds: tuple[int, ...]
    successes: tuple[bool, ...]
    ticks: tuple[int, ...]
    copies: tuple[int, ...] = ()

    @property
    def rate(self) -> float:
        return float(np.mean(self.successes)) if self.successes else 0.0

    @property
    def failed_seeds(self) -> tuple[int, ...]:
        return tuple(s for s, ok in zip(self.seeds, self.successes, strict=True) if not ok)

    @property
    def failed(self) -> tuple[tuple[int, int], ...]:
        """(seed, copy) of every failed episode."""
        cps = self.copies or (0,) * len(self.seeds)
        return tuple((s, c) for s, c, ok in zip(self.seeds, cps, self.successes, strict=True) if not ok)

    def __str__(self) -> str:
        return f"{self.behaviour}: {sum(self.successes)}/{len(self.successes)} = {self.rate:.2f}"


def takes_copies(make: Callable[..., World]) -> bool:
    """Whether a world factory accepts ``copies=`` (many episodes in one world)."""
    try:
        sig = inspect.signature(make)
    except (TypeError, ValueError):
        return False
    return "copies" in sig.parameters or any(p.kind is p.VAR_KEYWORD for p in sig.parameters.values())


def lesson_world(scenario: Scenario, lesson: Lesson, seed: int, *, copies: int = 1) -> World:
    """The world a lesson's episode runs in (its own, or the scenario's), with ``copies`` episodes if it can."""
    whole = lesson is scenario.task or lesson is scenario.monolithic
    make = scenario.make_world if whole or lesson.make_world is None else lesson.make_world
    if copies == 1:
        return make(seed)
    if not takes_copies(make):
        raise DefinitionError(f"the world of lesson {lesson.name!r} cannot hold copies", hfa=lesson.name)
    return make(seed, copies=copies)


def evaluate(
    scenario: Scenario,
    library: Library | None = None,
    *,
    lesson: str | None = None,
    episodes: int = 100,
    first_seed: int = 0,
    batch: int = 100,
    progress: Callable[[int], None] | None = None,
) -> Evaluation:
    """Run ``episodes`` seeded episodes of a lesson (default: the whole task) and judge each.

    ``library`` defaults to ``oracle_library(scenario)``. A lesson of the
    curriculum is judged by its own ``success`` at the end of
    ``episode_ticks`` in its own world; the whole task (and the monolithic
    lesson) by the scenario's ``success`` over ``max_ticks``, each episode
    judged as soon as its copy is over (``Scenario.episode_done``).

    Episodes run ``batch`` at a time as copies of one world, vectorised: the
    ``b``-th batch is the world of seed ``first_seed + b``. ``progress`` is
    called with the number of episodes judged so far after each batch.
    """
    if episodes < 1:
        raise DefinitionError(f"evaluate needs at least one episode. Got episodes={episodes}.")
    if batch < 1:
        raise DefinitionError(f"evaluate's batch must be positive. Got batch={batch}.")
    lib = library if library is not None else oracle_library(scenario)
    les = scenario.task if lesson is None else scenario.lesson(lesson)
    whole = les is scenario.task or les is scenario.monolithic
    make = scenario.make_world if whole or les.make_world is None else les.make_world
    size = batch if takes_copies(make) else 1
    judge = scenario.success if whole or les.success is None else les.success
    ticks_max = scenario.max_ticks if whole else les.episode_ticks

    def run(seed: int, n: int) -> tuple[list[bool], list[int]]:
        world = lesson_world(scenario, les, seed, copies=n)
        return _run_batch(scenario, les.name, dict(les.bindings), judge, ticks_max, whole, lib, world, seed, n)

    return _in_batches(les.name, episodes, size, first_seed, progress, run)


def run_episodes(
    scenario: Scenario,
    library: Library,
    behaviour: str,
    *,
    bindings: Mapping[str, str] | None = None,
    episodes: int = 100,
    first_seed: int = 0,
    ticks: int | None = None,
    batch: int = 100,
    progress: Callable[[int], None] | None = None,
) -> Evaluation:
    """Run any ``behaviour`` of ``library`` on the scenario's whole task and judge it by the scenario's success.

    Like ``evaluate`` for the task, but the behaviour and its ``bindings`` are
    given (a saved HFA, say), as is the time limit (``ticks``, default the
    scenario's ``max_ticks``).
    """
    if episodes < 1 or batch < 1:
        raise DefinitionError(f"episodes and batch must be positive. Got episodes={episodes}, batch={batch}.")
    size = batch if takes_copies(scenario.make_world) else 1
    limit = scenario.max_ticks if ticks is None else int(ticks)
    if limit < 1:
        raise DefinitionError(f"episodes need at least one tick. Got ticks={ticks}.")

    def run(seed: int, n: int) -> tuple[list[bool], list[int]]:
        world = scenario.make_world(seed, copies=n) if n > 1 else scenario.make_world(seed)
        return _run_batch(scenario, behaviour, dict(bindings or {}), scenario.success, limit, True, library,
                          world, seed, n)

    return _in_batches(behaviour, episodes, size, first_seed, progress, run)


def _in_batches(
    behaviour: str,
    episodes: int,
    size: int,
    first_seed: int,
    progress: Callable[[int], None] | None,
    run: Callable[[int, int], tuple[list[bool], list[int]]],
) -> Evaluation:
    """``episodes`` judged ``size`` at a time by ``run(seed, n)``: the ``b``-th batch is ``n`` copies from seed
    ``first_seed + b``; ``progress`` hears how many were judged after each batch."""
    seeds: list[int] = []
    copies: list[int] = []
    ok: list[bool] = []
    used: list[int] = []
    left, b = episodes, 0
    while left > 0:
        n = min(size, left)
        seed = first_seed + b
        s, t = run(seed, n)
        seeds += [seed] * n
        copies += list(range(n))
        ok += s
        used += t
        left -= n
        b += 1
        if progress is not None:
            progress(len(ok))
    return Evaluation(behaviour, tuple(seeds), tuple(ok), tuple(used), tuple(copies))


def _run_batch(
    scenario: Scenario,
    behaviour: str,
    bindings: dict[str, str],
    judge: Callable[[World, Runtime, int], bool],
    ticks_max: int,
    whole: bool,
    lib: Library,
    world: World,
    seed: int,
    n: int,
) -> tuple[list[bool], list[int]]:
    """Run ``n`` episodes held as copies of ``world``; each copy's success and length.

    ``whole``: the episodes are of the whole task, so each copy is judged as
    soon as the scenario says it is over; otherwise all are judged at the end.
    """
    per = world.n_agents // n
    if per * n != world.n_agents:
        raise DefinitionError(f"{n} episodes in one world need a multiple of {n} agents; the world has {world.n_agents}")
    rt = Runtime(lib, world, behaviour=behaviour, bindings=bindings, seed=seed)
    result: list[bool | None] = [None] * n
    ended = np.full(n, ticks_max, dtype=np.int64)
    open_ = np.ones(n, dtype=bool)

    def settle(cs: np.ndarray) -> None:
        for c in cs.tolist():
            result[c] = all(bool(judge(world, rt, a)) for a in range(c * per, (c + 1) * per))

    t = 0
    while t < ticks_max:
        rt.step()
        t += 1
        if whole:
            done = np.asarray(scenario.episode_done(world), dtype=bool).reshape(-1)
            if done.size == 1 and n > 1:
                done = np.repeat(done, n)
            fresh = np.flatnonzero(done & open_)
            if fresh.size:
                # The episode of this copy is over: judge it now, as if it had been stopped here.
                settle(fresh)
                ended[fresh] = t
                open_[fresh] = False
                if not open_.any():
                    break
    settle(np.flatnonzero(open_))
    return [bool(r) for r in result], ended.tolist()

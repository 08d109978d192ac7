"""``scenario_api_test``: the contract every scenario honours, as one function.

::

    >>> from hitab.scenarios import scenario_api_test
    >>> scenario_api_test("patrol")   # raises AssertionError naming the scenario and what fails

Like ``world_api_test`` for worlds and ``classifier_api_test`` for
classifiers: a registered name (``gymnasium:ID`` and ``pettingzoo:MODULE``
included) or a factory goes in, and every check is one a caller relies on:

* what it declares: a name (the one it is registered under), a version, a
  description, its agents and time limit, its curricula and options;
* its library: a fresh one on every call, rebuilt by ``basics(name)`` from
  the basics name it carries (a project reopens on that name);
* its curriculum, bottom-up: lessons with unique names, HFAs without
  transitions that JSON can hold, every state bound to a library behaviour
  or an earlier lesson's HFA, every parameter bound to a target of the
  lesson's world; the task is the last lesson, and the flat ``monolithic``
  (unless ``no_monolithic`` says why there is none) is built from basic
  behaviours only;
* its worlds: seeded (another seed, another start), deterministic (one
  seed, one trajectory under the oracle), the scenario's agents per copy,
  copies side by side when the world holds them, ``episode_done`` one flag
  per copy, ``render_world`` the same world to watch;
* each lesson run for a few ticks with the oracle (``oracle_library``), in
  its own world and at its own level of the team: the policy answers one
  of the lesson's states from what the demonstrator sees, and success
  answers a bool;
* its hooks: ``prepare_session`` gives a session the scenario's team (one
  with a level for every coordinator lesson), and ``evaluate_library`` on
  the oracle library returns an ``Evaluation`` of the episodes asked for.

The runs are kept short (``ticks`` per lesson, time limits cut to ``ticks``
for the evaluation), so the check takes seconds, not the scenario's
episodes; whether the oracle actually succeeds is each scenario's own test.
"""

from __future__ import annotations

import itertools
import json
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from hitab.errors import HitabError
from hitab.model.behaviours import FLAG_BEHAVIOURS
from hitab.model.jsonfmt import hfa_to_json
from hitab.model.library import Library, basics
from hitab.model.params import Target
from hitab.model.runtime import Runtime
from hitab.model.world import World
from hitab.scenarios.base import (
    Evaluation,
    Lesson,
    PolicyView,
    Scenario,
    lesson_world,
    oracle_library,
    takes_copies,
)

__all__ = ["scenario_api_test"]

_PROBED = 4
"""Agents (or coordinators) of a world whose every tick is checked: the first few are enough."""


def scenario_api_test(scenario: str | Callable[[], Scenario], *, seed: int = 0, ticks: int = 12) -> None:
    """Check that a scenario honours the ``Scenario`` contract; AssertionError names the scenario and what fails.

    ``scenario`` is a registered name or a factory of fresh instances. Each
    lesson runs ``ticks`` ticks (fewer if its episodes are shorter).
    """
    if isinstance(scenario, str):
        from hitab.scenarios.registry import scenario as by_name

        name = scenario

        def make() -> Scenario:
            return by_name(name)
    else:
        make, name = scenario, ""
    sc = make()
    label = f"scenario {name or getattr(sc, 'name', '') or type(sc).__name__!r}"

    def check(ok: object, what: str) -> None:
        if not ok:
            raise AssertionError(f"{label}: {what}")

    check(isinstance(sc, Scenario), f"the factory must give a Scenario, got {type(sc).__name__}")
    _declarations(sc, name, check)
    lib = _library(sc, check)
    _curriculum(sc, lib, seed, check)
    _worlds(sc, seed, check)
    for les in _lessons(sc):
        first = _run(sc, les, seed, ticks, check)
        check(first == _run(sc, les, seed, ticks, check),
              f"lesson {les.name!r}: one seed, two different runs (states or features differ tick by tick)")
    _hooks(sc, seed, check)
    _evaluation(make(), seed, ticks, check)


# ----------------------------------------------------------------------------- what it declares


def _declarations(sc: Scenario, name: str, check: Callable[[object, str], None]) -> None:
    check(isinstance(sc.name, str) and sc.name, "name must be a non-empty string")
    if name:
        check(sc.name == name, f"registered as {name!r}, it calls itself {sc.name!r}")
    check(isinstance(sc.version, int) and sc.version >= 1, f"version must be an int >= 1, got {sc.version!r}")
    check(isinstance(sc.description, str) and sc.description.strip(), "description must say what the task is")
    check(isinstance(sc.n_agents, int) and sc.n_agents >= 1, f"n_agents must be an int >= 1, got {sc.n_agents!r}")
    check(isinstance(sc.max_ticks, int) and sc.max_ticks >= 1, f"max_ticks must be an int >= 1, got {sc.max_ticks!r}")
    check("basic" in sc.curricula, f"every scenario has the 'basic' curriculum; it has {list(sc.curricula)}")
    check(sc.curriculum_name in sc.curricula,
          f"taught by curriculum {sc.curriculum_name!r}, which is not one of its curricula {list(sc.curricula)}")
    check(isinstance(sc.options, tuple) and all(isinstance(o, str) and o.isidentifier() for o in sc.options),
          f"options must be a tuple of keyword names, got {sc.options!r}")
    values = sc.option_values()
    check(isinstance(values, dict) and set(values) == set(sc.options)
          and all(isinstance(v, str) for v in values.values()),
          f"option_values() must give each of its options {list(sc.options)} as text, got {values!r}")
    if name:
        from hitab.scenarios.registry import scenario as by_name

        again = by_name(name, sc.curriculum_name, **values)
        check(again.option_values() == values and repr(again) == repr(sc),
              f"scenario({name!r}, {sc.curriculum_name!r}, **option_values()) must make the same scenario again")
    check(isinstance(sc.no_monolithic, str), "no_monolithic must be a string (empty: there is a flat form)")
    check(isinstance(sc.draws_itself, bool), "draws_itself must be a bool")


def _library(sc: Scenario, check: Callable[[object, str], None]) -> Library:
    a, b = sc.library(), sc.library()
    check(isinstance(a, Library), f"library() must return a Library, got {type(a).__name__}")
    check(a is not b, "library() must give a fresh library on every call (callers add their HFAs to it)")
    name = a.basics
    check(isinstance(name, str) and name, "its library must carry the name of its basics (Library.basics)")
    assert isinstance(name, str)
    try:
        again = basics(name)
    except HitabError as e:
        raise AssertionError(f"scenario {sc.name!r}: basics({name!r}) cannot rebuild its library: {e}") from None
    check(sorted(again.basic_behaviours) == sorted(a.basic_behaviours) and sorted(again.features) == sorted(a.features),
          f"basics({a.basics!r}) gives other behaviours or features than library(): a project saved on it "
          "would reopen on another library")
    return a


# ----------------------------------------------------------------------------- the curriculum


def _lessons(sc: Scenario) -> list[Lesson]:
    """The curriculum, then the monolithic lesson if it is another."""
    out = list(sc.curriculum)
    mono = getattr(sc, "monolithic", None)
    if out and not sc.no_monolithic and isinstance(mono, Lesson) and all(mono is not les for les in out):
        out.append(mono)
    return out


def _curriculum(sc: Scenario, lib: Library, seed: int, check: Callable[[object, str], None]) -> None:
    check(isinstance(sc.curriculum, tuple) and all(isinstance(x, Lesson) for x in sc.curriculum),
          "curriculum must be a tuple of Lessons")
    if not sc.curriculum:
        return  # an environment hitab has no lessons for: the person teaches it from scratch
    names = [les.name for les in sc.curriculum]
    check(len(set(names)) == len(names), f"lessons must have distinct names, got {names}")
    mono = getattr(sc, "monolithic", None)
    check(isinstance(mono, Lesson), "a scenario with lessons has a monolithic lesson (the task itself when there "
          "is no flat form, with no_monolithic saying why)")
    assert isinstance(mono, Lesson)
    if sc.no_monolithic:
        check(sc.no_monolithic.strip(), "no_monolithic must say why there is no flat form")
    for les in sc.curriculum:
        _lesson_shape(sc, les, check)
        try:
            lib.add(les.hfa)
        except HitabError as e:
            raise AssertionError(f"scenario {sc.name!r}: lesson {les.name!r} must build only on the library and the "
                                 f"lessons before it: {e}") from None
        check(sc.lesson(les.name) is les, f"lesson({les.name!r}) must find that lesson")
        _bound_targets(sc, les, seed, check)
    check(sc.task is sc.curriculum[-1], "the task is the curriculum's last lesson")
    if not sc.no_monolithic:
        _lesson_shape(sc, mono, check)
        check(mono.level == 0, f"the monolithic lesson {mono.name!r} trains the agents (level 0), got {mono.level}")
        flat = sc.library()
        nested = sorted({b for st in mono.hfa.states for b, _ in st.uses()} - set(FLAG_BEHAVIOURS)
                        - set(flat.basic_behaviours))
        check(not nested, f"the monolithic lesson {mono.name!r} must run basic behaviours only, it runs {nested}")
        try:
            flat.add(mono.hfa)
        except HitabError as e:
            raise AssertionError(f"scenario {sc.name!r}: the monolithic lesson {mono.name!r} does not fit the "
                                 f"library: {e}") from None
        check(sc.lesson(mono.name) is mono, f"lesson({mono.name!r}) must find the monolithic lesson")


def _lesson_shape(sc: Scenario, les: Lesson, check: Callable[[object, str], None]) -> None:
    what = f"lesson {les.name!r}"
    check(not les.hfa.transitions, f"{what}: a lesson's HFA has states and features, no transitions (they are taught)")
    check(callable(les.policy), f"{what}: the policy must be callable")
    check(isinstance(les.episode_ticks, int) and les.episode_ticks >= 1, f"{what}: episode_ticks must be an int >= 1")
    check(isinstance(les.level, int) and les.level >= 0, f"{what}: level must be an int >= 0, got {les.level!r}")
    check(isinstance(les.agent, int) and les.agent >= 0, f"{what}: agent must be an int >= 0, got {les.agent!r}")
    check(les.success is None or callable(les.success), f"{what}: success must be callable (or None)")
    check(les.make_world is None or callable(les.make_world), f"{what}: make_world must be callable (or None)")
    params, bound = set(les.hfa.parameters), set(les.bindings)
    check(bound <= params, f"{what}: binds {sorted(bound - params)}, which are not parameters of its HFA")
    check(params <= bound, f"{what}: trained alone, every parameter needs a target; {sorted(params - bound)} has none")
    try:
        json.dumps(hfa_to_json(les.hfa), allow_nan=False)
    except (HitabError, TypeError, ValueError) as e:
        raise AssertionError(f"scenario {sc.name!r}: {what}: its HFA cannot be saved as JSON: {e}") from None


def _bound_targets(sc: Scenario, les: Lesson, seed: int, check: Callable[[object, str], None]) -> None:
    if not les.bindings:
        return
    targets = set(lesson_world(sc, les, seed).targets())
    for p, t in les.bindings.items():
        Target(t)
        check(t in targets, f"lesson {les.name!r} binds {p} to {t!r}, which its world does not have "
              f"(it has {sorted(targets)})")


# ----------------------------------------------------------------------------- worlds


def _start(world: World) -> list[float]:
    """A fingerprint of a world's start: every feature it computes for its first agents, bound to its targets."""
    agents = np.arange(min(world.n_agents, _PROBED))
    targets = list(world.targets())
    out: list[float] = []
    for f in world.feature_names():
        for combo in itertools.islice(itertools.product(targets, repeat=len(world.feature_parameters(f))), 10):
            args = dict(zip(world.feature_parameters(f), combo, strict=True))
            out += np.nan_to_num(np.asarray(world.compute(f, agents, args), dtype=float), nan=-1e9).tolist()
    return out


def _worlds(sc: Scenario, seed: int, check: Callable[[object, str], None]) -> None:
    w = sc.make_world(seed)
    check(isinstance(w, World), f"make_world must return a World, got {type(w).__name__}")
    check(w.n_agents == sc.n_agents, f"make_world({seed}) has {w.n_agents} agents; the scenario says n_agents="
          f"{sc.n_agents} per episode")
    done = np.asarray(sc.episode_done(w))
    check(done.dtype == bool and done.shape == (1,), f"episode_done must give one bool per copy, got {done!r}")
    check(isinstance(sc.step_done(w), bool | np.bool_), "step_done must give a bool")
    starts = [_start(sc.make_world(s)) for s in (seed, seed + 1, seed + 2)]
    check(_start(sc.make_world(seed)) == starts[0], f"make_world({seed}) twice: two different starts")
    check(any(x != starts[0] for x in starts[1:]),
          f"make_world gives one start for seeds {seed}..{seed + 2}: the start must be drawn from the seed")
    if takes_copies(sc.make_world):
        try:
            two = sc.make_world(seed, copies=2)
        except HitabError:
            two = None  # a world that holds one episode: its episodes run one world each
        if two is not None:
            check(two.n_agents == 2 * sc.n_agents, f"make_world(seed, copies=2) has {two.n_agents} agents, "
                  f"expected 2 x n_agents = {2 * sc.n_agents}")
            d2 = np.asarray(sc.episode_done(two))
            check(d2.dtype == bool and d2.shape == (2,), f"episode_done of two copies must give two bools, got {d2!r}")
    shown = sc.render_world(seed)
    check(isinstance(shown, World) and shown.n_agents == w.n_agents,
          "render_world must give the same world as make_world, to watch")


# ----------------------------------------------------------------------------- lessons run by the oracle


def _run(sc: Scenario, les: Lesson, seed: int, ticks: int, check: Callable[[object, str], None]) -> list[Any]:
    """Teach ``les`` for a few ticks as the demonstrator does; what was seen and chosen, tick by tick.

    The lessons before it run by their policies (the oracle); the lesson's own HFA has no transitions, and
    at every tick its policy is asked what it wants from what the demonstrator sees (the world included),
    and the agent is moved there, as a key press would.
    """
    what = f"lesson {les.name!r}"
    lib = oracle_library(sc, monolithic=False)
    lib.add(les.hfa)
    world = lesson_world(sc, les, seed)
    agents = Runtime(lib, world, behaviour=les.name if les.level == 0 else "idle",
                     bindings=dict(les.bindings) if les.level == 0 else None, seed=seed)
    rt = agents
    step: Callable[[int], None] = agents.step
    units: Sequence[int] = range(min(world.n_agents, _PROBED))
    if les.level > 0:
        team = sc.team(agents)
        check(team is not None and team.levels > les.level,
              f"{what} trains level {les.level} of a team: team() must build one with that level")
        assert team is not None
        team.assign(les.level, np.arange(team.size(les.level)), les.name, dict(les.bindings) or None)
        rt, step = team.layer(les.level), team.step
        units = range(min(team.size(les.level), _PROBED))
    states = set(les.hfa.state_names)
    seen: list[Any] = []
    for _ in range(min(ticks, les.episode_ticks)):
        for u in units:
            state = rt.state_of(u)
            feats = rt.features(u)
            want = les.policy(PolicyView(les.name, str(state), feats, rt.world, u, rt.tick))
            check(want in states, f"{what}: the policy chose {want!r} in state {state!r}; the states are "
                  f"{sorted(states)}")
            if want != state:
                rt.switch([u], str(want))
            seen.append((rt.tick, u, state, want, json.dumps(feats, sort_keys=True)))
        step(1)
    whole = les is sc.task or les is getattr(sc, "monolithic", None)
    judge = sc.success if whole or les.success is None else les.success
    for a in (units if les.level == 0 else [les.agent]):
        ok = judge(world, agents, a)
        check(isinstance(ok, bool | np.bool_), f"{what}: success must answer a bool, got {ok!r}")
        seen.append(("success", a, bool(ok)))
    return seen


# ----------------------------------------------------------------------------- hooks


class _Host:
    """The smallest teaching session a scenario's ``prepare_session`` may be given (``Teachable``)."""

    def __init__(self, sc: Scenario, seed: int) -> None:
        self.library = sc.library()
        self.agents_runtime = Runtime(self.library, sc.make_world(seed), seed=seed)
        self.team_factory: Callable[[Any], Any] | None = None
        self.teams: list[Any] = []

    def attach_team(self, team: Any) -> None:
        self.teams.append(team)


def _hooks(sc: Scenario, seed: int, check: Callable[[object, str], None]) -> None:
    host = _Host(sc, seed)
    sc.prepare_session(host)
    coordinated = [les.name for les in sc.curriculum if les.level > 0]
    if coordinated:
        check(host.teams, f"lessons {coordinated} train coordinators: prepare_session must give the session a team")
    for team in host.teams:
        check(team.layer(0) is host.agents_runtime, "prepare_session's team must be built on the session's runtime")
    if host.teams:
        check(callable(host.team_factory), "prepare_session must leave a team_factory to rebuild the team in new worlds")


def _evaluation(sc: Scenario, seed: int, ticks: int, check: Callable[[object, str], None]) -> None:
    if not sc.curriculum:
        return
    sc.max_ticks = min(sc.max_ticks, ticks)  # a fresh instance: its episodes cut short for the check
    ev = sc.evaluate_library(oracle_library(sc, monolithic=False), episodes=2, first_seed=seed)
    what = "evaluate_library with the oracle library"
    check(isinstance(ev, Evaluation), f"{what} must return an Evaluation, got {type(ev).__name__}")
    check(len(ev.successes) == 2 and len(ev.seeds) == 2 and len(ev.ticks) == 2,
          f"{what}: two episodes asked, {len(ev.successes)} judged")
    check(all(isinstance(x, bool) for x in ev.successes), f"{what}: successes must be bools, got {ev.successes}")
    check(all(0 <= t <= sc.max_ticks for t in ev.ticks),
          f"{what}: episodes ran {list(ev.ticks)} ticks, more than max_ticks={sc.max_ticks}")

"""Traces of learned runs, kept as digests: every state of every agent at every level, every tick.

A ``Trace`` folds into one SHA-256 what a runtime holds after each tick (each
agent's node and state at each level, the flags raised, the held agents, the
actions) and every event it sent, in order. The runs are the scenarios' whole
tasks and lessons with the learned libraries under ``data/traces/`` (taught by
``hitab demo`` and exported), their oracles, a runtime driven as a teaching
session drives it (held, switched, watched, peeked), and the learned L4 swarm
under its coordinators. ``data/traces/digests.json`` holds the digests the
runtime made when they were recorded; ``make_traces.py`` records them again
(only when a change of what the runtime computes is intended).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from hitab.model.library import Library
from hitab.model.runtime import Event, Runtime
from hitab.scenarios import scenario as get_scenario
from hitab.scenarios.base import Scenario, lesson_world, oracle_library, takes_copies

DATA = Path(__file__).parent / "data" / "traces"
DIGESTS = DATA / "digests.json"


class Trace:
    """A running SHA-256 of runtimes' states, actions and events."""

    def __init__(self) -> None:
        self.h = hashlib.sha256()
        self.ticks = 0

    def listen(self, rt: Runtime, tag: str) -> None:
        def hear(e: Event) -> None:
            self.h.update(f"{tag}{e!r}".encode())

        rt.subscribe(hear)

    def take(self, rt: Runtime) -> None:
        """Fold in everything ``rt`` holds about its agents now."""
        nodes = rt.nodes
        # Node ids are named by what they run (name and bound targets), so the digest reads what runs, not ids.
        names = [f"{n.name}{getattr(n, 'env', ())!r}" for n in nodes]
        rank = {s: i for i, s in enumerate(sorted(set(names)))}
        code = np.array([rank[s] for s in names] + [-1], dtype=np.int64)
        self.h.update(np.int64(rt.tick).tobytes())
        self.h.update(code[rt.node].tobytes())
        self.h.update(np.where(rt.node >= 0, rt.state, -1).astype(np.int64).tobytes())
        self.h.update(rt.raised.astype(np.int64).tobytes())
        self.h.update(rt.root_raised.astype(np.int64).tobytes())
        self.h.update(rt.held.tobytes())
        self.h.update(np.asarray(rt.last_actions, dtype=np.float64).tobytes())

    def text(self, s: str) -> None:
        self.h.update(s.encode())

    def hexdigest(self) -> str:
        return self.h.hexdigest()


def library(name: str, sc: Scenario) -> Library:
    """The learned library kept under ``data/traces/NAME.json``, on the scenario's basics."""
    from hitab.model.jsonfmt import load_library

    return load_library(DATA / f"{name}.json", base=sc.library())


def run_lesson(sc: Scenario, lib: Library, lesson: str, seed: int, copies: int, ticks: int | None = None,
               field: Any = None) -> str:
    """A lesson (or the task) run in its own world (or ``field``), ``copies`` episodes at once, every tick traced.

    A coordinators' lesson runs under the scenario's team, every unit of its level running it, and every
    layer of the team is traced.
    """
    les = sc.lesson(lesson)
    whole = les is sc.task or les is sc.monolithic
    make = sc.make_world if whole or les.make_world is None else les.make_world
    n = copies if takes_copies(make) else 1
    world = lesson_world(sc, les, seed, copies=n) if field is None else field
    tr = Trace()
    level = int(getattr(les, "level", 0))
    if level:
        team = sc.team(Runtime(lib, world, behaviour="idle", seed=seed))
        layers = [team.layer(k) for k in range(team.levels)]
        for k, rt in enumerate(layers):
            tr.listen(rt, f"L{k}")
        team.assign(level, np.arange(team.size(level)), les.name, dict(les.bindings))
        step: Callable[[], None] = team.step
    else:
        rt = Runtime(lib, world, behaviour=les.name, bindings=dict(les.bindings), seed=seed)
        layers = [rt]
        tr.listen(rt, "")
        step = rt.step
    limit = ticks if ticks is not None else (sc.max_ticks if whole else les.episode_ticks)
    for _ in range(limit):
        step()
        for rt in layers:
            tr.take(rt)
        if level:
            for k in range(team.levels - 1):
                tr.h.update(team.live_parent(k).tobytes())
    tr.text(repr(getattr(world, "collected", None)))
    return tr.hexdigest()


def run_driven(sc: Scenario, lib: Library, seed: int, copies: int, ticks: int) -> str:
    """The agents' top lesson run as a teaching session drives a runtime: agent 0 held and switched, watched,
    peeked at."""
    les = [les for les in sc.curriculum if not getattr(les, "level", 0)][-1]
    whole = les is sc.task
    make = sc.make_world if whole or les.make_world is None else les.make_world
    world = lesson_world(sc, les, seed, copies=copies if takes_copies(make) else 1)
    rt = Runtime(lib, world, behaviour=les.name, bindings=dict(les.bindings), seed=seed)
    tr = Trace()
    tr.listen(rt, "")
    rng = np.random.default_rng(seed)
    states = [s for s in lib.hfa(les.name).state_names]
    rt.watch([0], 2)
    for t in range(ticks):
        if t % 40 == 0:
            rt.hold([0], t % 80 == 0)
        if rt.held[0] and t % 5 == 0:
            rt.switch([0], states[int(rng.integers(len(states)))])
        for level in range(rt.node.shape[0]):
            tr.text(f"{rt.peek(0, level)!r}{sorted(rt.features(0, level).items())!r}")
        tr.text(repr(rt.past_features(0, 2)))
        rt.step()
        tr.take(rt)
        if t == ticks // 2:
            rt.reset(seed + 1)
            tr.take(rt)
    return tr.hexdigest()


def runs() -> Iterator[tuple[str, Callable[[], str]]]:
    """Every traced run, by name (what ``digests.json`` keys)."""
    for name in ("servo", "patrol", "forage"):
        sc = get_scenario(name)

        def learned(sc: Scenario = sc, name: str = name) -> Library:
            return library(name, sc)

        for les in sc.curriculum:
            yield (f"{name}/{les.name}", lambda sc=sc, les=les, learned=learned: run_lesson(
                sc, learned(), les.name, seed=3, copies=4, ticks=min(400, _ticks(sc, les))))
        yield (f"{name}/oracle", lambda sc=sc: run_lesson(sc, oracle_library(sc), sc.task.name, seed=4, copies=4,
                                                          ticks=min(400, sc.max_ticks)))
        yield (f"{name}/driven", lambda sc=sc, learned=learned: run_driven(sc, learned(), seed=5, copies=3, ticks=160))
    sw = get_scenario("swarm-forage", hierarchy="L4")
    for les in sw.curriculum:
        yield (f"swarm-forage-L4/{les.name}",
               lambda les=les: run_lesson(sw, library("swarm-forage-L4", sw), les.name, seed=1, copies=1, ticks=120))
    # The whole L4 field: 3,125 foragers under 625 + 125 + 25 + 5 coordinators.
    yield ("swarm-forage-L4/field", lambda: run_lesson(sw, library("swarm-forage-L4", sw), sw.task.name, seed=2,
                                                       copies=1, ticks=200, field=sw.make_world(2)))


def _ticks(sc: Scenario, les: Any) -> int:
    return sc.max_ticks if les is sc.task else int(les.episode_ticks)


def recorded() -> dict[str, Any]:
    return json.loads(DIGESTS.read_text())

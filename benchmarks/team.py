"""Agent-ticks per second of a three-level hierarchy of 10,000 agents running learned HFAs.

The reference world (``LineWorld``, cheap on purpose: this measures the
hierarchy, not a simulator) holds 10,000 agents under 100 level-1
coordinators (100 agents each) under 10 level-2 coordinators (10 each).
Agents run ``shuttle`` → ``fetch`` → ``goto``; level-1 coordinators run
``boss`` (work, or recall everyone home when one reaches b) and
``gather``; level-2 coordinators run ``chief`` (let the crews work, or
gather them all at b when most are recalling). Every transition function
is a C4.5 tree learned from examples recorded while a rule-driven copy of
the same hierarchy ran, so nothing runs hand-written rules.

Measured in the same run:

* the team, vectorised: one Runtime per level, one team tick for everyone;
* a per-agent loop: the same learned HFAs, one Runtime per agent (a world
  of one), on a sample of agents, per agent-tick;
* the coordinators' aggregate features, all of them for every coordinator
  (what a tick computes when every coordinator decides), vectorised (with
  membership looked up once and kept until it changes, and just after a
  change), against a loop over coordinators that reads each child one at
  a time. The two are checked to give the same numbers.

    python benchmarks/team.py [--shape 10 10 100] [--ticks 60] [--sample 200]
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

import hitab.model as m
import hitab.team as t
from hitab.learn.classifiers import make_classifier
from hitab.learn.trainer import learn_state
from hitab.model.examples import Example


def rules_library() -> m.Library:
    lib = m.basics("line")
    lib.add(m.HFA("fetch", [m.State("go", "goto", {"T": m.Param("T")}), m.State("done")], ["done"], parameters=("T",),
                  transitions={"start": m.Rules([], otherwise="go"), "go": m.Rules([("done", "done")])}))
    lib.add(m.HFA("shuttle", [m.State("to_a", "fetch", {"T": "a"}), m.State("to_b", "fetch", {"T": "b"})],
                  ["done", "position"],
                  transitions={"start": m.Rules([], otherwise="to_a"), "to_a": m.Rules([("done", "to_b")]),
                               "to_b": m.Rules([("done", "to_a")])}))
    for f in (t.any_of("any_at_b", "at", {"T": "b"}), t.all_of("all_home", "at", {"T": "home"}),
              t.all_of("all_at_b", "at", {"T": "b"}), t.mean("mean_x", "position"), t.count_done("n_done"),
              t.in_state("share_recalling", "recall", hfa="boss", share=True, level=2),
              t.all_of("crews_at_b", "all_at_b", level=2), t.mean("crew_x", "mean_x", level=2)):
        lib.add_feature(f)
    lib.add(m.HFA("boss", [m.State("work", "shuttle"), m.State("recall", "fetch", {"T": "home"})],
                  ["any_at_b", "all_home", "mean_x", "n_done"],
                  transitions={"start": m.Rules([], otherwise="work"), "work": m.Rules([("any_at_b", "recall")]),
                               "recall": m.Rules([("all_home", "work")])}))
    lib.add(m.HFA("gather", [m.State("go", "fetch", {"T": "b"})], ["all_at_b"],
                  transitions={"start": m.Rules([], otherwise="go")}))
    lib.add(m.HFA("chief", [m.State("work", "boss"), m.State("regroup", "gather")],
                  ["share_recalling", "crews_at_b", "crew_x"],
                  transitions={"start": m.Rules([], otherwise="work"),
                               "work": m.Rules([(("share_recalling", ">=", 0.8), "regroup")]),
                               "regroup": m.Rules([("crews_at_b", "work")])}))
    return lib


def build(lib: m.Library, shape: tuple[int, ...], seed: int) -> t.Team:
    n = int(np.prod(shape))
    rng = np.random.default_rng(seed)
    world = m.LineWorld(n, start=rng.integers(0, 11, n).astype(float))
    team = t.Team.regular(m.Runtime(lib, world, behaviour="idle", seed=seed), shape, seed=seed)
    team.assign(team.levels - 1, np.arange(team.size(team.levels - 1)), "chief")
    return team


def record(lib: m.Library, ticks: int = 80) -> dict[str, list[dict[str, float]]]:
    """What each HFA observes while a rule-driven hierarchy runs: its feature vectors, tick after tick."""
    team = build(lib, (2, 4, 16), seed=1)
    out: dict[str, list[dict[str, float]]] = {}
    for _ in range(ticks):
        team.step()
        for level in range(team.levels):
            rt = team.layer(level)
            for unit in range(rt.n):
                for depth in range(len(rt.stack(unit))):
                    name = rt.behaviour_of(unit, depth)
                    if name is not None and not name.startswith("_team") and lib.is_hfa(name):
                        out.setdefault(name, []).append(rt.features(unit, depth))
    return out


def learned_library(lib: m.Library) -> tuple[m.Library, int]:
    """Every HFA with C4.5 trees for its rules, each learned from the rules' choices on observed features.

    A state's examples are every feature vector its HFA observed, labelled
    with the state the rules choose from that state: what a demonstrator
    who follows the rules would have recorded.
    """
    seen = record(lib)
    learned = lib.copy()
    total = 0
    for name in lib.order():
        h = lib.hfa(name)
        rows = seen.get(name, [])
        cols = [fu.column(lib.feature(fu.feature).parameters) for fu in h.features]
        X = np.array([[r[c] for c in cols] for r in rows], dtype=float).reshape(len(rows), len(cols))
        trans = {}
        for s, rules in h.transitions.items():
            nxt = rules.compile(cols, h.state_names, hfa=name, state=s)(X) if len(X) else np.zeros(0, int)
            exs = [Example(name, s, h.state_names[int(j)], row) for j, row in zip(nxt, rows, strict=True)]
            if not exs:  # a state whose HFA never ran while recording: the rules' choice with no features
                exs = [Example(name, s, h.state_names[int(rules.compile(cols, h.state_names, hfa=name, state=s)(
                    np.zeros((1, len(cols))))[0])], dict.fromkeys(cols, 0.0))]
            total += len(exs)
            fn = learn_state(lib, h, s, exs, lambda: make_classifier("c45"))
            if fn is not None:
                trans[s] = fn
        learned.add(h.with_transitions(trans))
    return learned, total


def timed(fn: Callable[[], object], repeats: int) -> float:
    """Best wall time of ``repeats`` calls, in seconds."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def aggregate_calls(team: t.Team) -> list[tuple[t.TeamFeature, int, np.ndarray]]:
    """Every team feature of every coordinator HFA, with its level and all that level's coordinators."""
    calls = []
    for name in ("boss", "chief"):
        h = team.library.hfa(name)
        for fu in h.features:
            f = team.library.feature(fu.feature)
            if isinstance(f, t.TeamFeature):
                calls.append((f, f.level, np.arange(team.size(f.level))))
    return calls


def aggregates_vectorised(team: t.Team, calls: list[tuple[t.TeamFeature, int, np.ndarray]]) -> None:
    for f, level, coords in calls:
        assert f.compute is not None
        f.compute(team.layer(level).world, coords, {})


def aggregates_looped(team: t.Team, calls: list[tuple[t.TeamFeature, int, np.ndarray]]) -> list[float]:
    """The same numbers, coordinator by coordinator, reading each child on its own."""
    out = []
    stats = {"any_at_b": ("at", {"T": "b"}, "any"), "all_home": ("at", {"T": "home"}, "all"),
             "all_at_b": ("at", {"T": "b"}, "all"), "mean_x": ("position", {}, "mean"), "n_done": ("done", {}, "count"),
             "crews_at_b": ("all_at_b", {}, "all"), "crew_x": ("mean_x", {}, "mean")}
    for f, level, coords in calls:
        for c in coords.tolist():
            kids = team.children(level, c)
            if f.name == "share_recalling":
                hits = [bool(team.in_state(level - 1, np.array([k]), "recall", hfa="boss")[0]) for k in kids]
                out.append(sum(hits) / len(hits) if hits else 0.0)
                continue
            feature, args, stat = stats[f.name]
            vals = [float(team.read(level - 1, feature, args, np.array([k]))[0]) for k in kids]
            if stat == "any":
                out.append(float(any(v != 0 for v in vals)))
            elif stat == "all":
                out.append(float(bool(vals) and all(v != 0 for v in vals)))
            elif stat == "count":
                out.append(float(sum(v != 0 for v in vals)))
            else:
                out.append(sum(vals) / len(vals) if vals else float("nan"))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--shape", type=int, nargs="+", default=[10, 10, 100])
    ap.add_argument("--ticks", type=int, default=60)
    ap.add_argument("--sample", type=int, default=200, help="agents in the per-agent loop")
    args = ap.parse_args()
    shape = tuple(args.shape)

    t0 = time.perf_counter()
    lib, n_examples = learned_library(rules_library())
    print(f"learned every HFA with C4.5 from {n_examples} recorded examples in {time.perf_counter() - t0:.1f} s")

    team = build(lib, shape, seed=0)
    n = team.size(0)
    team.step(5)  # compile and warm up
    per_tick = timed(lambda: team.step(args.ticks), 3) / args.ticks
    vec_rate = n / per_tick
    seen = {team.layer(1).state_of(c, 1) for c in range(team.size(1))}

    # Per-agent loop: the same learned library, one Runtime over a world of one agent each.
    rng = np.random.default_rng(0)
    singles = []
    for x in rng.integers(0, 11, args.sample):
        rt = m.Runtime(lib, m.LineWorld(1, start=[float(x)]), behaviour="shuttle")
        singles.append(rt)

    def loop() -> None:
        for _ in range(10):
            for rt in singles:
                rt.step()

    loop_rate = 10 * len(singles) / timed(loop, 3)

    calls = aggregate_calls(team)
    agg_vec = timed(lambda: aggregates_vectorised(team, calls), 20)

    def cold() -> None:
        team._members.clear()  # as after a change of membership: every child looked up again
        aggregates_vectorised(team, calls)

    agg_cold = timed(cold, 20)
    loop_ticks = 1
    agg_loop = timed(lambda: aggregates_looped(team, calls), loop_ticks)
    want = aggregates_looped(team, calls)
    got = []
    for f, level, coords in calls:
        assert f.compute is not None
        got.extend(np.asarray(f.compute(team.layer(level).world, coords, {}), dtype=float).tolist())
    assert np.allclose(got, want, equal_nan=True), "vectorised and looped aggregates disagree"

    units = sum(team.size(k) for k in range(1, team.levels))
    print(f"hierarchy {' x '.join(map(str, shape))}: {n} agents under {units} coordinators in {team.levels} levels; "
          f"boss states seen at the end: {sorted(s for s in seen if s)}")
    print()
    print(f"{'measure':<58} {'value':>14} {'ratio':>9}")
    print(f"{'team tick, vectorised (ms)':<58} {per_tick * 1e3:>14.2f}")
    print(f"{'agent-ticks/s, vectorised team':<58} {vec_rate:>14,.0f} {vec_rate / loop_rate:>8.0f}x")
    print(f"{'agent-ticks/s, per-agent loop (no coordinators)':<58} {loop_rate:>14,.0f} {1:>8.0f}x")
    print(f"{f'aggregates per tick, vectorised ({len(calls)} features, all coordinators) (ms)':<58} "
          f"{agg_vec * 1e3:>14.3f} {agg_loop / agg_vec:>8.0f}x")
    print(f"{'  the same just after a change of membership (ms)':<58} {agg_cold * 1e3:>14.3f} {agg_loop / agg_cold:>8.0f}x")
    print(f"{'aggregates per tick, loop over coordinators and children (ms)':<58} {agg_loop * 1e3:>14.1f} {1:>8.0f}x")
    print(f"{'aggregates, share of a vectorised team tick':<58} {agg_vec / per_tick:>14.1%}")
    print()
    print(f"target: >= 1,000,000 agent-ticks/s on one core: {'met' if vec_rate >= 1e6 else 'NOT met'}")


if __name__ == "__main__":
    main()

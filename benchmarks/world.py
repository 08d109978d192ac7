"""Agent-ticks per second of a learned patrol HFA over N robots, vectorised, against a per-agent loop.

First teaches the ``patrol`` scenario with its scripted demonstrator (or
reads a project taught before, ``--project``), so the HFA that runs is the
learned one: ``patrol`` over ``capture``, ``return_home`` and ``evade``,
C4.5 trees for every state. Then, for each N, it times one ``Runtime`` over
an arena holding N independent single-robot episodes (``copies=N``): every
tick computes the features, decides the transitions of every level,
runs the basic behaviours and steps the world, for all N robots at once.

The baseline, measured in the same run, is the same work done one agent at
a time: N worlds of one robot, each with its own runtime, stepped in a
Python loop. Its rate does not depend on N (each agent's work is the same
whatever the others do), so it is measured on ``min(N, --loop-agents)``
agents; the ratio is vectorised agent-ticks/s over loop agent-ticks/s.

Times are CPU time of this process (``time.process_time``), so that other
work on the machine slows the figures less; NumPy runs on one thread.

A third column runs the same HFAs with the demonstrator's hand rules as the
transition functions instead of the learned trees, which separates the cost
of deciding from the rest.

    python benchmarks/world.py [--sizes 1,100,1000,10000] [--seconds 2] [--project P] [--profile N]
"""

from __future__ import annotations

import os

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")  # one core

import argparse  # noqa: E402
import cProfile  # noqa: E402
import pstats  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

from hitab.model.library import Library  # noqa: E402
from hitab.model.runtime import Runtime  # noqa: E402
from hitab.scenarios import oracle_library, scenario  # noqa: E402
from hitab.scenarios.patrol import patrol_arena  # noqa: E402
from hitab.store.project import Project  # noqa: E402
from hitab.teach.demo import run_demo  # noqa: E402
from hitab.teach.projectlib import project_library  # noqa: E402

WARMUP = 10


def learned_library(project: Path) -> Library:
    if not project.exists():
        t0 = time.perf_counter()
        r = run_demo("patrol", seed=0, episodes=100, project=project)
        per = ", ".join(f"{k} {v['examples']}" for k, v in r["per_hfa"].items())
        print(f"taught patrol in {time.perf_counter() - t0:.0f} s: {r['examples']} examples ({per}); "
              f"success {r['success_rate']:.2f} over {r['episodes']} episodes")
    with Project.open(project, create=False, readonly=True) as p:
        return project_library(p)


def vectorised(lib: Library, n: int, seconds: float, seed: int = 0) -> float:
    """Agent-ticks per second of one runtime over ``n`` robots (n copies of the patrol room)."""
    world = patrol_arena(seed, copies=n)
    rt = Runtime(lib, world, behaviour="patrol", seed=seed)
    rt.step(WARMUP)
    ticks, t0 = 0, time.process_time()
    while True:
        rt.step(5)
        ticks += 5
        dt = time.process_time() - t0
        if dt >= seconds:
            return n * ticks / dt


def loop(lib: Library, n: int, seconds: float, seed: int = 0) -> float:
    """Agent-ticks per second of ``n`` one-robot worlds and runtimes stepped one agent at a time."""
    runs = []
    for i in range(n):
        world = patrol_arena(seed + i)
        rt = Runtime(lib, world, behaviour="patrol", seed=seed + i)
        rt.step(WARMUP)
        runs.append(rt)
    ticks, t0 = 0, time.process_time()
    while True:
        for rt in runs:
            rt.step()
        ticks += 1
        dt = time.process_time() - t0
        if dt >= seconds:
            return n * ticks / dt


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="1,100,1000,10000", help="robot counts, comma-separated")
    ap.add_argument("--seconds", type=float, default=2.0, help="time each measurement at least this long")
    ap.add_argument("--loop-agents", type=int, default=100, help="agents the per-agent loop is measured on")
    ap.add_argument("--project", type=Path, help="a project holding a taught patrol (taught and kept here if absent)")
    ap.add_argument("--profile", type=int, metavar="N", help="print a cProfile of the vectorised run at N robots")
    args = ap.parse_args()
    sizes = [int(s) for s in args.sizes.split(",")]
    if any(n < 1 for n in sizes):
        raise SystemExit(f"--sizes must be positive robot counts. Got {args.sizes!r}.")
    tmp = None
    project = args.project
    if project is None:
        tmp = tempfile.TemporaryDirectory(prefix="hitab-bench-")
        project = Path(tmp.name) / "patrol.hitab"
    lib = learned_library(project)
    rules = oracle_library(scenario("patrol"), monolithic=False)
    if args.profile:
        world = patrol_arena(0, copies=args.profile)
        rt = Runtime(lib, world, behaviour="patrol", seed=0)
        rt.step(WARMUP)
        prof = cProfile.Profile()
        prof.runcall(rt.step, 50)
        pstats.Stats(prof).sort_stats("tottime").print_stats(25)
    print(f"{'robots':>7} {'learned, vectorised':>20} {'ms/tick':>8} {'per-agent loop':>15} {'ratio':>8}"
          f" {'hand rules, vectorised':>23}")
    for n in sizes:
        v = vectorised(lib, n, args.seconds)
        k = min(n, args.loop_agents)
        b = loop(lib, k, args.seconds)
        r = vectorised(rules, n, args.seconds)
        print(f"{n:>7,} {v:>20,.0f} {1e3 * n / v:>8.2f} {b:>15,.0f} {v / b:>7.1f}x {r:>23,.0f}", flush=True)
    print("agent-ticks per second; the loop is measured on min(N, --loop-agents) agents, each in its own world")
    if tmp is not None:
        tmp.cleanup()


if __name__ == "__main__":
    main()

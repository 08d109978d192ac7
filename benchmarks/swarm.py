"""Ticks per second of the learned L4 swarm against the hand-coded swarm, and agent-ticks/s up to 100,000 foragers.

The learned swarm is the whole swarm-forage L4 curriculum taught by the
scripted demonstrator (or read from ``--project``, a project a
``hitab demo swarm-forage --hierarchy L4 --project P`` left behind): 3,125
foragers under 625 + 125 + 25 + 5 coordinators, every transition a learned
C4.5 tree. The hand-coded swarm (``swarm_baseline``) runs the same task
directly in NumPy. Measured in the same run, on the same fields:

* one L4 tick, learned against hand-coded (wall and CPU time; the goal is
  the learned swarm within 1.5x of the hand-coded one's tick time);
* agent-ticks/s as the swarm grows, 3,125 to 100,000 foragers, with the
  field and the boxes scaled to keep L4's density and the same four levels
  of coordinators above (the goal: >= 1M agent-ticks/s at 100,000 on one core).

    python benchmarks/swarm.py [--project P] [--ticks 100] [--blocks 5] [--sizes 3125 25000 100000]

Both swarms are built and warmed up first, then timed in turn, block by
block, so that a shared machine's changing load slows them alike.
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

from hitab.model.runtime import Runtime
from hitab.scenarios.swarm_baseline import HandCodedSwarm
from hitab.scenarios.swarm_forage import (
    HIERARCHIES,
    check_hierarchy,
    swarm_field,
    swarm_forage_basics,
    swarm_team,
)
from hitab.store.project import Project
from hitab.teach.session import load_project_library
from hitab.teach.swarm_demo import teach_swarm


def learned_library(project: str | None) -> tuple[object, str]:
    if project:
        if not Path(project).is_file():
            raise SystemExit(f"benchmarks/swarm.py: --project {project}: no such project file (make one with "
                             f"hitab demo swarm-forage --hierarchy L4 --project {project})")
        p = Project.open(project, create=False, readonly=True)
        lib = load_project_library(p, swarm_forage_basics())
        p.close()
        return lib, f"read from {project}"
    tmp = tempfile.mkdtemp(prefix="hitab-bench-swarm-")
    t0 = time.perf_counter()
    session, counts, _ = teach_swarm("L4", seed=0, project=Path(tmp) / "swarm.hitab")
    lib = session.library
    session.close()
    return lib, f"taught now in {counts['examples']} examples, {time.perf_counter() - t0:.0f} s"


def field(n: int, seed: int):  # type: ignore[no-untyped-def]
    """L4's field scaled to ``n`` foragers: same density of foragers and of boxes, the same four levels above."""
    cfg = HIERARCHIES["L4"]
    scale = n / cfg.foragers
    boxes = [need for count, need in cfg.boxes for _ in range(max(1, round(count * scale)))]
    return swarm_field(cfg, seed, foragers=n, size=cfg.size * math.sqrt(scale), boxes=boxes)


def time_both(lib: object, n: int, ticks: int, warm: int, blocks: int, seed: int = 1) -> dict[str, float]:
    """Both swarms on fields of ``n`` foragers from one seed, warmed up, then timed in turn, ``blocks`` blocks
    of ``ticks / blocks`` ticks each (a shared machine's changing load slows both alike).

    Per swarm: wall and CPU seconds per tick and boxes home; and the median over blocks of the learned /
    hand-coded CPU time.
    """
    world_l, world_h = field(n, seed), field(n, seed)
    team = swarm_team(Runtime(lib, world_l, behaviour="idle", seed=seed))  # type: ignore[arg-type]
    team.assign(4, np.arange(team.size(4)), "supervise4")
    hand = HandCodedSwarm(world_h, seed=seed)
    team.step(warm)
    hand.step(warm)
    per = max(1, ticks // blocks)
    wall = {"learned": 0.0, "hand": 0.0}
    cpu = {"learned": 0.0, "hand": 0.0}
    ratios = []
    for _ in range(blocks):
        block = {}
        for name, step in (("learned", team.step), ("hand", hand.step)):
            w0, c0 = time.perf_counter(), time.process_time()
            step(per)
            block[name] = time.process_time() - c0
            wall[name] += time.perf_counter() - w0
            cpu[name] += block[name]
        ratios.append(block["learned"] / block["hand"])
    check_hierarchy(team)
    done = per * blocks
    return {"lw": wall["learned"] / done, "lc": cpu["learned"] / done, "lb": world_l.collected,
            "hw": wall["hand"] / done, "hc": cpu["hand"] / done, "hb": world_h.collected,
            "median": float(np.median(ratios))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--project", help="read the learned L4 swarm from this project instead of teaching it")
    ap.add_argument("--ticks", type=int, default=100, help="ticks timed per measurement")
    ap.add_argument("--warm", type=int, default=300, help="ticks run first (boxes found, help lent) and not timed")
    ap.add_argument("--sizes", type=int, nargs="+", default=[3125, 12500, 50000, 100000])
    ap.add_argument("--blocks", type=int, default=5, help="timed blocks per swarm, taken in turn (default 5)")
    args = ap.parse_args()
    lib, how = learned_library(args.project)
    print(f"learned L4 swarm: {how}")
    print(f"timing {args.ticks} ticks after {args.warm} warm-up ticks; wall and CPU seconds per tick "
          "(the machine may be shared: CPU time and same-run ratios are the figures to trust)")
    print()
    print(f"{'foragers':>9} {'swarm':>11} {'ms/tick':>9} {'cpu ms/tick':>12} {'agent-ticks/s (cpu)':>20} {'boxes':>6}")
    rows = []
    for n in args.sizes:
        r = time_both(lib, n, args.ticks, args.warm, args.blocks)
        rows.append((n, r))
        for name, w, c, b in (("learned", r["lw"], r["lc"], r["lb"]), ("hand-coded", r["hw"], r["hc"], r["hb"])):
            print(f"{n:>9,} {name:>11} {w * 1e3:>9.1f} {c * 1e3:>12.1f} {n / c:>20,.0f} {b:>6}", flush=True)
    print()
    for n, r in rows:
        print(f"{n:>9,} foragers: learned / hand-coded tick time = {r['lc'] / r['hc']:.2f} (CPU), "
              f"{r['lw'] / r['hw']:.2f} (wall), {r['median']:.2f} (median of {args.blocks} blocks' CPU); goal <= 1.5")
    n, r = rows[-1]
    print(f"learned swarm at {n:,} foragers: {n / r['lc']:,.0f} agent-ticks/s of CPU time (goal >= 1,000,000)")


if __name__ == "__main__":
    main()

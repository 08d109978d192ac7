"""Where a taught BabyAI project's failed episodes end: the task as taught on `hitab demo`'s fresh episodes (seeds
1,000,000 + 1,000 x seed onward, 100 a world), and for each failed one, how its last 10 ticks look: going round in
circles on one spot (the world's trouble), and whether the cell in front was a closed door on most of them.

    python how_goto_fails.py PROJECT.hitab SEED EPISODES
"""

import sys
from collections import Counter

import numpy as np

from hitab.model.runtime import Runtime
from hitab.store.project import Project
from hitab.teach.projectlib import project_library, project_scenario

path, seed, episodes = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
with Project.open(path, readonly=True) as p:
    record = project_scenario(p)
    assert record is not None, f"{path} does not say which scenario it was made for"
    sc = record.make()
    lib = project_library(p)
kinds: Counter[str] = Counter()
for b in range(0, episodes, 100):
    n = min(100, episodes - b)
    w = sc.make_world(1_000_000 + 1000 * seed + b // 100, copies=n)
    rt = Runtime(lib, w, behaviour=sc.task.name, bindings=dict(sc.task.bindings), seed=seed)
    closed = np.zeros((sc.max_ticks, n), dtype=bool)
    last = np.zeros(n, dtype=np.int64)
    for t in range(sc.max_ticks):
        live = ~np.asarray(w.episode_over, dtype=bool)
        if not live.any():
            break
        closed[t] = w.compute("front_closed", np.arange(n), {}) > 0.5
        last[live] = t
        rt.step()
    for c in range(n):
        if w.succeeded[c]:
            kinds["succeeded"] += 1
            continue
        door = closed[max(0, last[c] - 9):last[c] + 1, c].mean() > 0.5
        circles = bool(w.trouble(np.array([c]))[0])
        kinds[("in circles" if circles else "moving") + (", before a closed door" if door else "")] += 1
print(f"{sc.name}, seed {seed}, {episodes} fresh episodes: " + "; ".join(f"{k} {v}" for k, v in sorted(kinds.items())))

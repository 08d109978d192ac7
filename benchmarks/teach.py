"""Time from a correction to the agent running the relearned HFA, in a 3-level library with 2,000 examples.

Builds a project on the reference world: ``fetch(T)`` → ``shuttle(A, B)``
→ ``tour``, each trained through ``Session`` calls, then tops the trained
HFA up to 2,000 examples. It then times, many times over, the loop a
demonstrator drives: ``correct()`` while testing, ``testing()`` (which
relearns only the corrected state) and the first ``step()`` under the new
HFA. The baseline, measured in the same run, relearns every state of the
HFA from scratch (``learn(force=True)``) — what a system without per-state
relearning would do after every correction.

    python benchmarks/teach.py [--examples 2000] [--repeats 30]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

import hitab.model as m
from hitab.store.project import Project
from hitab.teach import Session


def build(path: Path, n_examples: int, seed: int = 0) -> Session:
    world = m.LineWorld(1, start=[5.0], length=10.0)
    s = Session(Project.open(path), world, basics="line", seed=seed)
    lib = s.library
    lib.add(m.HFA("fetch", [m.State("go", "goto", {"T": m.Param("T")}), m.State("done")], ["done"], parameters=("T",),
                  transitions={"start": m.Rules([], otherwise="go"), "go": m.Rules([("done", "done")])}))
    lib.add(m.HFA("shuttle", [m.State("to_a", "fetch", {"T": m.Param("A")}), m.State("to_b", "fetch", {"T": m.Param("B")})],
                  ["done"], parameters=("A", "B"),
                  transitions={"start": m.Rules([], otherwise="to_a"), "to_a": m.Rules([("done", "to_b")]),
                               "to_b": m.Rules([("done", "to_a")])}))
    # The trained HFA runs shuttle (two levels below it) and basic behaviours; 8 features.
    feats = ["done", "position", "clock", m.FeatureUse("distance_to", {"T": "a"}), m.FeatureUse("distance_to", {"T": "b"}),
             m.FeatureUse("at", {"T": "home"}), m.FeatureUse("side_of", {"T": "a"}), m.FeatureUse("side_of", {"T": "b"})]
    s.new_hfa("tour", [("shuttle", "shuttle", {"A": "a", "B": "b"}), ("home", "fetch", {"T": "home"}), "left", "right"], feats)
    rng = np.random.default_rng(seed)
    states = ["shuttle", "home", "left", "right"]

    def policy() -> str:
        # What this demonstrator wants, from what it sees; 5% of its choices are slips.
        if rng.random() < 0.05:
            return states[int(rng.integers(len(states)))]
        f = s.runtime.features(0)
        if f["clock"] == 7:
            return "home"
        if f["position"] < 2:
            return "right"
        if f["position"] > 8:
            return "left"
        return "shuttle" if f["done"] or s.state() == "start" else s.state()

    while s.project.count("tour") < n_examples:
        want = policy()
        if want != s.state():
            s.choose(want)
        s.step()
    s.testing()
    return s


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--examples", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=30)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        s = build(Path(d) / "bench.hitab", args.examples)
        print(f"library: 3 levels (tour → shuttle → fetch), {s.project.count('tour')} active examples of 'tour', "
              f"{len(s.library.hfa('tour').features)} features, classifier {s.classifier_for('tour')}")
        per_state = {st: len(s.examples(st)) for st in s.library.hfa("tour").state_names}
        print("examples per state:", per_state)
        fast, full, touched, cpu = [], [], [], []
        phases: dict[str, list[float]] = {"correct (example pair committed)": [], "testing (relearn, saved)": [],
                                          "first step": []}
        states = ["shuttle", "home", "left", "right"]
        for i in range(args.repeats):
            s.step(3)
            wrong = [x for x in states if x != s.next_state()]
            target = wrong[i % len(wrong)]
            c0 = time.process_time()
            t0 = time.perf_counter()
            s.correct(target)
            t1 = time.perf_counter()
            report = s.testing()
            t2 = time.perf_counter()
            s.step()
            t3 = time.perf_counter()
            cpu.append(time.process_time() - c0)
            fast.append(t3 - t0)
            for key, dt in zip(phases, (t1 - t0, t2 - t1, t3 - t2), strict=True):
                phases[key].append(dt)
            touched.append(len(report.learned) + len(report.staying))
            t0 = time.perf_counter()
            s.learn(force=True)
            full.append(time.perf_counter() - t0)
        med_fast, med_full = statistics.median(fast), statistics.median(full)
        print(f"correct() → testing() → first step, median of {args.repeats}: {med_fast * 1000:.1f} ms "
              f"(p90 {sorted(fast)[int(0.9 * len(fast))] * 1000:.1f} ms; CPU {statistics.median(cpu) * 1000:.1f} ms); "
              f"states relearned each time: {set(touched)}")
        for key, ts in phases.items():
            print(f"  {key:<36}{statistics.median(ts) * 1000:7.1f} ms")
        print(f"baseline, relearning every state (force): {med_full * 1000:.1f} ms")
        print(f"ratio: {med_fast / med_full:.2f} of the baseline ({med_full / med_fast:.1f}x faster); target < 20 ms: "
              f"{'met' if med_fast < 0.020 else 'NOT met'}")
        s.close()


if __name__ == "__main__":
    main()

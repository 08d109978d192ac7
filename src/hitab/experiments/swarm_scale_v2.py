"""``swarm-scale-v2``: ``swarm-scale``'s grid on the teaching protocol's defaults, every run of it, with intervals.

``swarm-scale``'s records (``docs/experiments/swarm-scale/``) were made on
older code under ``CLASSIC``, the protocol of the first experiments, and
hold one seed of each hierarchy (4 of its 10 runs). Since then the swarm's
own lessons were fixed (a forager's lesson succeeds only when ``done`` is
raised with a box home; ``goto``'s field shows both held turns), and the
scripted demonstrator's defaults are the teaching protocol ``hitab demo
swarm-forage`` uses. This is the same race (``swarm_scale.race``: teach the
hierarchy bottom-up, then run the learned and the hand-coded swarm on the
same fresh field) under those defaults, with the seeds registered for it,
and a verdict per hierarchy read from the intervals over seeds.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from hitab.experiments import swarm_scale as v1
from hitab.experiments.registry import Experiment, Options, register

__all__ = ["EXPERIMENT", "GOAL_EXAMPLES", "GOAL_RATIO", "RULE", "SEEDS", "configs", "report", "run", "verdicts"]

SEEDS: Mapping[str, int] = {"L1": 3, "L2": 3, "L3": 3, "L4": 3}
"""Seeds per hierarchy in the registered run (``--seeds N``: N for every hierarchy); sized in PROTOCOLS.md."""
GOAL_EXAMPLES = 100
"""The published goal: the whole hierarchy taught in fewer examples than this."""
GOAL_RATIO = 0.9
"""The published goal: the learned swarm collects at least this share of the hand-coded swarm's boxes."""

RULE = v1.RULE.replace(
    "taught by the scripted demonstrator with its default\nsettings.",
    "taught by the scripted demonstrator with the teaching protocol's\ndefaults (not `CLASSIC`).", 1) + f"""
Verdict per hierarchy, from the 95% Student-t interval over its seeds: the examples goal is met when the interval
of examples in all lies below {GOAL_EXAMPLES}, missed when it lies at or above {GOAL_EXAMPLES}; the boxes goal is
met when the interval of learned / hand-coded boxes lies at or above {GOAL_RATIO}, missed when it lies below
{GOAL_RATIO}; otherwise not decided. Every run's own figures are reported beside the intervals."""


def configs(options: Options) -> list[dict[str, Any]]:
    """``swarm-scale``'s grid with v2's seeds: hierarchy x seed, seed by seed, the biggest first (``--quick``: v1's)."""
    if options.quick:
        return v1.configs(options)
    seeds = {h: options.seeds_or(SEEDS[h]) for h in v1.HIERARCHY_NAMES}
    return [{"hierarchy": h, "seed": s, "ticks": None}
            for s in range(max(seeds.values())) for h in reversed(v1.HIERARCHY_NAMES) if s < seeds[h]]


def run(config: dict[str, Any]) -> dict[str, Any]:
    """Teach the hierarchy with the demonstrator's defaults, then race the two swarms; with the run's CPU seconds."""
    t0 = time.process_time()
    out = v1.race(config, {})
    out["cpu_seconds"] = round(time.process_time() - t0, 2)
    return out


def _goal(lo: float, hi: float, *, below: float | None = None, at_least: float | None = None) -> str:
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return "not decided (one seed: no interval)"
    if below is not None:
        return "met" if hi < below else "missed" if lo >= below else "not decided"
    assert at_least is not None
    return "met" if lo >= at_least else "missed" if hi < at_least else "not decided"


def verdicts(s: Mapping[str, Any]) -> list[str]:
    """A hierarchy's registered verdict lines, read from its summary's intervals."""
    elo, ehi = s["examples_ci"]
    rlo, rhi = s["boxes_ratio_ci"]

    def said(mean: float, lo: float, hi: float, digits: int) -> str:
        band = f" [{lo:.{digits}f}, {hi:.{digits}f}]" if np.isfinite(lo) and np.isfinite(hi) else ""
        return f"mean {mean:.{digits}f}{band}"
    n = s["runs"]
    return [f"Verdict (intervals over {n} seed{'' if n == 1 else 's'}): fewer than {GOAL_EXAMPLES} examples "
            f"{_goal(elo, ehi, below=GOAL_EXAMPLES)} ({said(s['examples'], elo, ehi, 1)}); "
            f"learned / hand-coded boxes >= {GOAL_RATIO} {_goal(rlo, rhi, at_least=GOAL_RATIO)} "
            f"({said(s['boxes_ratio'], rlo, rhi, 2)})."]


def report(records: list[dict[str, Any]], out: Path) -> dict[str, Any]:
    """``swarm-scale``'s report and summary, headed as v2, with each hierarchy's verdict and the run's CPU time."""
    summary = v1.report(records, out, title="swarm-scale v2", verdicts=verdicts)
    for h, s in summary.items():
        s["verdict"] = {"examples": _goal(*s["examples_ci"], below=GOAL_EXAMPLES),
                        "boxes": _goal(*s["boxes_ratio_ci"], at_least=GOAL_RATIO)}
        s["cpu_seconds"] = float(np.mean([float(r["result"].get("cpu_seconds", 0.0)) for r in records
                                          if r["config"]["hierarchy"] == h]))
    cpu = sum(float(r["result"].get("cpu_seconds", 0.0)) for r in records)
    with (out / "report.md").open("a") as f:
        f.write(f"\n{len(records)} runs, {cpu / 60:.1f} CPU-minutes in all.\n")
    return summary


EXPERIMENT = register(Experiment(
    name="swarm-scale-v2",
    description="swarm-scale (swarm foraging L1 to L4 taught bottom-up by the scripted demonstrator, against the "
                "hand-coded swarm on the same fields) on the teaching protocol's defaults, three seeds of every "
                "hierarchy, with a verdict per hierarchy from the intervals over seeds.",
    configs=configs, run=run, report=report, rule=RULE))

"""``distractors``: what irrelevant features cost a hierarchy of small HFAs and one flat HFA.

The task is ``visit`` with k = 2 waypoints from atoms, beside d = 0, 4, 16,
64 distractor features (``hitab.scenarios.distracted``): decoy objects'
distance and bearing, noise, and lures correlated with the target during
demonstrations only. Two variants: in A every HFA (each lesson's and the
flat one) reads every distractor; in B each lesson reads only the features
its HFA declares and the flat HFA reads them all. Methods: the hierarchy
(sequential, the budget cut wherever it falls), the flat HFA by
``FLAT_RULE`` with the ``reached`` count, and bc on labelled ticks, each run
by ``sample_efficiency_v2.run_on`` and measured as ``sample-efficiency-v2``
measures (``hitab.experiments.measure``).
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hitab.experiments.measure import (
    GRID,
    LEVEL,
    NEVER,
    RESAMPLES,
    check_run,
    headline,
    headline_text,
    paired_ratio,
    ratio_text,
    relative,
    stays_from,
)
from hitab.experiments.registry import Experiment, Options, register
from hitab.experiments.report import fmt, markdown_table
from hitab.scenarios.distracted import DS, VARIANTS
from hitab.scenarios.flat import FLAT_RULE

__all__ = ["BUDGETS", "DS", "EXPERIMENT", "METHODS", "RUNS", "VARIANTS", "K", "configs", "report", "run"]

K = 2
"""Waypoints of the task."""
RUNS = ("oracle", "hierarchical", "flat")
"""What a run is of: ``bc`` comes with ``flat``."""
METHODS = ("hierarchical", "flat", "bc")
SEEDS = 3
WORLDS = 10
ROUNDS = 60
TICKS = 20_000
BUDGETS = GRID[::2]
"""The doubling grid 4, 8, ..., 2048 (every other budget of the √2 grid)."""

RULE = f"""\
Registered in docs/experiments/PROTOCOLS.md before any full run, the same for every method:
- Task: `visit` with k = {K} waypoints from atoms, in the field of `hitab.scenarios.distracted` with d = {', '.join(map(str, DS))}
  distractor features (d/4 decoy objects, each read as distance_to and bearing_to; d/4 uniform noise features;
  d/4 lures: the distance to the next waypoint plus noise of sd 0.05 (j + 1) m in teaching worlds, uniform noise
  in held-out worlds); the scripted `Demonstrator` with the teaching protocol's defaults; no demonstrator errors.
- Variant A: every lesson's HFA (goto, visit{K}) reads every distractor, so the flat HFA derived by FLAT_RULE does.
  Variant B: each lesson reads only the features its HFA declares; the flat HFA reads its FLAT_RULE features, the
  `reached` count and every distractor. The flat HFA reads the same features in both, so it (and bc) is taught once
  per d and seed and read in both variants.
- hierarchical: goto(T) taught with T = wp0, then visit{K}; sequential, the budget cut wherever it falls.
  flat: FLAT_RULE plus `reached`, the settled oracle's labels. bc: one C4.5 over the first L ticks the flat
  demonstrator watched, on the axis of labelled ticks.
- Caps in total per teaching: {ROUNDS} rounds and {TICKS:,} watched ticks.
- Budgets on the doubling grid {BUDGETS[0]}..{BUDGETS[-1]}; success on {WORLDS} held-out worlds (one episode each) as a
  share of the composed oracle's on the same worlds; per seed the smallest budget from which it stays >= {LEVEL}
  ("never": {NEVER}); per method, variant and d the median over seeds with a 95% bootstrap interval ({RESAMPLES}
  resamples); per variant and d the paired ratio flat / hierarchical.
- Verdict per variant, at d = {DS[-1]}: the hierarchy resisted distractors better when the interval of flat /
  hierarchical lies above 1, worse when below 1, not decided otherwise; the same ratio at d = 0 is reported beside
  it, and the paired ratio of each method's budget at d = {DS[-1]} to its budget at d = 0 says what the distractors
  cost it."""


def configs(options: Options) -> list[dict[str, Any]]:
    """(d, variant, method, seed); ``--quick``: d = 0 and 4, variant B, 1 seed, 5 budgets.

    The oracle and the flat HFA (with bc) are the same in both variants (the flat HFA reads every feature in
    each), so they run once per d, with variant ``-``. Every seed's oracle and hierarchies come before any flat
    teaching, which costs the most: a grid stopped part way holds the hierarchies of every seed.
    """
    ds, variants, budgets, seeds = ((0, 4), ("B",), BUDGETS[1:6], options.seeds_or(1)) if options.quick else (
        DS, VARIANTS, BUDGETS, options.seeds_or(SEEDS))
    base = {"k": K, "errors": "novice" if options.novice else "none", "budgets": list(budgets),
            "episodes": WORLDS, "worlds": WORLDS, "rounds": ROUNDS, "ticks": TICKS}
    out = []
    for s in range(seeds):
        for d in ds:
            out.append({"d": d, "variant": "-", "method": "oracle", "seed": s, **base})
            out += [{"d": d, "variant": v, "method": "hierarchical", "seed": s, **base} for v in variants]
    for s in range(seeds):
        out += [{"d": d, "variant": "-", "method": "flat", "seed": s, **base} for d in ds]
    return out


def run(config: dict[str, Any]) -> dict[str, Any]:
    """One (d, variant, method, seed): the oracle's held-out success, or a method judged at every budget."""
    from hitab.experiments.sample_efficiency_v2 import run_on
    from hitab.scenarios.distracted import DistractedVisit

    t0 = time.process_time()
    method = check_run(config, RUNS)
    # The oracle reads no distractor and the flat HFA every one, whichever the variant.
    variant = "A" if method in ("oracle", "flat") else str(config["variant"])
    sc = DistractedVisit(k=int(config["k"]), d=int(config["d"]), variant=variant)
    return run_on(sc, config, sc.flat(settle=True) if method == "flat" else None, started=t0)


# ---------------------------------------------------------------------------------------------------- the report


def _per_seed(records: Sequence[Mapping[str, Any]]) -> tuple[dict[str, dict[str, dict[int, dict[int, int | None]]]],
                                                              dict[int, dict[int, float]]]:
    """variant -> method -> d -> seed -> budget to stay at the level; and d -> seed -> oracle success."""
    oracle: dict[int, dict[int, float]] = {}
    for r in records:
        if r["config"]["method"] == "oracle":
            oracle.setdefault(int(r["config"]["d"]), {})[int(r["config"]["seed"])] = float(r["result"]["oracle"])
    out: dict[str, dict[str, dict[int, dict[int, int | None]]]] = {}
    for r in records:
        c, res = r["config"], r["result"]
        d, seed = int(c["d"]), int(c["seed"])
        if c["method"] == "oracle" or seed not in oracle.get(d, {}):
            continue
        parts = [(c["method"], res["points"])] + ([("bc", res["bc"])] if "bc" in res else [])
        for m, pts in parts:
            curve = {int(b): relative(float(p["success"]), oracle[d][seed]) for b, p in pts.items()}
            for v in VARIANTS if c["variant"] == "-" else (c["variant"],):  # the flat HFA's: in both
                out.setdefault(v, {}).setdefault(m, {}).setdefault(d, {})[seed] = stays_from(curve)
    return out, oracle


def _verdict(variant: str, at_top: Mapping[str, Any] | None, at_zero: Mapping[str, Any] | None) -> str:
    beside = f"; at d = 0: {ratio_text(at_zero)}"
    if at_top is None:
        return f"not decided (d = {DS[-1]} was not run){beside}"
    if at_top["median"] is None:
        return f"not decided (no seed where either got there at d = {DS[-1]}){beside}"
    lo, hi = at_top["interval"]
    span = f"flat / hierarchical at d = {DS[-1]} = {ratio_text(at_top)} over {at_top['seeds']} seeds{beside}"
    if at_top["seeds"] < 2:
        return f"not decided (one seed: no interval to read), {span}"
    if lo > 1:
        return f"the hierarchy resisted distractors better (the flat HFA needed more examples), {span}"
    if hi < 1:
        return f"the hierarchy resisted distractors worse (the flat HFA needed fewer examples), {span}"
    return f"not decided (the interval contains 1), {span}"


def report(records: list[dict[str, Any]], out: Path) -> dict[str, Any]:
    """``report.md``, ``distractors.png`` and the summary: per variant, per method, ``examples`` per d."""
    per, oracle = _per_seed(records)
    summary: dict[str, Any] = {"oracle_success": {str(d): float(np.mean(list(v.values()))) for d, v in
                                                  sorted(oracle.items())}}
    lines = ["# Distractors: what irrelevant features cost a hierarchy and a flat HFA", "",
             f"Task: visit {K} waypoints in order, from atoms, beside d distractor features (decoys, noise, lures "
             f"correlated with the target while teaching). Variant A: every HFA reads every distractor; variant B: "
             f"each lesson reads its own HFA's features, the flat HFA reads all. Each cell: the median over seeds "
             f"of the smallest budget from which success stays >= {LEVEL} of the composed oracle's on the same "
             f"held-out worlds, with its 95% bootstrap interval (\"never\": not within the grid, counted as "
             f"{NEVER}); bc on its own axis, labelled ticks.", ""]
    variants = sorted({str(r["config"]["variant"]) for r in records if r["config"]["method"] == "hierarchical"})
    for v in [x for x in VARIANTS if x in per and x in variants]:
        pv = per[v]
        ds = sorted({d for m in pv.values() for d in m})
        s: dict[str, Any] = {}
        rows = []
        for m in [x for x in METHODS if x in pv]:
            s[m] = {"axis": "labelled ticks" if m == "bc" else "examples",
                    "examples": {str(d): headline(list(pv[m][d].values())).as_dict() for d in ds if d in pv[m]}}
            if 0 in pv[m] and ds[-1] in pv[m] and ds[-1] != 0:
                s[m]["cost_of_distractors"] = paired_ratio(pv[m][ds[-1]], pv[m][0]).as_dict()
            cells = [headline_text(s[m]["examples"].get(str(d))) for d in ds]
            rows.append([m + (" (labelled ticks)" if m == "bc" else ""), *cells,
                         ratio_text(s[m].get("cost_of_distractors"))])
        ratios = {str(d): paired_ratio(pv["flat"][d], pv["hierarchical"][d]).as_dict()
                  for d in ds if d in pv.get("flat", {}) and d in pv.get("hierarchical", {})}
        s["ratio_flat_to_hierarchical"] = ratios
        s["verdict"] = _verdict(v, ratios.get(str(DS[-1])), ratios.get("0"))
        summary[v] = s
        lines += [f"## Variant {v}", "",
                  markdown_table(["method", *(f"d = {d}" for d in ds), f"d = {ds[-1]} / d = 0 (paired)"], rows), "",
                  markdown_table(["d", "flat / hierarchical (paired)"], [[d, ratio_text(ratios.get(str(d)))] for d in ds]),
                  "", f"**Verdict, variant {v}:** {s['verdict']}.", ""]
    if per:
        _plot(out / "distractors.png", summary)
        lines += ["![distractors](distractors.png)", ""]
    cpu = sum(float(r["result"].get("cpu_seconds", 0.0)) for r in records)
    seeds = sorted({int(r["config"]["seed"]) for r in records})
    lines += [markdown_table(["d", "oracle success (mean over seeds)"],
                             [[d, fmt(x, 3)] for d, x in summary["oracle_success"].items()]), "",
              f"{len(records)} runs (seeds {', '.join(map(str, seeds))}), {cpu / 60:.1f} CPU-minutes in all.", "",
              *_teaching_lines(records), "", "## Rules", "", RULE, "", f"> {FLAT_RULE}", ""]
    (out / "report.md").write_text("\n".join(lines))
    return summary


def _plot(path: Path, summary: Mapping[str, Any]) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import ScalarFormatter

    fig = Figure(figsize=(6.8, 4.2), dpi=120)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    styles = {"A": "-", "B": "--"}
    for v in [x for x in VARIANTS if x in summary]:
        for i, m in enumerate(METHODS):
            if m not in summary[v]:
                continue
            ex = summary[v][m]["examples"]
            ds = sorted(int(d) for d in ex)
            xs = [float(d + 1) * (1 + 0.04 * (i - 1)) for d in ds]  # log axis of d + 1, methods side by side
            med = [float(NEVER if ex[str(d)]["median"] is None else ex[str(d)]["median"]) for d in ds]
            lo = [float(NEVER if ex[str(d)]["interval"][0] is None else ex[str(d)]["interval"][0]) for d in ds]
            hi = [float(NEVER if ex[str(d)]["interval"][1] is None else ex[str(d)]["interval"][1]) for d in ds]
            ax.errorbar(xs, med, yerr=[np.subtract(med, lo), np.subtract(hi, med)], marker="o", markersize=4,
                        capsize=3, linestyle=styles[v], color=f"C{i}",
                        label=f"{m}{' (labelled ticks)' if m == 'bc' else ''}, variant {v}")
    ax.axhline(NEVER, color="0.5", linestyle=":", linewidth=1)
    ax.set_xscale("log", base=2)
    ax.set_yscale("log", base=2)
    ax.yaxis.set_major_formatter(ScalarFormatter())
    ax.set_xticks([d + 1 for d in DS], [str(d) for d in DS])
    ax.set_xlabel("distractor features d")
    ax.set_ylabel(f"budget until success stays at {LEVEL:.0%} of the oracle's")
    ax.set_title(f"visit {K} waypoints beside d irrelevant features")
    ax.grid(True, alpha=0.3)
    ax.legend(frameon=False, fontsize="x-small")
    ax.text(1.0, -0.16, "median over seeds with its 95% bootstrap interval; dotted: never within the grid",
            transform=ax.transAxes, ha="right", va="top", fontsize="x-small", color="0.4")
    fig.tight_layout()
    fig.savefig(path)


def _teaching_lines(records: Sequence[Mapping[str, Any]]) -> list[str]:
    rows = []
    for r in records:
        c, res = r["config"], r["result"]
        if c["method"] == "oracle":
            continue
        t = res["teachings"][0]
        rows.append([c["variant"], c["d"], c["method"], c["seed"], t["used"], t["rounds"], t["capped"] or "–",
                     ", ".join(f"{h}: {s}" for h, s in t["stopped"].items()) or "–", fmt(res.get("bc_ticks"))])
    return ["## Teachings", "", markdown_table(["variant", "d", "method", "seed", "examples", "rounds", "cap reached",
                                               "how each lesson ended", "ticks watched (bc's pool)"], rows)]


EXPERIMENT = register(Experiment(
    name="distractors",
    description="What irrelevant features cost: visit 2 waypoints from atoms beside d = 0, 4, 16, 64 distractor "
                "features (decoys, noise, lures correlated with the target while teaching); variant A every HFA "
                "reads them all, variant B each lesson its own features and the flat HFA all; the hierarchy, the "
                "flat HFA and bc, examples until success stays at 95% of the oracle's, per d.",
    configs=configs, run=run, report=report, rule=RULE + "\n- " + FLAT_RULE))

"""The ``classifiers`` experiment's report: an overview, then one section a part of the grid, with plots."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hitab.experiments._classifier_data import (
    CLASSIFIERS,
    DEMO_SCENARIOS,
    LOOP_SCENARIOS,
    TASKS,
    WEKA_DATASETS,
)
from hitab.experiments.report import fmt, line_plot, markdown_table, mean_ci

__all__ = ["report"]


def _cell(values: Sequence[float], digits: int = 3) -> str:
    if not values:
        return "–"
    mean, lo, hi = mean_ci(values)
    return f"{mean:.{digits}f}" if math.isnan(lo) else f"{mean:.{digits}f} ± {(hi - lo) / 2:.{digits}f}"


def _count(x: float) -> str:
    return f"{x:,.0f}" if x >= 100 else fmt(x, 3)


def _slope(points: list[tuple[float, float]]) -> float:
    xs = np.log([p[0] for p in points if p[1] > 0])
    ys = np.log([p[1] for p in points if p[1] > 0])
    return float(np.polyfit(xs, ys, 1)[0]) if xs.size >= 2 else math.nan


def report(records: list[dict[str, Any]], out: Path) -> dict[str, Any]:
    """``report.md``: one table a part, fit-time and accuracy plots; the summary holds the tables' numbers."""
    parts: dict[str, list[dict[str, Any]]] = {}
    for r in records:
        parts.setdefault(r["config"]["part"], []).append(r)
    lines = ["# Transition classifiers compared", "",
             "Every registered classifier with its defaults (the rule below). `±` is the half-width of the 95% "
             "confidence interval over seeds (Student's t); times are CPU seconds measured on a shared 2-core "
             "machine, so compare them within a column rather than across runs.", ""]
    summary: dict[str, Any] = {}
    syn = parts.get("synthetic", [])
    if syn:
        lines += _synthetic_section(syn, out, summary)
    if parts.get("weka"):
        lines += _weka_section(parts["weka"], summary)
    if parts.get("demo"):
        lines += _demo_section(parts["demo"], summary)
    if parts.get("loop"):
        lines += _loop_section(parts["loop"], summary)
    overview = _overview(summary)
    if overview:
        lines[4:4] = overview
    (out / "report.md").write_text("\n".join(lines) + "\n")
    return summary


def _overview(summary: dict[str, Any]) -> list[str]:
    """One row a classifier: what the sections below found, side by side."""
    syn = summary.get("synthetic", {})
    weka = summary.get("weka", {})
    loop = summary.get("loop", {})
    if not syn and not weka:
        return []
    rows = []
    for c in CLASSIFIERS:
        def acc(task: str, c: str = c) -> str:
            v = syn.get(task, {}).get(c, {}).get("accuracy")
            return "–" if v is None else f"{v:.3f}"
        every = [d for d in weka if all(x in weka[d] for x in (*CLASSIFIERS, "j48"))]
        w = [weka[d][c] for d in every]
        ob = syn.get("oblique", {}).get(c, {})
        lp = [f"{loop[sc][c]['success']:.2f} / {loop[sc][c]['examples']:.0f}" for sc in LOOP_SCENARIOS
              if sc in loop and c in loop[sc]]
        rows.append([c, acc("axis"), acc("oblique"), acc("sequential"), f"{np.mean(w):.3f}" if w else "–",
                     "; ".join(lp) or "–", _count(ob["size"]) if ob else "–",
                     f"{ob['fit_slope']:.2f}" if ob else "–", f"{ob['predict_1_us']:.0f}" if ob else "–",
                     f"{ob['predict_10000_us_per_agent']:.2f}" if ob else "–",
                     f"{ob['fit_peak_mb']:.1f}" if ob and ob.get("fit_peak_mb") is not None else "–"])
    j48 = [weka[d]["j48"] for d in weka if all(x in weka[d] for x in (*CLASSIFIERS, "j48"))]
    if j48:
        rows.append(["j48 (Weka)", "–", "–", "–", f"{np.mean(j48):.3f}", "–", "–", "–", "–", "–", "–"])
    loops = " and ".join(sc for sc in LOOP_SCENARIOS if sc in loop)
    return ["## Overview", "",
            "Accuracy on the synthetic tasks at the largest n (`sequential`: the turns at the junction), the mean "
            "10-fold accuracy over Weka's sample sets (those every method was run on), success / examples in the loop (" + (loops or "none run") +
            "), and on the oblique task at the largest n: model size, the log-log slope of fit time against n, "
            "predict cost for one agent and per agent among 10,000, and the traced peak memory of a fit.", "",
            markdown_table(["classifier", "axis", "oblique", "sequential", "Weka mean", "loop success / examples",
                            "size", "fit slope", "µs, 1 agent", "µs/agent at 10,000", "fit MB"], rows), ""]


def _synthetic_section(recs: list[dict[str, Any]], out: Path, summary: dict[str, Any]) -> list[str]:
    lines = ["## Synthetic transition data", ""]
    by: dict[tuple[str, int], list[dict[str, Any]]] = {}
    for r in recs:
        by.setdefault((r["config"]["task"], r["config"]["n"]), []).append(r["result"])
    summary["synthetic"] = {}
    for task in TASKS:
        sizes = sorted(n for t, n in by if t == task)
        if not sizes:
            continue
        top = sizes[-1]
        res = by[(task, top)]
        key = "turn_accuracy" if task == "sequential" else "accuracy"
        rows = []
        summary["synthetic"][task] = {}
        for name in CLASSIFIERS:
            acc = [x[name][key] for x in res]
            pts = [(float(n), float(np.mean([x[name]["fit_seconds"] for x in by[(task, n)]]))) for n in sizes]
            slope = _slope([p for p in pts if p[0] >= 200])
            mem = max(x[name]["fit_peak_bytes"] or 0 for x in res)
            jb = res[0][name]["json_bytes"]
            extra = [_cell([x[name]["accuracy"] for x in res])] if task == "sequential" else []
            rows.append([name, _cell(acc), *extra, _count(float(np.mean([x[name]["size"] for x in res]))),
                         fmt(float(np.mean([x[name]["fit_seconds"] for x in res])), 3), f"{slope:.2f}",
                         f"{np.mean([x[name]['predict_1_seconds'] for x in res]) * 1e6:.0f}",
                         f"{np.mean([x[name]['predict_10000_seconds_per_agent'] for x in res]) * 1e6:.2f}",
                         f"{mem / 1e6:.1f}", "–" if jb is None else f"{jb / 1e3:.0f}"])
            summary["synthetic"][task][name] = {
                "accuracy": float(np.mean(acc)), "fit_seconds": pts[-1][1], "fit_slope": slope,
                "predict_1_us": float(np.mean([x[name]["predict_1_seconds"] for x in res]) * 1e6),
                "predict_10000_us_per_agent": float(np.mean([x[name]["predict_10000_seconds_per_agent"] for x in res]) * 1e6),
                "size": float(np.mean([x[name]["size"] for x in res])), "fit_peak_mb": mem / 1e6}
        what = {"axis": "thresholds on a distance and an angle", "oblique": "one oblique hyperplane, 5% label noise",
                "sequential": "the turn depends on a light three ticks back"}[task]
        acc_head = "turn accuracy" if task == "sequential" else "accuracy"
        lines += [f"### {task}: {what} (n = {top}, {len(res)} seeds)", "",
                  markdown_table(["classifier", acc_head, *(["every-tick accuracy"] if task == "sequential" else []),
                                  "size", "fit s", "fit slope", "predict 1 agent µs", "µs / agent at 10,000",
                                  "fit peak MB", "JSON kB"], rows), "",
                  f"![{task} accuracy](accuracy-{task}.png) ![{task} fit time](fit-time-{task}.png)", ""]
        line_plot(out / f"accuracy-{task}.png",
                  {name: [(float(n), [x[name][key] for x in by[(task, n)]]) for n in sizes] for name in CLASSIFIERS},
                  "training examples", acc_head, f"{task}: {acc_head} against n", logx=True)
        line_plot(out / f"fit-time-{task}.png",
                  {name: [(float(n), [max(x[name]["fit_seconds"], 1e-6) for x in by[(task, n)]]) for n in sizes]
                   for name in CLASSIFIERS},
                  "training examples", "fit CPU seconds", f"{task}: fit time against n (log-log)", logx=True)
        _log_y(out / f"fit-time-{task}.png", by, task, sizes)
    lines += ["`size`: tree nodes (c45, oc1, cart), support vectors (svm), stored rows (knn), nodes of all trees "
              "(forest), parameters (hmm). `fit slope`: the slope of log fit time against log n for n ≥ 200 "
              "(1 is linear). For `sequential`, `turn accuracy` is scored at the junctions (where the answer depends "
              "on the past) and `every-tick accuracy` over every tick an agent decides.", ""]
    return lines


def _log_y(path: Path, by: dict[tuple[str, int], list[dict[str, Any]]], task: str, sizes: list[int]) -> None:
    """Redraw the fit-time plot with a logarithmic y axis too (its slope is the exponent)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.2), dpi=120)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    for name in CLASSIFIERS:
        ys = [max(float(np.mean([x[name]["fit_seconds"] for x in by[(task, n)]])), 1e-6) for n in sizes]
        ax.plot(sizes, ys, marker="o", markersize=3.5, label=name)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("training examples")
    ax.set_ylabel("fit CPU seconds (mean over seeds)")
    ax.set_title(f"{task}: fit time against n (log-log)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.savefig(path)


def _weka_section(recs: list[dict[str, Any]], summary: dict[str, Any]) -> list[str]:
    by: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in recs:
        by.setdefault((r["config"]["dataset"], r["config"]["classifier"]), []).append(r["result"])
    methods = [*CLASSIFIERS, "j48"]
    rows = []
    summary["weka"] = {}
    wins = dict.fromkeys(methods, 0)
    for d in WEKA_DATASETS:
        if not any((d, mm) in by for mm in methods):
            continue
        accs = {mm: float(np.mean([x["accuracy"] for x in by[(d, mm)]])) for mm in methods if (d, mm) in by}
        best = max(accs.values())
        for mm, a in accs.items():
            wins[mm] += a >= best - 1e-9
        rows.append([d, by[(d, "c45")][0]["rows"] if (d, "c45") in by else "",
                     *[("**" + f"{accs[mm]:.3f}" + "**") if mm in accs and accs[mm] >= best - 1e-9 else
                       (f"{accs[mm]:.3f}" if mm in accs else "–") for mm in methods]])
        summary["weka"][d] = accs
    complete = [d for d in summary["weka"] if all(mm in summary["weka"][d] for mm in methods)]
    mean_row = [f"mean over the {len(complete)} sets every method has", ""]
    for mm in methods:
        vals = [summary["weka"][d][mm] for d in complete]
        mean_row.append(f"{np.mean(vals):.3f}" if vals else "–")
    rows.append(mean_row)
    rows.append(["best on", "", *[str(wins[mm]) for mm in methods]])
    size_rows = []
    for d in summary["weka"]:
        size_rows.append([d, *[fmt(float(np.mean([x["size"] for x in by[(d, mm)]])), 4) if (d, mm) in by and
                               by[(d, mm)][0].get("size") is not None else "–" for mm in methods],
                          *[fmt(float(np.mean([x["fit_seconds"] for x in by[(d, mm)]])), 3) if (d, mm) in by else "–"
                            for mm in ("c45", "oc1", "hmm")]])
    return ["## Weka's sample data sets (10-fold cross-validation)", "",
            "Mean test accuracy over the folds, averaged over seeds; the best of each row in bold. `j48` is Weka's "
            "own J48 with its own folds (the same seed count), the reference for `c45`, which builds J48's trees.", "",
            markdown_table(["data set", "rows", *methods], rows), "",
            "Model size (as in the synthetic tables; J48's 'size of the tree' on all rows) and mean fit CPU seconds "
            "a fold:", "",
            markdown_table(["data set", *[f"{mm} size" for mm in methods], "c45 fit s", "oc1 fit s", "hmm fit s"],
                           size_rows), ""]


def _demo_section(recs: list[dict[str, Any]], summary: dict[str, Any]) -> list[str]:
    rows = []
    summary["demo"] = {}
    for sc in DEMO_SCENARIOS:
        rs = [r["result"] for r in recs if r["config"]["scenario"] == sc]
        if not rs:
            continue
        for frac in ("0.5", "1.0"):
            per: dict[str, list[float]] = {c: [] for c in CLASSIFIERS}
            ns = []
            for r in rs:
                for ds in r["datasets"].values():
                    ns.append(ds["n"])
                    for c in CLASSIFIERS:
                        per[c].append(ds[frac][c])
            if not ns:
                continue
            best = max(np.mean(v) for v in per.values())
            rows.append([sc, frac, f"{len(ns)} ({int(np.median(ns))})",
                         *[("**" + _cell(per[c]) + "**") if np.mean(per[c]) >= best - 1e-9 else _cell(per[c])
                           for c in CLASSIFIERS]])
            summary["demo"].setdefault(sc, {})[frac] = {c: float(np.mean(per[c])) for c in CLASSIFIERS}
    return ["## Demonstration data (what a scripted demonstrator records)", "",
            "One data set per (HFA, state) with at least 6 examples and 2 next states, from the demonstrator "
            "teaching the scenario's curriculum with C4.5 in the loop (4 ticks of history recorded). Accuracy by "
            "k-fold cross-validation (k = min(5, n)) trained on half or all of each training fold, averaged over "
            "the data sets and seeds (± over them).", "",
            markdown_table(["scenario", "share of fold", "data sets (median n)", *CLASSIFIERS], rows), ""]


def _loop_section(recs: list[dict[str, Any]], summary: dict[str, Any]) -> list[str]:
    rows = []
    summary["loop"] = {}
    for sc in LOOP_SCENARIOS:
        for c in CLASSIFIERS:
            rs = [r["result"] for r in recs if r["config"]["scenario"] == sc and r["config"]["classifier"] == c]
            if not rs:
                continue
            rows.append([sc, c, _cell([r["success_rate"] for r in rs]), _cell([float(r["examples"]) for r in rs], 1),
                         fmt(float(np.mean([r["cpu_seconds"] for r in rs])), 3), len(rs)])
            summary["loop"].setdefault(sc, {})[c] = {"success": float(np.mean([r["success_rate"] for r in rs])),
                                                    "examples": float(np.mean([r["examples"] for r in rs]))}
    return ["## In the loop: each classifier learning every state while the demonstrator teaches", "",
            "The scenario's scripted demonstrator (its default settings: `hitab demo`'s) teaches the curriculum "
            "with the classifier learning every state, corrects until clean, then 50 fresh episodes are judged.", "",
            markdown_table(["scenario", "classifier", "success", "examples", "CPU s (teach + judge)", "seeds"], rows),
            ""]

"""``library-reuse``: the examples a task costs when the library already holds what earlier tasks taught.

The five tasks of ``hitab.scenarios.reuse`` (deposit, forage, search, guard,
safe_forage) share ``goto``, ``explore``, ``flee``, ``load`` and ``unload``.
Per seed, one project is taught the tasks in that order (a chain); task N
is taught with the library of tasks 1..N-1 already in it, and only its new
lessons are taught. The *marginal* examples of task N are those recorded
while it was taught. Two chains:

* ``marginal``: reused HFAs are frozen: the demonstrator judges only the
  new lessons' HFAs, so no correction lands in a reused one;
* ``marginal-correctable``: the demonstrator judges every level, reused
  HFAs included (corrections at the level at fault land in them, and they
  are checked again where the new lesson enters them); the examples that
  landed in reused HFAs are counted.

Against them, per task: ``from-scratch`` (the hierarchy, every lesson of the
task taught in a new project, ``sample_efficiency_v2.run_on``), ``flat``
(the flat HFA of the task by ``FLAT_RULE``, in a new project) with ``bc``,
and ``flat-warm`` with ``bc-warm``: a chain of flat HFAs, each starting from
the examples the previous task's flat HFA ended with (``WARM_RULE``).

Every point is read as ``sample-efficiency-v2`` reads it
(``hitab.experiments.measure``): success on held-out worlds as a share of
the composed oracle's on the same worlds; per seed the budget from which it
stays >= 0.95; per method and task the median with a bootstrap interval;
per task the paired ratio from-scratch / marginal.
"""

from __future__ import annotations

import contextlib
import tempfile
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from hitab.errors import ExperimentError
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
from hitab.experiments.report import fmt, line_plot, markdown_table, mean_ci
from hitab.model.examples import ExampleKind
from hitab.scenarios.flat import FLAT_RULE
from hitab.teach.demonstrator import Demonstrator

__all__ = ["BUDGETS", "CHAINS", "EXPERIMENT", "METHODS", "RUNS", "TASK_NUMBERS", "WARM_RULE", "carry", "configs",
           "report", "run"]

TASK_NUMBERS = (1, 2, 3, 4, 5)
CHAINS = ("marginal", "marginal-correctable", "flat-warm")
"""Runs that teach every task of a seed in one chain (one record a seed)."""
PER_TASK = ("oracle", "from-scratch", "flat")
"""Runs of one task (one record a task and seed)."""
RUNS = (*PER_TASK, *CHAINS)
METHODS = ("marginal", "marginal-correctable", "from-scratch", "flat", "flat-warm", "bc", "bc-warm")
"""What the report reads: ``bc`` comes with ``flat``, ``bc-warm`` with ``flat-warm`` (on labelled ticks)."""
SEEDS = 3
"""Seeds of the runs the verdict reads (the oracle, both chains, from scratch) in the full grid."""
FLAT_SEEDS = 1
"""Seeds of the flat baselines (flat, flat-warm) in the full grid: they cost three times the rest."""
WORLDS = 10
"""Held-out world seeds a point is judged on, one episode each."""
ROUNDS = 150
"""Test-and-correct rounds a teaching may take in all: one task's teaching, over all its lessons taught."""
TICKS = 60_000
"""Ticks a teaching may watch in all (one task's; a person's 100 minutes at 10 ticks a second)."""
BUDGETS = GRID
"""The √2 grid 4, 6, 8, 11, ..., 2048."""
LESSON_BUDGET = 1_000_000

WARM_RULE = (
    "Warm start of the flat baselines, fixed before any run: the flat HFA of task N (its own HFA by FLAT_RULE) "
    "starts from the examples the flat HFA of task N-1 ended with (those it carried included), keeping every "
    "example whose from- and to-states are both states of task N's flat HFA and which shares at least one "
    "feature column with it; a column of task N it lacks is missing (NaN), as when an HFA gains a feature. bc-warm "
    "likewise starts from the labelled ticks of task N-1's bc pool whose label is a state of task N's flat HFA. "
    "Carried examples and ticks are not counted on either axis: only what task N's teaching records is."
)

RULE = f"""\
Registered in docs/experiments/PROTOCOLS.md before any full run:
- Tasks 1-5 of `hitab.scenarios.reuse` (deposit, forage, search, guard, safe_forage) from atoms, taught by the
  scripted `Demonstrator` with the teaching protocol's defaults; no demonstrator errors.
- marginal: per seed one project, tasks in order; task N's new lessons only (sequential, the budget cut wherever it
  falls), the library holding what tasks 1..N-1 taught; reused HFAs frozen (not judged, never corrected).
- marginal-correctable: the same chain with every level judged, reused HFAs included; examples recorded in reused
  HFAs during task N are counted (and are part of its marginal examples).
- from-scratch: task N's whole curriculum in a new project (as `sample-efficiency-v2`'s `hierarchical`).
- flat / bc: the flat HFA of task N by FLAT_RULE with the settled oracle's labels, in a new project; bc on the
  ticks it watched. flat-warm / bc-warm: the chain of flat HFAs by WARM_RULE.
- Caps per task's teaching, in total: {ROUNDS} rounds and {TICKS:,} watched ticks.
- Budgets on the √2 grid {BUDGETS[0]}..{BUDGETS[-1]}; success on {WORLDS} held-out worlds (one episode each)
  as a share of the composed oracle's on the same worlds; per seed the smallest budget from which it stays
  >= {LEVEL} ("never": {NEVER}); per method and task the median over seeds with a 95% bootstrap interval
  ({RESAMPLES} resamples); per task the paired ratio from-scratch / marginal.
- Verdict per task N >= 2: the library paid off when the interval of from-scratch / marginal lies above 1, it did
  not when it lies below 1, not decided otherwise (task 1 has nothing to reuse: its ratio is a check)."""


def configs(options: Options) -> list[dict[str, Any]]:
    """The oracle and the per-task runs per (task, seed), and the chains per seed; ``--quick``: tasks 1-2, 1 seed.

    The runs behind the verdict come first for every seed, the flat baselines after them."""
    tasks, budgets, seeds = ((1, 2), BUDGETS[2:11:2], options.seeds_or(1)) if options.quick else (
        TASK_NUMBERS, BUDGETS, options.seeds_or(SEEDS))
    flat_seeds = seeds if options.seeds is not None or options.quick else min(seeds, FLAT_SEEDS)
    base = {"errors": "novice" if options.novice else "none", "budgets": list(budgets), "episodes": WORLDS,
            "worlds": WORLDS, "rounds": ROUNDS, "ticks": TICKS}
    out: list[dict[str, Any]] = []
    # What the verdict reads first, seed by seed (the oracle, both chains, from scratch); then the flat
    # baselines, which cost the most: a grid stopped part way holds the verdict's runs of every seed.
    for s in range(seeds):
        out += [{"method": "oracle", "task": n, "seed": s, **base} for n in tasks]
        out.append({"method": "marginal", "tasks": list(tasks), "seed": s, **base})
        out += [{"method": "from-scratch", "task": n, "seed": s, **base} for n in tasks]
        out.append({"method": "marginal-correctable", "tasks": list(tasks), "seed": s, **base})
    for s in range(flat_seeds):
        out += [{"method": "flat", "task": n, "seed": s, **base} for n in tasks]
        out.append({"method": "flat-warm", "tasks": list(tasks), "seed": s, **base})
    return out


def run(config: dict[str, Any]) -> dict[str, Any]:
    """One run: a task's oracle, from-scratch or flat teaching, or one seed's chain of tasks."""
    from hitab.experiments.sample_efficiency_v2 import run_on
    from hitab.scenarios.flat import flat_lesson
    from hitab.scenarios.reuse import ReuseScenario

    t0 = time.process_time()
    method = check_run(config, RUNS)
    if method in CHAINS:
        tasks = [int(n) for n in config["tasks"]]
        if tasks != list(range(1, len(tasks) + 1)) or len(tasks) > len(TASK_NUMBERS):
            raise ExperimentError(f"a chain teaches tasks 1, 2, ... in order. Got tasks={config['tasks']!r}.")
        out = _flat_chain(config, tasks) if method == "flat-warm" else _chain(config, tasks,
                                                                              frozen=method == "marginal")
        out["cpu_seconds"] = round(time.process_time() - t0, 2)
        return out
    sc = ReuseScenario(task=int(config["task"]))
    conf = {**config, "method": {"from-scratch": "hierarchical"}.get(method, method)}
    return run_on(sc, conf, flat_lesson(sc, settle=True) if method == "flat" else None, started=t0)


# ---------------------------------------------------------------------------------------------------- the chains


@dataclass(kw_only=True)
class _Reusing(Demonstrator):
    """The demonstrator of one task of a chain: judges ``judged`` lessons' HFAs (None: every lesson of the task)."""

    judged: tuple[str, ...] | None = None

    def lessons(self) -> Sequence[Any]:
        every = tuple(self.scenario.curriculum)
        return every if self.judged is None else tuple(les for les in every if les.name in self.judged)


def _chain(config: Mapping[str, Any], tasks: Sequence[int], *, frozen: bool) -> dict[str, Any]:
    """One project taught tasks ``tasks`` in order, each task's new lessons only; every task judged at every budget."""
    from hitab.scenarios.reuse import ReuseScenario
    from hitab.store.project import Project
    from hitab.teach.session import Session

    seed = int(config["seed"])
    out: dict[str, Any] = {}
    first = ReuseScenario(task=tasks[0])
    with tempfile.TemporaryDirectory(prefix="hitab-reuse-") as tmp:
        session = Session(Project.open(Path(tmp) / "run.hitab"), first.make_world(seed), basics=first.library(),
                          seed=seed)
        taught: set[str] = set()
        for n in tasks:
            sc = ReuseScenario(task=n)
            out[str(n)] = _teach_task(session, sc, config, taught, frozen=frozen)
            taught |= {les.name for les in sc.curriculum if les.name in session.library}
        session.close()
    return {"tasks": out}


def _teach_task(session: Any, sc: Any, config: Mapping[str, Any], taught: set[str], *, frozen: bool
                ) -> dict[str, Any]:
    """Teach ``sc``'s lessons not in ``taught`` in ``session``, marking every budget; judge it at each."""
    from hitab.experiments.sample_efficiency_v2 import Capped, Caps, point
    from hitab.teach.demonstrator import ErrorModel, Tally

    seed = int(config["seed"])
    budgets = sorted(int(b) for b in config["budgets"])
    new = [les for les in sc.curriculum if les.name not in taught]
    reused = [les.name for les in sc.curriculum if les.name in taught]
    names = [les.name for les in sc.curriculum]
    start = max((e.id or 0 for n in names if n in session.library for e in session.project.examples(n)), default=0)
    caps = Caps(int(config["rounds"]), int(config["ticks"]))
    at: dict[int, dict[str, Any]] = {}

    def present() -> list[str]:
        return [n for n in names if n in session.library]

    def mark(tally: Tally) -> None:
        if tally.examples in budgets:
            ids = [e.id or 0 for n in present() for e in session.project.examples(n)]
            at[tally.examples] = {"id": max(ids, default=0), "ticks": tally.ticks, "presses": tally.presses,
                                  "lessons": present()}

    teacher = _Reusing(sc, seed=seed, budget=LESSON_BUDGET, total_budget=budgets[-1], rounds=int(config["rounds"]),
                       errors=ErrorModel.named(str(config["errors"])), share=False, on_example=mark, progress=caps,
                       judged=tuple(les.name for les in new) if frozen else None)
    caps.teacher = teacher
    results: list[Any] = []
    with contextlib.suppress(Capped):
        for lesson in new:
            if teacher.tally.examples >= budgets[-1]:
                break
            results.append(teacher.teach_lesson(session, lesson))
    examples = {n: session.project.examples(n) for n in present()}
    final = {"id": max((e.id or 0 for exs in examples.values() for e in exs), default=0),
             "ticks": teacher.tally.ticks, "presses": teacher.tally.presses, "lessons": present()}
    used = teacher.tally.examples
    t = {"examples": examples}
    judged: dict[str, float] = {}
    points: dict[str, dict[str, Any]] = {}
    for b in budgets:
        m = at[b] if b < used else final
        points[str(b)] = {"success": point(sc, config, t, m, sc.task, judged), "examples": min(b, used),
                          "ticks": m["ticks"], "presses": m["presses"], "saturated": b > used}
    landed = [e for n in reused for e in examples.get(n, []) if (e.id or 0) > start]
    stopped = {r.hfa: (None if r.stopped is None else str(r.stopped.value)) for r in results}
    return {"points": points, "used": used, "capped": caps.hit, "rounds": caps.done, "stopped": stopped,
            "new": [les.name for les in new], "reused": reused, "judged": len(judged),
            "reused_examples": len([e for e in landed if e.kind is not ExampleKind.DEFAULT]),
            "reused_corrections": len([e for e in landed if e.kind is ExampleKind.CORRECTION])}


def carry(examples: Sequence[Any], hfa: Any, columns: Sequence[str]) -> list[Any]:
    """The examples of an earlier flat HFA that ``WARM_RULE`` carries into the flat HFA ``hfa`` (renamed to it).

    ``columns``: the feature columns ``hfa`` reads.
    """
    states, cols = set(hfa.state_names), set(columns)
    out = []
    for e in examples:
        if e.from_state not in states or e.to_state not in states or not cols & set(e.features):
            continue
        out.append(replace(e, hfa=hfa.name, id=None, lesson=None, pair=None))
    return out


def _flat_chain(config: Mapping[str, Any], tasks: Sequence[int]) -> dict[str, Any]:
    """The flat HFAs of tasks ``tasks`` in order, each warm-started from the previous one by ``WARM_RULE``."""
    from hitab.experiments.sample_efficiency_v2 import run_on
    from hitab.learn.trainer import column_kinds
    from hitab.scenarios.flat import flat_lesson
    from hitab.scenarios.reuse import ReuseScenario

    out: dict[str, Any] = {}
    pool: list[Any] = []
    rows: tuple[list[Any], list[str]] = ([], [])
    for n in tasks:
        sc = ReuseScenario(task=n)
        les = flat_lesson(sc, settle=True)
        states = set(les.hfa.state_names)
        carried = carry(pool, les.hfa, column_kinds(sc.library(), les.hfa)[0])
        keep = [i for i, lab in enumerate(rows[1]) if lab in states]
        kept: dict[str, Any] = {}
        res = run_on(sc, {**config, "method": "flat"}, les, carried=carried,
                     carried_rows=([rows[0][i] for i in keep], [rows[1][i] for i in keep]), kept=kept)
        res.pop("cpu_seconds", None)
        res["carried"] = len(carried)
        out[str(n)] = res
        pool = list(kept["examples"].get(les.hfa.name, []))
        rows = (list(kept["rows"]), list(kept["labels"]))
    return {"tasks": out}


# ---------------------------------------------------------------------------------------------------- the report


def _curves(records: Sequence[Mapping[str, Any]]) -> tuple[dict[str, dict[int, dict[int, dict[int, float]]]],
                                                           dict[int, dict[int, float]]]:
    """method -> task -> seed -> budget -> relative success; and task -> seed -> oracle success."""
    oracle: dict[int, dict[int, float]] = {}
    for r in records:
        if r["config"]["method"] == "oracle":
            oracle.setdefault(int(r["config"]["task"]), {})[int(r["config"]["seed"])] = float(r["result"]["oracle"])
    out: dict[str, dict[int, dict[int, dict[int, float]]]] = {}

    def add(method: str, n: int, seed: int, pts: Mapping[str, Any]) -> None:
        if seed not in oracle.get(n, {}):
            return  # read against its oracle run only
        out.setdefault(method, {}).setdefault(n, {})[seed] = {
            int(b): relative(float(p["success"]), oracle[n][seed]) for b, p in pts.items()}

    for r in records:
        c, res = r["config"], r["result"]
        m, seed = c["method"], int(c["seed"])
        if m == "oracle":
            continue
        per = res["tasks"] if m in CHAINS else {str(c["task"]): res}
        for n, tr in per.items():
            add(m, int(n), seed, tr["points"])
            if "bc" in tr:
                add("bc-warm" if m == "flat-warm" else "bc", int(n), seed, tr["bc"])
    return out, oracle


def report(records: list[dict[str, Any]], out: Path) -> dict[str, Any]:
    """``report.md``, ``reuse.png`` and the summary: per task N, ``marginal`` and ``from_scratch`` examples."""
    curves, oracle = _curves(records)
    per_seed = {m: {n: {s: stays_from(c) for s, c in seeds.items()} for n, seeds in tasks.items()}
                for m, tasks in curves.items()}
    ns = sorted({n for tasks in per_seed.values() for n in tasks})
    summary: dict[str, Any] = {"tasks": {}}
    rows, verdicts = [], []
    for n in ns:
        s: dict[str, Any] = {"oracle_success": float(np.mean(list(oracle[n].values()))) if n in oracle else None}
        for m in METHODS:
            if n in per_seed.get(m, {}):
                s[m.replace("-", "_")] = headline(list(per_seed[m][n].values())).as_dict()
        ratio = (paired_ratio(per_seed["from-scratch"][n], per_seed["marginal"][n]).as_dict()
                 if n in per_seed.get("from-scratch", {}) and n in per_seed.get("marginal", {}) else None)
        s["ratio_from_scratch_to_marginal"] = ratio
        s["reused_corrections"] = _landed(records, n)
        s["verdict"] = _verdict(n, ratio)
        summary["tasks"][str(n)] = s
        verdicts.append(f"- **task {n}:** {s['verdict']}.")
        rows.append([n, *(headline_text(s.get(m.replace("-", "_"))) for m in METHODS), ratio_text(ratio),
                     fmt(s["oracle_success"], 3)])
    _plot(out / "reuse.png", summary, ns)
    curve_lines = _curve_plots(out, curves, ns)
    cpu = sum(float(r["result"].get("cpu_seconds", 0.0)) for r in records)
    seeds = sorted({int(r["config"]["seed"]) for r in records})
    from hitab.scenarios.reuse import TASKS, new_lessons, reused_lessons

    tasks_table = markdown_table(["N", "task", "new lessons", "reused"],
                                 [[n, TASKS[n - 1], ", ".join(new_lessons(n)), ", ".join(reused_lessons(n)) or "–"]
                                  for n in ns])
    lines = ["# Library reuse: the examples a task costs when the library holds what earlier tasks taught", "",
             tasks_table, "",
             f"Each cell: the median over seeds of the smallest budget from which success stays >= {LEVEL} of the "
             f"composed oracle's on the same held-out worlds, with its 95% bootstrap interval (\"never\": not within "
             f"the grid, counted as {NEVER}). marginal: examples recorded while task N was taught with the library "
             f"of tasks 1..N-1 (reused HFAs frozen); marginal-correctable: the same with reused HFAs open to "
             f"corrections; bc and bc-warm on their own axis, labelled ticks.", "",
             markdown_table(["N", *METHODS, "from-scratch / marginal", "oracle success"], rows), "",
             "**Verdict** (per task, from the paired ratio from-scratch / marginal):", "", *verdicts, "",
             "![reuse](reuse.png)", "",
             f"{len(records)} runs (seeds {', '.join(map(str, seeds))}), {cpu / 60:.1f} CPU-minutes in all.", "",
             *curve_lines, *_teaching_lines(records), "", "## Rules", "", RULE, "", f"> {FLAT_RULE}", "", f"> {WARM_RULE}", ""]
    (out / "report.md").write_text("\n".join(lines))
    return summary


def _landed(records: Sequence[Mapping[str, Any]], n: int) -> dict[str, Any] | None:
    """Examples (and corrections) that landed in reused HFAs while task ``n`` was taught, chain by chain."""
    got = [(r["result"]["tasks"][str(n)]["reused_examples"], r["result"]["tasks"][str(n)]["reused_corrections"])
           for r in records if r["config"]["method"] == "marginal-correctable" and str(n) in r["result"]["tasks"]]
    if not got:
        return None
    return {"examples": [g[0] for g in got], "corrections": [g[1] for g in got],
            "mean_corrections": float(np.mean([g[1] for g in got]))}


def _verdict(n: int, r: Mapping[str, Any] | None) -> str:
    if r is None or r["median"] is None:
        return "not decided (no seed where either got there)"
    lo, hi = r["interval"]
    span = f"from-scratch / marginal = {r['median']:.3g} [{lo:.3g}, {hi:.3g}] over {r['seeds']} seeds"
    if n == 1:
        return f"nothing to reuse (a check: both teach the same lessons), {span}"
    if r["seeds"] < 2:
        return f"not decided (one seed: no interval to read), {span}"
    if lo > 1:
        return f"the library paid off (fewer examples with it), {span}"
    if hi < 1:
        return f"the library did not pay off (more examples with it), {span}"
    return f"not decided (the interval contains 1), {span}"


def _plot(path: Path, summary: Mapping[str, Any], ns: Sequence[int]) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import ScalarFormatter

    fig = Figure(figsize=(6.8, 4.2), dpi=120)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    shown = [m for m in METHODS if not m.startswith("bc")]
    width = 0.8 / len(shown)
    for i, m in enumerate(shown):
        key = m.replace("-", "_")
        pts = [(n, summary["tasks"][str(n)][key]) for n in ns if key in summary["tasks"][str(n)]]
        if not pts:
            continue
        xs = [n - 0.4 + width * (i + 0.5) for n, _ in pts]
        med = [float(NEVER if h["median"] is None else h["median"]) for _, h in pts]
        lo = [float(NEVER if h["interval"][0] is None else h["interval"][0]) for _, h in pts]
        hi = [float(NEVER if h["interval"][1] is None else h["interval"][1]) for _, h in pts]
        ax.errorbar(xs, med, yerr=[np.subtract(med, lo), np.subtract(hi, med)], fmt="o", markersize=4, capsize=3,
                    label=m)
    ax.axhline(NEVER, color="0.5", linestyle=":", linewidth=1)
    ax.set_yscale("log", base=2)
    ax.yaxis.set_major_formatter(ScalarFormatter())
    ax.set_xticks(list(ns))
    ax.set_xlabel("task N (the library holds what tasks 1..N-1 taught)")
    ax.set_ylabel(f"examples until success stays at {LEVEL:.0%} of the oracle's")
    ax.set_title("library reuse: marginal examples against teaching from scratch")
    ax.grid(True, alpha=0.3)
    ax.legend(frameon=False, fontsize="x-small")
    ax.text(1.0, -0.16, "median over seeds with its 95% bootstrap interval; dotted: never within the grid",
            transform=ax.transAxes, ha="right", va="top", fontsize="x-small", color="0.4")
    fig.tight_layout()
    fig.savefig(path)


def _curve_plots(out: Path, curves: Mapping[str, Mapping[int, Mapping[int, Mapping[int, float]]]],
                 ns: Sequence[int]) -> list[str]:
    """A plot per task of mean relative success against budget, with 95% bands; the report's lines for them."""
    lines = []
    for n in ns:
        series: dict[str, list[tuple[float, list[float]]]] = {}
        rows = []
        budgets = sorted({b for m in curves.values() for c in m.get(n, {}).values() for b in c})
        for b in budgets:
            row: list[Any] = [b]
            for m in METHODS:
                vals = [0.0 if np.isnan(c[b]) else c[b] for c in curves.get(m, {}).get(n, {}).values() if b in c]
                if vals and not m.startswith("bc"):
                    series.setdefault(m, []).append((b, vals))
                if vals:
                    mean, lo, hi = mean_ci(vals)
                    row.append(f"{mean:.2f}" if np.isnan(lo) else f"{mean:.2f} [{max(lo, 0):.2f}, {hi:.2f}]")
                else:
                    row.append(None)
            rows.append(row)
        if series:
            line_plot(out / f"task{n}.png", series, "budget of examples (marginal: recorded for this task)",
                      "success / the oracle's (held-out worlds)", f"task {n}", logx=True)
        lines += [f"### Task {n}", "", f"![task {n}](task{n}.png)", "",
                  "Mean relative success over seeds at each budget (bc: labelled ticks), 95% t-interval:", "",
                  markdown_table(["budget", *METHODS], rows), ""]
    return lines


def _teaching_lines(records: Sequence[Mapping[str, Any]]) -> list[str]:
    rows = []
    for r in records:
        c, res = r["config"], r["result"]
        if c["method"] in ("marginal", "marginal-correctable"):
            for n, tr in res["tasks"].items():
                rows.append([n, c["method"], c["seed"], tr["used"], tr["rounds"], tr["capped"] or "–",
                             ", ".join(f"{h}: {s}" for h, s in tr["stopped"].items()) or "–",
                             tr["reused_corrections"]])
        elif c["method"] in ("from-scratch", "flat"):
            t = res["teachings"][0]
            rows.append([c["task"], c["method"], c["seed"], t["used"], t["rounds"], t["capped"] or "–",
                         ", ".join(f"{h}: {s}" for h, s in t["stopped"].items()) or "–", "–"])
        elif c["method"] == "flat-warm":
            for n, tr in res["tasks"].items():
                t = tr["teachings"][0]
                rows.append([n, f"flat-warm ({tr['carried']} carried)", c["seed"], t["used"], t["rounds"],
                             t["capped"] or "–", ", ".join(f"{h}: {s}" for h, s in t["stopped"].items()) or "–", "–"])
    return ["## Teachings", "", markdown_table(["task", "method", "seed", "examples", "rounds", "cap reached",
                                               "how each lesson ended", "corrections landed in reused HFAs"], rows)]


EXPERIMENT = register(Experiment(
    name="library-reuse",
    description="Does a behaviour library pay off? Five tasks sharing goto, explore, flee, load and unload, "
                "taught in order into one project: the marginal examples of task N with the library of tasks "
                "1..N-1 (reused HFAs frozen, or open to corrections, counted) against teaching task N from scratch, "
                "the flat HFA and bc, cold and warm-started from the previous task's examples.",
    configs=configs, run=run, report=report, rule=RULE + "\n- " + FLAT_RULE + "\n- " + WARM_RULE))

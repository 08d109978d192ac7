"""``swarm-scale``: swarm foraging taught bottom-up at the four published sizes, against the hand-coded swarm.

Each run is one (hierarchy, seed): the scripted demonstrator teaches the
hierarchy's whole curriculum through ``Session`` (foragers, then every
level of coordinators), with the seed; then the learned swarm and the
hand-coded swarm each run on the same fresh field for the hierarchy's
ticks. A run returns the examples each HFA and each level took, and both
swarms' boxes and weight collected over time.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from hitab.experiments.registry import Experiment, Options, register
from hitab.experiments.report import line_plot, markdown_table, mean_ci

__all__ = ["EXPERIMENT", "HIERARCHY_NAMES", "RULE", "SEEDS", "configs", "race", "report", "run"]

HIERARCHY_NAMES = ("L1", "L2", "L3", "L4")
SEEDS = {"L1": 3, "L2": 3, "L3": 2, "L4": 2}
EVERY = 100

RULE = """\
The hand-coded swarm is fixed in code before any run (`hitab.scenarios.swarm_baseline`, its docstring
states the rule): attached foragers pull their box home, free foragers head for the box their group is called
to, else for the nearest box in sight (and grip it), else wander; the top coordinators lend and give back
foragers by the same swap rule as the trained ones. It is not tuned per hierarchy or per seed. The learned
swarm runs only learned C4.5 transitions (no hand rules) taught by the scripted demonstrator with its default
settings. Both run on the same field (seed 1,000,000 + seed) for the same ticks."""


def configs(options: Options) -> list[dict[str, Any]]:
    """The grid: hierarchy x seed (``--quick``: L1 and L2, one seed, 1,500 ticks)."""
    if options.quick:
        return [{"hierarchy": h, "seed": 0, "ticks": 1500} for h in ("L1", "L2")]
    # Seed by seed, the biggest swarm first: the longest runs start first, and an interrupted grid has every
    # hierarchy's first seeds.
    seeds = {h: options.seeds_or(SEEDS[h]) for h in HIERARCHY_NAMES}
    return [{"hierarchy": h, "seed": s, "ticks": None}
            for s in range(max(seeds.values())) for h in reversed(HIERARCHY_NAMES) if s < seeds[h]]


def run(config: dict[str, Any]) -> dict[str, Any]:
    """Teach hierarchy ``config["hierarchy"]`` with ``config["seed"]`` under ``CLASSIC``, then race the two swarms."""
    from hitab.teach.demonstrator import CLASSIC

    return race(config, CLASSIC)


def race(config: Mapping[str, Any], demonstrator: Mapping[str, Any]) -> dict[str, Any]:
    """Teach the config's hierarchy with the ``Demonstrator`` settings ``demonstrator``, then race the two swarms.

    ``run`` passes ``CLASSIC``; ``swarm_scale_v2`` the teaching protocol's defaults (no settings).
    """
    import tempfile

    from hitab.scenarios.swarm_baseline import run_baseline
    from hitab.teach.swarm_demo import teach_swarm

    h = str(config["hierarchy"])
    if h not in HIERARCHY_NAMES:
        raise ValueError(f"unknown hierarchy {h!r}; expected one of {', '.join(HIERARCHY_NAMES)}")
    seed = int(config["seed"])
    with tempfile.TemporaryDirectory(prefix="hitab-swarm-scale-") as tmp:
        session, counts, sc = teach_swarm(h, seed=seed, project=Path(tmp) / "swarm.hitab", **demonstrator)
        ticks = int(config.get("ticks") or sc.max_ticks)
        field = 1_000_000 + seed
        learned = sc.run(session.library, field, ticks=ticks, every=EVERY)
        session.close()
    hand = run_baseline(h, field, ticks=ticks, every=EVERY)
    return {
        "examples": counts["examples"], "examples_per_level": counts["examples_per_level"],
        "per_hfa": {k: v["examples"] for k, v in counts["per_hfa"].items()}, "all_learned": counts["all_learned"],
        "ticks": learned["ticks"], "learned_boxes": learned["boxes"], "learned_weight": learned["weight"],
        "hand_boxes": hand["boxes"], "hand_weight": hand["weight"],
        "learned_delivered": learned["delivered"], "hand_delivered": hand["delivered"],
    }


def _cell(values: list[float], digits: int = 1) -> str:
    m, lo, hi = mean_ci(values)
    return f"{m:.{digits}f}" if np.isnan(lo) else f"{m:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def report(records: list[dict[str, Any]], out: Path, *, title: str = "swarm-scale",
           verdicts: Callable[[Mapping[str, Any]], list[str]] | None = None) -> dict[str, Any]:
    """``report.md``: examples per level and boxes against the hand-coded swarm per hierarchy; one plot each.

    ``title`` and ``verdicts`` (a hierarchy's summary -> more lines of its verdict): what another run of this
    grid (``swarm_scale_v2``) reports differently.
    """
    by: dict[str, list[dict[str, Any]]] = {}
    for r in records:
        by.setdefault(r["config"]["hierarchy"], []).append(r["result"])
    lines = [f"# {title}: swarm foraging taught bottom-up, four published sizes, against a hand-coded swarm", "",
             "Each run teaches the whole curriculum with one seed and races the learned swarm against the "
             "hand-coded one on the same fresh field. Cells are means over seeds with 95% Student-t intervals "
             "(none with a single seed). The goals: fewer than 100 examples in all; the learned swarm collects "
             "at least 90% of the hand-coded swarm's boxes.", ""]
    rows: list[list[Any]] = []
    summary: dict[str, Any] = {}
    for h in [x for x in HIERARCHY_NAMES if x in by]:
        res = by[h]
        levels = sorted({k for r in res for k in r["examples_per_level"]})
        per_level = {k: [float(r["examples_per_level"].get(k, 0)) for r in res] for k in levels}
        ratio = [r["learned_boxes"][-1] / r["hand_boxes"][-1] if r["hand_boxes"][-1] else float("nan") for r in res]
        total = [float(r["examples"]) for r in res]
        lb = [float(r["learned_boxes"][-1]) for r in res]
        hb = [float(r["hand_boxes"][-1]) for r in res]
        lw = [float(r["learned_weight"][-1]) for r in res]
        hw = [float(r["hand_weight"][-1]) for r in res]
        rows.append([h, len(res), res[0]["ticks"][-1], _cell(total), "; ".join(f"{k}: {_cell(v)}" for k, v in
                                                                          per_level.items()),
                     _cell(lb), _cell(hb), _cell(ratio, 2), _cell(lw, 0), _cell(hw, 0),
                     sum(bool(r["all_learned"]) for r in res)])
        summary[h] = {
            "runs": len(res), "examples": mean_ci(total)[0], "examples_ci": list(mean_ci(total)[1:]),
            "examples_per_level": {k: mean_ci(v)[0] for k, v in per_level.items()},
            "learned_boxes": mean_ci(lb)[0], "hand_boxes": mean_ci(hb)[0], "boxes_ratio": mean_ci(ratio)[0],
            "boxes_ratio_ci": list(mean_ci(ratio)[1:]), "learned_weight": mean_ci(lw)[0],
            "hand_weight": mean_ci(hw)[0], "under_100_examples": all(t < 100 for t in total),
            "ratio_at_least_0_9": all(x >= 0.9 for x in ratio),
        }
        t = res[0]["ticks"]
        series = {
            "learned (HiTAB)": [(float(x), [float(r["learned_boxes"][i]) for r in res]) for i, x in enumerate(t)],
            "hand-coded": [(float(x), [float(r["hand_boxes"][i]) for r in res]) for i, x in enumerate(t)],
        }
        line_plot(out / f"boxes-{h}.png", series, "tick", "boxes collected", f"swarm-forage {h}: boxes over time")
        wseries = {
            "learned (HiTAB)": [(float(x), [float(r["learned_weight"][i]) for r in res]) for i, x in enumerate(t)],
            "hand-coded": [(float(x), [float(r["hand_weight"][i]) for r in res]) for i, x in enumerate(t)],
        }
        line_plot(out / f"weight-{h}.png", wseries, "tick", "weight collected (foragers needed)",
                  f"swarm-forage {h}: weight over time")
    lines += [markdown_table(["hierarchy", "seeds", "ticks", "examples", "examples per level", "learned boxes",
                              "hand-coded boxes", "learned / hand-coded", "learned weight", "hand-coded weight",
                              "runs with every HFA learned"], rows), ""]
    for h in summary:
        s = summary[h]
        verdict = []
        verdict.append("fewer than 100 examples in every run" if s["under_100_examples"]
                       else "**100 or more examples in some run: the goal was not met**")
        verdict.append("at least 90% of the hand-coded boxes in every run" if s["ratio_at_least_0_9"]
                       else "**below 90% of the hand-coded boxes in some run: the goal was not met**")
        more = [] if verdicts is None else verdicts(s)
        lines += [f"## {h}", "", f"{h}: " + "; ".join(verdict) + ".", "", *more, *([""] if more else []),
                  f"![boxes {h}](boxes-{h}.png)", f"![weight {h}](weight-{h}.png)", ""]
    (out / "report.md").write_text("\n".join(lines))
    return summary


EXPERIMENT = register(Experiment(
    name="swarm-scale",
    description="Swarm box foraging (Sullivan & Luke's swarm hierarchies) at the four published sizes, L1 to L4 "
                "(50 to 3,125 foragers, one to four levels of coordinators): the whole curriculum taught by the "
                "scripted demonstrator through Session, examples per level, and boxes and weight collected over "
                "time by the learned swarm against a hand-coded NumPy swarm on the same fields.",
    configs=configs, run=run, report=report, rule=RULE))

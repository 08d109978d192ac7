"""task-scaling: the visit family, its grid, its runs (which repeat), the growth exponent and the summary's shape."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from hitab.errors import DefinitionError, ExperimentError
from hitab.experiments import Options, get
from hitab.experiments.measure import GRID, NEVER
from hitab.experiments.task_scaling import (
    BUDGETS,
    KS,
    METHODS,
    RUNS,
    SEEDS,
    configs,
    fit_exponent,
    report,
    run,
)
from hitab.scenarios.visit import ARRIVE, VisitScenario, flat_visit, visit_arena


def _config(method: str, k: int, budgets: list[int]) -> dict[str, Any]:
    return {"k": k, "method": method, "seed": 0, "errors": "none", "budgets": budgets, "episodes": 10, "worlds": 10,
            "rounds": 60, "ticks": 40_000}


def _without_timings(result: dict[str, Any]) -> dict[str, Any]:
    out = json.loads(json.dumps(result))
    out.pop("cpu_seconds")
    for t in out.get("teachings", []):
        for lesson in t["per_lesson"].values():
            lesson.pop("seconds")
    return out


def test_the_world_counts_waypoints_reached_in_order_only() -> None:
    w = visit_arena(5, 3)
    assert w.compute("reached", np.array([0]), {})[0] == 0.0
    w.x[0], w.y[0] = w.obj_pos[0, 1]  # on wp1 first: not the next one, not counted
    w.apply(w.idle_actions())
    assert int(w.reached[0]) == 0
    w.x[0], w.y[0] = w.obj_pos[0, 0] + np.array([ARRIVE * 0.9, 0.0])  # within ARRIVE of wp0
    w.apply(w.idle_actions())
    assert int(w.reached[0]) == 1
    w.x[0], w.y[0] = w.obj_pos[0, 1]
    w.apply(w.idle_actions())
    assert w.compute("reached", np.array([0]), {})[0] == 2.0
    with pytest.raises(DefinitionError, match="1 to 16 waypoints"):
        visit_arena(0, 17)


def test_the_family_reuses_one_goto_and_the_flat_form_reads_every_waypoint_and_the_count() -> None:
    sc = VisitScenario(k=4)
    goto, task = sc.curriculum
    assert goto.name == "goto" and task.name == "visit4"
    assert [(s.behaviour, {p: v.name for p, v in s.bindings.items()}) for s in task.hfa.states][1:5] == [
        ("goto", {"T": f"wp{i}"}) for i in range(4)]
    flat = flat_visit(sc).hfa
    assert {s.behaviour for s in flat.states} <= {"forward", "turn_left", "turn_right", "start"}
    cols = [(f.feature, {p: v.name for p, v in f.bindings.items()}) for f in flat.features]
    assert len(cols) == 2 * 4 + 1 and cols[-1] == ("reached", {})
    with pytest.raises(DefinitionError, match="k from 1 to 16"):
        VisitScenario(k=0)


def test_the_growth_exponent_is_the_log_log_slope_with_a_paired_bootstrap() -> None:
    doubling = {k: {s: 16 * k for s in range(3)} for k in (1, 2, 4, 8)}
    fit = fit_exponent(doubling)
    assert fit["value"] == pytest.approx(1.0) and fit["interval"] == pytest.approx([1.0, 1.0])
    flat = fit_exponent({k: {0: 45, 1: 45, 2: 45} for k in (1, 2, 4, 8)})
    assert flat["value"] == pytest.approx(0.0) and not flat["bounded"]
    two = fit_exponent({1: {0: 8, 1: 16}, 2: {0: 32, 1: 64}, 4: {0: 128, 1: 256}})  # each seed's slope is 2
    assert two["value"] == pytest.approx(2.0) and two["interval"] == pytest.approx([2.0, 2.0])
    never = fit_exponent({1: {0: 8}, 2: {0: None}})
    assert never["bounded"] and never["value"] == pytest.approx(np.log2(NEVER / 8))
    assert fit_exponent({1: {0: 8}})["value"] is None


def test_the_grid_and_its_options() -> None:
    full = configs(Options())
    assert {c["k"] for c in full} == set(KS) == {1, 2, 4, 8} and {c["method"] for c in full} == set(RUNS)
    assert len(full) == len(KS) * len(RUNS) * SEEDS
    assert all(c["budgets"] == list(BUDGETS) == list(GRID[::2]) and c["worlds"] >= 10 for c in full)
    quick = configs(Options(quick=True))
    assert {c["k"] for c in quick} == {1, 2} and all(set(c["budgets"]) <= set(GRID) for c in quick)
    assert get("task-scaling").rule.startswith("Registered in docs/experiments/PROTOCOLS.md")
    with pytest.raises(ExperimentError, match="unknown method"):
        run(_config("share", 1, [8]))


def test_runs_repeat_and_the_summary_has_its_shape(tmp_path: Path) -> None:
    budgets = [6, 16]
    records = []
    for k in (1, 2):
        for m in RUNS:
            records.append({"config": _config(m, k, budgets), "result": run(_config(m, k, budgets)), "seconds": 1.0})
    assert {r["result"]["oracle"] for r in records if r["config"]["method"] == "oracle"} == {1.0}
    flat1 = next(r["result"] for r in records if r["config"]["method"] == "flat" and r["config"]["k"] == 1)
    assert _without_timings(run(_config("flat", 1, budgets))) == _without_timings(flat1)  # the same record again
    assert set(flat1["bc"]) == {"6", "16"} and flat1["points"]["6"]["examples"] <= 6
    hier2 = next(r["result"] for r in records if r["config"]["method"] == "hierarchical" and r["config"]["k"] == 2)
    assert hier2["points"]["16"]["success"] == 0.0  # goto takes more: the task's own lesson is not reached
    summary = report(records, tmp_path)
    assert set(summary) == {"oracle_success", *METHODS, "exponent_flat_minus_hierarchical", "verdict"}
    for m in METHODS:
        assert set(summary[m]["examples"]) == {"1", "2"}
        assert set(summary[m]["examples"]["1"]) == {"median", "interval", "seeds", "never"}
        g = summary[m]["growth_exponent"]
        assert set(g) == {"value", "interval", "seeds", "bounded"} and len(g["interval"]) == 2
    assert summary["bc"]["axis"] == "labelled ticks"
    assert summary["verdict"].startswith("not decided (the exponents rest on 1 seed")  # one seed: no interval
    text = (tmp_path / "report.md").read_text()
    assert "**Verdict:**" in text and "growth exponent" in text and "## Rules" in text
    assert (tmp_path / "scaling.png").stat().st_size > 1000
    json.dumps(summary)


def test_v2_is_the_same_grid_read_on_the_teaching_as_it_now_is(tmp_path: Path) -> None:
    from hitab.experiments import task_scaling_v2 as v2

    e = get("task-scaling-v2")
    assert e.configs(Options()) == configs(Options()) and e.run is run  # the same runs, so the two compare
    assert "shown through" in e.rule and "shown through" not in get("task-scaling").rule
    oracle = {"config": {"k": 1, "method": "oracle", "seed": 0}, "result": {"oracle": 1.0, "cpu_seconds": 1.0}}
    hier = {"config": {"k": 1, "method": "hierarchical", "seed": 0},
            "result": {"points": {"4": {"success": 0.0}, "8": {"success": 1.0}}, "cpu_seconds": 1.0,
                       "teachings": [{"used": 8, "rounds": 3, "capped": None, "stopped": {"goto": "good-enough"}}]}}
    summary = v2.report([oracle, hier], tmp_path)
    text = (tmp_path / "report.md").read_text()
    assert text.startswith("# Task scaling v2:") and v2.RULE in text
    assert summary["hierarchical"]["examples"]["1"]["median"] == 8

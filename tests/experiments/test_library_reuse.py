"""library-reuse: the task family, the warm-start rule, the grid, runs that repeat and the summary's shape."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from hitab.errors import DefinitionError, ExperimentError
from hitab.experiments import Options, get
from hitab.experiments.library_reuse import (
    CHAINS,
    FLAT_SEEDS,
    PER_TASK,
    SEEDS,
    TASK_NUMBERS,
    carry,
    configs,
    report,
    run,
)
from hitab.experiments.measure import GRID
from hitab.model.examples import Example
from hitab.scenarios.reuse import (
    CAPACITY,
    SETTLE,
    TASKS,
    ReuseScenario,
    new_lessons,
    reuse_arena,
    reused_lessons,
)


def _config(method: str, budgets: list[int], **where: Any) -> dict[str, Any]:
    return {"method": method, "seed": 0, "errors": "none", "budgets": budgets, "episodes": 10, "worlds": 10,
            "rounds": 10, "ticks": 5_000, **where}


def _without_timings(result: Any) -> Any:
    if isinstance(result, dict):
        return {k: _without_timings(v) for k, v in result.items() if k not in ("cpu_seconds", "seconds")}
    if isinstance(result, list):
        return [_without_timings(v) for v in result]
    return result


def test_each_task_reuses_what_the_tasks_before_it_taught() -> None:
    assert TASKS == ("deposit", "forage", "search", "guard", "safe_forage")
    assert [new_lessons(n) for n in TASK_NUMBERS] == [
        ("goto", "deposit"), ("harvest", "forage"), ("explore", "search"), ("flee", "guard"), ("safe_forage",)]
    assert [reused_lessons(n) for n in TASK_NUMBERS] == [
        (), ("goto", "deposit"), ("goto", "harvest"), ("explore",), ("goto", "harvest", "deposit", "forage", "flee")]
    sc = ReuseScenario(task=5)
    assert [les.name for les in sc.curriculum] == ["goto", "harvest", "deposit", "forage", "flee", "safe_forage"]
    # The same lesson object in every task that runs it, so a reused HFA is the one taught before.
    assert ReuseScenario(task=2).curriculum[0] is sc.curriculum[0]
    flat = {s.behaviour for s in sc.monolithic.hfa.states}
    assert flat <= {"start", "forward", "turn_left", "turn_right", "load", "unload"} and {"load", "unload"} <= flat
    with pytest.raises(DefinitionError, match="tasks 1 to 5"):
        ReuseScenario(task=6)


def test_a_task_that_finishes_goes_on_until_its_load_has_settled() -> None:
    sc = ReuseScenario(task=1)
    w = sc.make_world(3)
    assert int(w.stored[0]) == CAPACITY and not sc.step_done(w)
    w.x[0], w.y[0] = w.obj_pos[0, 0]  # on the station
    for _ in range(CAPACITY):
        w.command[0] = -1  # what unload orders, a unit a tick
        w.apply(w.idle_actions())
    assert int(w.deposited[0]) == CAPACITY and not sc.step_done(w)  # the goal, but the HFA may still say done
    for _ in range(SETTLE):
        w.apply(w.idle_actions())
    assert sc.step_done(w) and sc.success(w, None, 0)  # type: ignore[arg-type]
    guard, field = ReuseScenario(task=4), reuse_arena(0, boss=True)
    assert guard.success(field, None, 0)  # type: ignore[arg-type]
    field.x[0], field.y[0] = field.obj_pos[0, field.object_names.index("boss")] + np.array([0.5, 0.0])
    field.apply(field.idle_actions())  # within the boss's reach
    assert not guard.success(field, None, 0) and not guard.step_done(field)  # type: ignore[arg-type]


def test_the_warm_start_keeps_examples_of_states_the_new_flat_hfa_has() -> None:
    hfa = ReuseScenario(task=2).monolithic.hfa
    cols = ["distance_to(station)", "stored"]
    old = [Example("deposit_flat", "forward", "unload", {"distance_to(station)": 0.4}, id=7),
           Example("deposit_flat", "forward", "dance", {"distance_to(station)": 0.4}),
           Example("deposit_flat", "forward", "turn_left", {"sonar_back": 1.0})]
    kept = carry(old, hfa, cols)
    assert len(kept) == 1 and kept[0].hfa == hfa.name and kept[0].id is None and kept[0].to_state == "unload"
    assert math.isnan(kept[0].features.get("stored", math.nan))  # a column it lacks stays missing


def test_the_grid_and_its_options() -> None:
    full = configs(Options())
    per = [c for c in full if c["method"] in PER_TASK]
    chains = [c for c in full if c["method"] in CHAINS]
    assert len(per) == len(TASK_NUMBERS) * (2 * SEEDS + FLAT_SEEDS) and len(chains) == 2 * SEEDS + FLAT_SEEDS
    assert {c["seed"] for c in full if c["method"] == "flat-warm"} == set(range(FLAT_SEEDS)) and FLAT_SEEDS < SEEDS
    assert all(c["budgets"] == list(GRID) and c["worlds"] >= 10 for c in full)
    assert all(c["tasks"] == list(TASK_NUMBERS) for c in chains)
    first_flat = next(i for i, c in enumerate(full) if c["method"] in ("flat", "flat-warm"))
    assert all(c["method"] in ("flat", "flat-warm") for c in full[first_flat:])  # the verdict's runs first
    quick = configs(Options(quick=True))
    assert {c.get("task") for c in quick} == {None, 1, 2} and all(set(c["budgets"]) <= set(GRID) for c in quick)
    assert get("library-reuse").rule.startswith("Registered in docs/experiments/PROTOCOLS.md")
    with pytest.raises(ExperimentError, match="unknown method"):
        run(_config("share", [8], task=1))
    with pytest.raises(ExperimentError, match="in order"):
        run(_config("marginal", [8], tasks=[2, 3]))


def test_runs_repeat_and_the_summary_has_its_shape(tmp_path: Path) -> None:
    budgets = [6, 11]
    records = [{"config": c, "result": run(c), "seconds": 1.0} for c in (
        *(_config(m, budgets, task=1) for m in PER_TASK), _config("oracle", budgets, task=2),
        *(_config(m, budgets, tasks=[1, 2]) for m in CHAINS))]
    chain = next(r for r in records if r["config"]["method"] == "marginal")
    assert _without_timings(run(chain["config"])) == _without_timings(chain["result"])  # the same record again
    second = chain["result"]["tasks"]["2"]
    # Within 11 examples task 1 may not reach deposit: what it taught is reused, the rest taught anew.
    assert "goto" in second["reused"] and set(second["reused"]) <= {"goto", "deposit"}
    assert [*second["reused"], *second["new"]] == [n for n in ("goto", "harvest", "deposit", "forage")
                                                   if n in second["reused"]] + second["new"]
    assert second["new"][-2:] == ["harvest", "forage"] or second["new"][-1] == "forage"
    assert second["points"]["6"]["examples"] <= 6  # only what task 2's teaching recorded counts
    warm = next(r for r in records if r["config"]["method"] == "flat-warm")["result"]["tasks"]
    assert warm["1"]["carried"] == 0 and warm["2"]["carried"] > 0 and "bc" in warm["2"]
    summary = report(records, tmp_path)
    assert set(summary["tasks"]) == {"1", "2"}
    t1, t2 = summary["tasks"]["1"], summary["tasks"]["2"]
    for key in ("marginal", "from_scratch", "marginal_correctable", "flat", "flat_warm", "bc", "bc_warm"):
        assert set(t1[key]) == {"median", "interval", "seeds", "never"}
    assert {"marginal", "marginal_correctable", "flat_warm", "bc_warm"} <= set(t2) and "from_scratch" not in t2
    assert t1["verdict"].startswith("nothing to reuse") or t1["verdict"].startswith("not decided")
    assert t2["verdict"].startswith("not decided") and set(t2["reused_corrections"]) >= {"corrections"}
    text = (tmp_path / "report.md").read_text()
    assert "**Verdict**" in text and "## Rules" in text and "from-scratch / marginal" in text
    assert (tmp_path / "reuse.png").stat().st_size > 1000 and (tmp_path / "task2.png").stat().st_size > 1000
    json.dumps(summary)
    assert np.isfinite(t2["oracle_success"])

"""distractors: the distracted field, who reads what in each variant, the grid, runs that repeat, the summary."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from hitab.errors import DefinitionError, ExperimentError
from hitab.experiments import Options, get
from hitab.experiments.distractors import SEEDS, configs, report, run
from hitab.experiments.measure import GRID
from hitab.scenarios.distracted import DS, HELD_OUT, VARIANTS, DistractedVisit


def _config(method: str, d: int, variant: str, budgets: list[int]) -> dict[str, Any]:
    return {"d": d, "variant": variant, "k": 2, "method": method, "seed": 0, "errors": "none", "budgets": budgets,
            "episodes": 10, "worlds": 10, "rounds": 10, "ticks": 5_000}


def _without_timings(result: Any) -> Any:
    if isinstance(result, dict):
        return {k: _without_timings(v) for k, v in result.items() if k not in ("cpu_seconds", "seconds")}
    if isinstance(result, list):
        return [_without_timings(v) for v in result]
    return result


def _columns(les: Any) -> list[str]:
    return [f.feature + (f"({f.bindings['T'].name})" if "T" in f.bindings else "") for f in les.hfa.features]


def test_variant_a_gives_every_hfa_the_distractors_and_b_only_the_flat_one() -> None:
    a, b = DistractedVisit(k=2, d=16, variant="A"), DistractedVisit(k=2, d=16, variant="B")
    assert [len(les.hfa.features) for les in a.curriculum] == [2 + 16, 1 + 16]
    assert [len(les.hfa.features) for les in b.curriculum] == [2, 1]
    for sc in (a, b):
        cols = _columns(sc.flat())
        assert len(cols) == 2 * 2 + 1 + 16 and "reached" in cols and "lure3" in cols and "noise0" in cols
        assert "distance_to(decoy3)" in cols and "bearing_to(decoy0)" in cols
    assert len(DistractedVisit(k=2, d=0, variant="A").flat().hfa.features) == 5
    with pytest.raises(DefinitionError, match="multiple of 4"):
        DistractedVisit(k=2, d=6)
    with pytest.raises(DefinitionError, match="variants"):
        DistractedVisit(k=2, d=4, variant="C")


def test_lures_follow_the_next_waypoint_while_teaching_and_not_in_held_out_worlds() -> None:
    sc = DistractedVisit(k=2, d=16)
    one = np.array([0])
    w = sc.make_world(7)
    assert len(w.object_names) == 2 + 4
    dist = float(w.compute("distance_to", one, {"T": "wp0"})[0])
    assert abs(float(w.compute("lure0", one, {})[0]) - dist) < 0.3
    assert w.compute("noise2", one, {})[0] == sc.make_world(7).compute("noise2", one, {})[0]  # seeded
    lures, dists = [], []
    for s in range(40):
        h = sc.make_world(HELD_OUT + s)
        lures.append(float(h.compute("lure0", one, {})[0]))
        dists.append(float(h.compute("distance_to", one, {"T": "wp0"})[0]))
    assert abs(np.corrcoef(lures, dists)[0, 1]) < 0.5  # carries nothing where it is judged


def test_the_grid_and_its_options() -> None:
    full = configs(Options())
    assert {c["d"] for c in full} == set(DS) and {c["variant"] for c in full} == {"-", *VARIANTS}
    assert len(full) == SEEDS * len(DS) * (2 + len(VARIANTS))  # the oracle and flat once a d, a hierarchy a variant
    assert {c["variant"] for c in full if c["method"] == "flat"} == {"-"}
    first_flat = next(i for i, c in enumerate(full) if c["method"] == "flat")
    assert all(c["method"] != "hierarchical" for c in full[first_flat:])  # every seed's hierarchies first
    assert all(set(c["budgets"]) <= set(GRID) and c["worlds"] >= 10 for c in full)
    quick = configs(Options(quick=True))
    assert {c["d"] for c in quick} == {0, 4}
    assert get("distractors").rule.startswith("Registered in docs/experiments/PROTOCOLS.md")
    with pytest.raises(ExperimentError, match="unknown method"):
        run(_config("share", 4, "A", [8]))


def test_runs_repeat_and_the_summary_has_its_shape(tmp_path: Path) -> None:
    budgets = [6, 16]
    records = []
    for d in (0, 4):
        records.append({"config": _config("oracle", d, "-", budgets), "result": run(_config("oracle", d, "-", budgets))})
        for m, v in (("hierarchical", "B"), ("flat", "-")):
            records.append({"config": _config(m, d, v, budgets), "result": run(_config(m, d, v, budgets))})
    flat4 = next(r for r in records if r["config"]["method"] == "flat" and r["config"]["d"] == 4)
    hier4 = next(r for r in records if r["config"]["method"] == "hierarchical" and r["config"]["d"] == 4)
    assert _without_timings(run(hier4["config"])) == _without_timings(hier4["result"])  # the same record again
    assert set(flat4["result"]["bc"]) == {"6", "16"}
    summary = report(records, tmp_path)
    assert set(summary) == {"oracle_success", "B"}
    for m in ("hierarchical", "flat", "bc"):
        assert set(summary["B"][m]["examples"]) == {"0", "4"}
        assert set(summary["B"][m]["examples"]["4"]) == {"median", "interval", "seeds", "never"}
        assert set(summary["B"][m]["cost_of_distractors"]) >= {"median", "interval"}
    assert set(summary["B"]["ratio_flat_to_hierarchical"]) == {"0", "4"}
    assert summary["B"]["verdict"].startswith("not decided")
    text = (tmp_path / "report.md").read_text()
    assert "**Verdict, variant B:**" in text and "## Rules" in text
    assert (tmp_path / "distractors.png").stat().st_size > 1000
    json.dumps(summary)

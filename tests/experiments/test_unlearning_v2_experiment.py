"""The ``unlearning-v2`` experiment: its grid, one run of each part, its report, and --quick end to end."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from hitab.experiments import Options, get
from hitab.experiments.unlearning_v2 import CLASSIFIERS, DEV_SEED, METHODS, configs, report, run


def test_the_grid_covers_both_parts_and_keeps_the_development_seed_out() -> None:
    exp = get("unlearning-v2")
    assert exp.run is run and "development seed 99" in exp.rule and "k = 5" in exp.rule
    full = configs(Options())
    decision = [c for c in full if c["part"] == "decision"]
    assert {c["dataset"] for c in decision} == {"iris", "wine", "breast_cancer", "diabetes", "glass", "ionosphere"}
    assert {c["classifier"] for c in decision} == set(CLASSIFIERS) == {"c45", "oc1", "knn"}
    assert {c["noise"] for c in decision} == {0.0, 0.1}
    loop = [c for c in full if c["part"] == "loop"]
    assert {(c["scenario"], c["errors"], c["unlearn"]) for c in loop} == {
        (s, e, u) for s in ("servo", "harvest", "patrol") for e in ("wrong-keys", "novice") for u in (False, True)}
    assert len({c["seed"] for c in loop}) >= 5
    assert DEV_SEED not in {c["seed"] for c in full}
    assert {c["errors"] for c in configs(Options(novice=True)) if c["part"] == "loop"} == {"novice"}
    assert len(configs(Options(quick=True))) < len(full)
    with pytest.raises(ValueError, match="'part'"):
        run({"part": "nope", "seed": 0})


def test_one_decision_run_scores_every_method_on_the_same_queries() -> None:
    cfg = {"part": "decision", "dataset": "wine", "sparsity": 0.25, "noise": 0.1, "classifier": "c45", "seed": 3,
           "queries": 4}
    out = run(cfg)
    assert out["train"] == 44 and out["flipped"] == 4 and 1 <= len(out["queries"]) <= 4
    for q in out["queries"]:
        assert q["cause"] in ("flip", "none") and q["budget"] >= 3
        for m in METHODS:
            t = q[m]
            assert 0 <= t["leaf_flipped_removed"] <= t["removed_flipped"] <= t["removed"] <= q["budget"]
            assert t["leaf_flipped_removed"] <= q["leaf_flipped"] <= q["candidates"]
    assert out == run(cfg)  # the same config gives the same result
    json.dumps(out, allow_nan=False)


def test_quick_end_to_end_has_the_summary_shape_and_repeats(tmp_path: Path) -> None:
    grid = configs(Options(quick=True))
    records = [{"config": c, "result": run(c)} for c in grid]
    for k in (0, len(grid) - 1):  # a loop run (with unlearning) and a decision run, again: the same records
        c = grid[k + 1] if grid[k]["part"] == "loop" and not grid[k]["unlearn"] else grid[k]
        assert run(c) == next(r["result"] for r in records if r["config"] == c)
    summary = report(records, tmp_path)
    json.dumps(summary, allow_nan=False)
    assert set(summary) == {"decision", "loop", "verdicts"}
    for c in ("c45", "knn"):
        entry = summary["decision"][c]
        assert set(entry) >= {"flip_queries", "none_queries", *METHODS}
        assert set(entry["hitab"]) >= {"precision", "recall", "none_removed", "none_clean_removed"}
    assert set(summary["verdicts"]) == {"per_decision", "no_cause", "loop"}
    servo = summary["loop"]["wrong-keys"]["servo"]
    assert set(servo) >= {"with", "without", "corrections_ratio", "never_more_corrections_at_equal_success"}
    assert set(servo["with"]) == {"success_rate", "corrections", "examples", "ticks", "unlearned"}
    text = (tmp_path / "report.md").read_text()
    assert "| c45 | hitab |" in text and "cleanlab" in text and "| wrong-keys | servo |" in text
    assert (tmp_path / "precision.png").stat().st_size > 1000 and (tmp_path / "recall.png").stat().st_size > 1000

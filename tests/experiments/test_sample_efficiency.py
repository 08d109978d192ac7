"""The sample-efficiency experiment: its grid, its run (one teaching judged at every budget) and its summary."""

from __future__ import annotations

import itertools
import json
from pathlib import Path
from typing import Any

from hitab.experiments import Options, get
from hitab.experiments.sample_efficiency import BUDGETS, SEEDS, configs, examples_to, report, run


def _config(teacher: str, budgets: list[int], **extra: Any) -> dict[str, Any]:
    return {"scenario": "servo", "teacher": teacher, "budgets": budgets, "seed": 1, "errors": "none", "episodes": 5,
            **extra}


def test_the_grid_and_its_options() -> None:
    full = configs(Options())
    assert len(full) == 3 * 2 * SEEDS and all(c["budgets"] == list(BUDGETS) for c in full)
    assert {c["scenario"] for c in full} == {"servo", "harvest", "patrol"}
    assert all(b == 2 * a for a, b in itertools.pairwise(BUDGETS))  # a doubling grid
    assert {c["errors"] for c in configs(Options(novice=True, quick=True))} == {"novice"}
    assert len(configs(Options(quick=True, seeds=3))) == 2 * 2 * 3
    assert get("sample-efficiency").rule.startswith("Fixed before any run")


def test_a_smaller_budget_is_the_same_teaching_stopped_there(tmp_path: Path) -> None:
    both = run(_config("hierarchical", [16, 256]))
    alone = run(_config("hierarchical", [16]))
    assert alone["points"]["16"] == both["points"]["16"]  # judged at 16 examples either way
    p16, p256 = both["points"]["16"], both["points"]["256"]
    assert p16["examples"] == 16 and not p16["saturated"] and p16["hierarchical"] == 0.0  # servo's top not reached
    assert p256["saturated"] and p256["examples"] == both["examples_used"] < 256 and p256["hierarchical"] == 1.0
    assert p256["ticks"] > p16["ticks"] and p256["presses"] > p16["presses"]
    assert set(both["per_lesson"]) == {"goto", "approach_ball", "servo"}
    flat = run(_config("flat", [16, 256]))
    pf = flat["points"]["256"]
    assert {"flat", "bc", "bc_ticks"} <= set(pf) and pf["bc_ticks"] == pf["ticks"]
    assert pf["flat"] == 1.0 and pf["bc"] > 0.5
    # The summary has exactly the shape; the report and the plot are written.
    records = [{"config": _config(t, [16, 256], seed=1), "result": r, "seconds": 1.0}
               for t, r in (("hierarchical", both), ("flat", flat))]
    summary = report(records, tmp_path)
    s = summary["servo"]
    assert set(s) == {"hierarchical", "flat", "bc", "ratio_flat_to_hierarchical"}
    assert s["hierarchical"] == {"examples_to_90": 256, "success_at": {"16": 0.0, "256": 1.0}}
    assert s["flat"]["examples_to_90"] in (16, 256)
    assert s["ratio_flat_to_hierarchical"] == s["flat"]["examples_to_90"] / 256
    text = (tmp_path / "report.md").read_text()
    assert "Flat (monolithic) baseline, derived from the hierarchy by rule" in text and "**servo:**" in text
    assert (tmp_path / "servo.png").stat().st_size > 1000
    json.dumps(summary)


def test_examples_to_90_is_the_first_budget_reaching_it() -> None:
    assert examples_to({4: 0.0, 8: 0.95, 16: 0.85, 32: 1.0}) == 8
    assert examples_to({4: 0.5, 8: 0.89}) is None


def test_the_report_says_bc_is_not_like_for_like_under_an_erring_demonstrator(tmp_path: Path) -> None:
    docs = Path(__file__).resolve().parents[2] / "docs" / "experiments"
    for folder, said in [("sample-efficiency", False), ("sample-efficiency-novice", True)]:
        lines = (docs / folder / "results.jsonl").read_text().splitlines()
        records = [json.loads(x) for x in lines if '"scenario":"servo"' in x]
        out = tmp_path / folder
        out.mkdir()
        report(records, out)
        assert ("`bc` is not a like-for-like comparison" in (out / "report.md").read_text()) is said, folder


def test_the_committed_rerun_repeats_the_committed_grid_but_for_its_timings() -> None:
    docs = Path(__file__).resolve().parents[2] / "docs" / "experiments"

    def results(folder: str) -> dict[str, Any]:
        out = {}
        for line in (docs / folder / "results.jsonl").read_text().splitlines():
            r = json.loads(line)
            res = r["result"]
            res.pop("cpu_seconds")
            for lesson in res["per_lesson"].values():
                lesson.pop("seconds")
            out[r["key"]] = res
        return out

    first, again = results("sample-efficiency"), results("sample-efficiency-rerun")
    assert len(first) == 120 and first == again

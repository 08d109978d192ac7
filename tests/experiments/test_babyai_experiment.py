"""The ``babyai`` experiment: its grid, one run of each kind repeated (same config, same record), the summary's shape."""

from __future__ import annotations

import json
from pathlib import Path

from hitab.experiments import registry
from hitab.experiments.babyai import LEVELS, configs, report, run
from hitab.experiments.registry import Options


def test_the_grid_is_the_registered_one() -> None:
    full = configs(Options())
    assert {c["level"] for c in full} == set(LEVELS) and {c["seed"] for c in full} == set(range(10))
    assert {(c["level"], c["method"]) for c in full if c["seed"] == 0} == {
        (lv, m) for lv in LEVELS for m in ("scratch", "library", "bc") if not (m == "library" and lv == LEVELS[0])}
    lib = next(c for c in full if c["method"] == "library" and c["level"] == "GoToLocal")
    assert lib["below"] == ["GoToRedBallGrey", "GoToRedBall"] and lib["episodes"] == 1000 and lib["worlds"] == 10
    quick = configs(Options(quick=True))
    assert {c["level"] for c in quick} == {"GoToRedBallGrey", "GoToLocal"} and len(quick) == 5
    assert registry.get("babyai").configs is configs


def test_runs_repeat_and_the_summary_has_each_levels_figures(tmp_path: Path) -> None:
    tiny = {"level": "GoToRedBallGrey", "seed": 0, "budgets": [4], "bc_demos": [1, 2], "episodes": 8, "worlds": 2,
            "below": []}
    records = []
    for method in ("scratch", "bc"):
        config = {**tiny, "method": method}
        first, again = run(config), run(config)
        assert json.dumps(first, sort_keys=True) == json.dumps(again, sort_keys=True)
        records.append({"config": config, "result": first})
    (point,) = records[0]["result"]["points"]
    assert point["budget"] == 4 and 0 < point["examples"] <= 4 and point["demos"] >= 1 and 0 <= point["success"] <= 1
    assert [p["demos"] for p in records[1]["result"]["points"]] == [1, 2]
    summary = report(records, tmp_path)
    level = summary["GoToRedBallGrey"]
    assert level["paper_il_demos"] is None and "could not be read" in level["paper_note"]
    for method in ("scratch", "library", "bc"):  # the first level's library run is its scratch run
        for key in ("demos_to_99", "examples_to_99"):
            cell = level[method][key]
            assert set(cell) == {"median", "interval", "seeds", "never"} and cell["seeds"] == 1
    assert (tmp_path / "report.md").read_text().startswith("# BabyAI")
    assert (tmp_path / "demos.png").stat().st_size > 0


def test_the_small_grid_is_the_registered_one() -> None:
    from hitab.experiments import babyai_small

    full = babyai_small.configs(Options())
    assert [(c["seed"], c["level"], c["method"]) for c in full[:5]] == [
        (0, "GoToRedBallGrey", "scratch"), (0, "GoToRedBallGrey", "bc"), (0, "GoToLocal", "scratch"),
        (0, "GoToLocal", "library"), (0, "GoToLocal", "bc")]
    assert len(full) == 15 and {c["seed"] for c in full} == {0, 1, 2}
    assert all(c["budgets"] == [8, 16, 32, 64] and c["bc_demos"] == [1, 4, 16, 64] and c["episodes"] == 1000
               and c["worlds"] == 10 for c in full)
    assert next(c for c in full if c["method"] == "library")["below"] == ["GoToRedBallGrey"]
    exp = registry.get("babyai-small")
    assert exp.configs is babyai_small.configs and exp.run is run and exp.report is report
    assert babyai_small.configs(Options(quick=True)) == configs(Options(quick=True))

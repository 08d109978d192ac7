"""swarm-scale-v2: swarm-scale's race on the teaching protocol's defaults, its grid, its records and its verdicts."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from hitab.experiments import Options, get
from hitab.experiments import swarm_scale as v1
from hitab.experiments import swarm_scale_v2 as v2
from hitab.teach.demonstrator import CLASSIC


def test_the_grid_is_swarm_scales_with_every_hierarchy_at_its_seeds() -> None:
    full = v2.configs(Options())
    assert len(full) == sum(v2.SEEDS.values())
    for h, n in v2.SEEDS.items():
        assert sorted(c["seed"] for c in full if c["hierarchy"] == h) == list(range(n))
    assert full[0] == {"hierarchy": "L4", "seed": 0, "ticks": None}  # seed by seed, the biggest swarm first
    assert [c["seed"] for c in full] == sorted(c["seed"] for c in full)
    # the first seeds are v1's configs: the two runs compare run by run
    assert [c for c in full if c["seed"] == 0] == [c for c in v1.configs(Options()) if c["seed"] == 0]
    assert v2.configs(Options(quick=True)) == v1.configs(Options(quick=True))
    e = get("swarm-scale-v2")
    assert e.run is v2.run and "not `CLASSIC`" in e.rule and "not `CLASSIC`" not in v1.RULE
    assert get("swarm-scale").rule == v1.RULE


class _Taught(Exception):
    pass


def test_v2_teaches_with_the_defaults_and_v1_with_classic(monkeypatch: pytest.MonkeyPatch) -> None:
    import hitab.teach.swarm_demo as swarm_demo

    seen: list[dict[str, Any]] = []

    def teach_swarm(hierarchy: str, **kw: Any) -> Any:
        seen.append({k: v for k, v in kw.items() if k not in ("seed", "project")})
        raise _Taught

    monkeypatch.setattr(swarm_demo, "teach_swarm", teach_swarm)
    for run in (v2.run, v1.run):
        with pytest.raises(_Taught):
            run({"hierarchy": "L1", "seed": 0, "ticks": 100})
    assert seen == [{}, dict(CLASSIC)]


def test_the_same_config_gives_the_same_record() -> None:
    config = {"hierarchy": "L1", "seed": 1, "ticks": 200}
    a, b = v2.run(config), v2.run(config)
    assert a["cpu_seconds"] > 0
    a.pop("cpu_seconds"), b.pop("cpu_seconds")
    assert a == b
    assert a["ticks"][-1] == 200 and a["examples"] == sum(a["examples_per_level"].values())
    assert set(a["examples_per_level"]) == {"level 0", "level 1"}


def _record(h: str, seed: int, examples: int, learned: int, hand: int) -> dict[str, Any]:
    return {"config": {"hierarchy": h, "seed": seed, "ticks": None},
            "result": {"examples": examples, "examples_per_level": {"level 0": examples - 10, "level 1": 10},
                       "per_hfa": {}, "all_learned": True, "ticks": [0, 100], "learned_boxes": [0, learned],
                       "hand_boxes": [0, hand], "learned_weight": [0, 5 * learned], "hand_weight": [0, 5 * hand],
                       "learned_delivered": [], "hand_delivered": [], "cpu_seconds": 3.0}}


def test_the_summary_gives_each_hierarchy_its_verdict_from_the_intervals(tmp_path: Path) -> None:
    records = [_record("L1", 0, 60, 25, 26), _record("L1", 1, 62, 25, 26), _record("L1", 2, 64, 26, 26),
               _record("L2", 0, 90, 10, 26), _record("L2", 1, 120, 30, 26),
               _record("L3", 0, 80, 20, 26)]
    summary = v2.report(records, tmp_path)
    assert summary["L1"]["verdict"] == {"examples": "met", "boxes": "met"}
    assert summary["L1"]["runs"] == 3 and summary["L1"]["cpu_seconds"] == 3.0
    assert summary["L2"]["verdict"] == {"examples": "not decided", "boxes": "not decided"}
    assert summary["L3"]["verdict"]["boxes"].startswith("not decided (one seed")
    text = (tmp_path / "report.md").read_text()
    assert text.startswith("# swarm-scale v2:") and "6 runs, 0.3 CPU-minutes" in text
    assert "L3: fewer than 100 examples not decided (one seed: no interval) (mean 80.0);" in text.replace(
        "Verdict (intervals over 1 seed): ", "L3: ")
    assert "Verdict (intervals over 3 seeds): fewer than 100 examples met" in text
    assert (tmp_path / "boxes-L1.png").stat().st_size > 1000
    json.dumps(summary)
    lo, hi = summary["L1"]["boxes_ratio_ci"]
    assert 0.9 <= lo < summary["L1"]["boxes_ratio"] < hi
    # v1's report of the same records is as it was: no verdict lines, no rules
    v1_text = (v1.report(records, tmp_path), (tmp_path / "report.md").read_text())[1]
    assert v1_text.startswith("# swarm-scale:") and "Verdict" not in v1_text

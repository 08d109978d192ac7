"""classifiers-v2: each classifier in the teaching loop under v2's measure: its grid, its runs, its summary."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from hitab.errors import ExperimentError
from hitab.experiments import Options, get
from hitab.experiments import classifiers_v2 as cv2
from hitab.experiments import sample_efficiency_v2 as v2
from hitab.experiments.classifiers_v2 import (
    CHEAP,
    CLASSIFIERS,
    QUICK,
    REFERENCE,
    SEEDS,
    configs,
    report,
    run,
)
from hitab.experiments.measure import GRID


def _without_timings(result: Any) -> Any:
    if isinstance(result, dict):
        return {k: _without_timings(v) for k, v in result.items() if k not in ("cpu_seconds", "seconds")}
    if isinstance(result, list):
        return [_without_timings(v) for v in result]
    return result


def test_the_grid_is_an_oracle_and_a_teaching_per_classifier_for_every_seed() -> None:
    full = configs(Options())
    assert len(full) == sum((1 + len(CLASSIFIERS)) * n for n in SEEDS.values())
    assert len({json.dumps(c, sort_keys=True) for c in full}) == len(full)
    for sc, n in SEEDS.items():
        mine = [c for c in full if c["scenario"] == sc]
        assert sorted({c["seed"] for c in mine}) == list(range(n))
        for k in range(n):
            runs = [c.get("classifier", "") for c in mine if c["seed"] == k]
            assert runs[0] == "" and sorted(runs) == sorted(["", *CLASSIFIERS])  # the oracle first
    assert all(c["budgets"] == list(GRID) and c["worlds"] == 10 and c["errors"] == "none" for c in full)
    # The order: three seeds of servo and harvest for the cheaper classifiers, then patrol's first; knn and forest last.
    first = [(c["scenario"], c["seed"]) for c in full[:3 * 2 * (1 + len(CHEAP))]]
    assert sorted(set(first)) == [(s, k) for s in ("harvest", "servo") for k in range(3)]
    assert full[3 * 2 * (1 + len(CHEAP))] == {**full[3 * 2 * (1 + len(CHEAP))], "scenario": "patrol", "seed": 0,
                                             "method": "oracle"}
    dear = [i for i, c in enumerate(full) if c.get("classifier") in ("knn", "forest")]
    assert dear == list(range(len(full) - len(dear), len(full)))
    # A teaching's config is v2's hierarchical one with the classifier named: c45's reads as v3's records do.
    ours = [{k: v for k, v in c.items() if k != "classifier"} for c in full
            if c["seed"] == 0 and c.get("classifier") == REFERENCE]
    theirs = [c for c in v2.configs(Options(seeds=1)) if c["method"] == "hierarchical"]
    assert sorted(ours, key=lambda c: c["scenario"]) == sorted(theirs, key=lambda c: c["scenario"])
    quick = configs(Options(quick=True))
    assert {c["scenario"] for c in quick} == {"servo"} and len(quick) == 1 + len(QUICK)
    two = configs(Options(seeds=2))
    assert len(two) == 2 * len(SEEDS) * (1 + len(CLASSIFIERS))
    assert [c["seed"] for c in two] == sorted(c["seed"] for c in two)
    with pytest.raises(ExperimentError, match="novice"):
        configs(Options(novice=True))
    e = get("classifiers-v2")
    assert e.run is run and "ratio_to_c45" in e.rule


def test_a_run_names_a_known_classifier_and_method() -> None:
    base = {"scenario": "servo", "seed": 0, "errors": "none", "budgets": [4], "episodes": 10, "worlds": 10,
            "rounds": 2, "ticks": 100}
    with pytest.raises(ExperimentError, match="unknown classifier 'tree'"):
        run({**base, "method": "hierarchical", "classifier": "tree"})
    with pytest.raises(ExperimentError, match="unknown method 'share'"):
        run({**base, "method": "share", "classifier": "c45"})


def test_the_classifier_named_learns_every_state_and_the_same_config_gives_the_same_record() -> None:
    config = {"scenario": "servo", "method": "hierarchical", "classifier": "cart", "seed": 0, "errors": "none",
              "budgets": [4, 8, 16], "episodes": 10, "worlds": 10, "rounds": 8, "ticks": 4_000}
    from hitab.scenarios import scenario

    sc = scenario("servo", "atomic")
    t = v2.teach(sc, config, 16, share=False, flat=False)
    names = list(t["final"]["lessons"])
    assert names, "the first lesson was not taught"
    _, key = v2.learned(sc, names, t["examples"], 0, classifier="cart")
    _, c45 = v2.learned(sc, names, t["examples"], 0)
    assert '"classifier": "cart"' in key and '"classifier": "cart"' not in c45
    a, b = run(config), run(config)
    assert _without_timings(a) == _without_timings(b)
    assert sorted(a["points"]) == ["16", "4", "8"] and a["teachings"][0]["used"] <= 16


def _teaching(success: dict[int, float]) -> dict[str, Any]:
    points = {str(b): {"success": s, "examples": b, "ticks": 10 * b, "presses": b, "saturated": False}
              for b, s in success.items()}
    return {"points": points, "teachings": [], "judged": 1, "cpu_seconds": 2.0}


def test_the_summary_reads_each_classifier_against_the_oracle_and_c45(tmp_path: Path) -> None:
    base = {"scenario": "servo", "errors": "none", "budgets": [4, 8, 16, 32], "episodes": 20, "worlds": 10,
            "rounds": 120, "ticks": 120_000}
    records = []
    for seed in range(3):
        records.append({"config": {**base, "seed": seed, "method": "oracle"},
                        "result": {"oracle": 0.8, "cpu_seconds": 1.0}})
        # c45 reaches the oracle's 0.8 at 16 and stays; oc1 at 8 (0.78 / 0.8 >= 0.95); knn never stays
        for clf, curve in (("c45", {4: 0.0, 8: 0.5, 16: 0.8, 32: 0.8}), ("oc1", {4: 0.1, 8: 0.78, 16: 0.8, 32: 0.8}),
                           ("knn", {4: 0.8, 8: 0.8, 16: 0.8, 32: 0.4})):
            records.append({"config": {**base, "seed": seed, "method": "hierarchical", "classifier": clf},
                            "result": _teaching(curve)})
    summary = report(records, tmp_path)
    s = summary["servo"]
    assert s["oracle_success"] == pytest.approx(0.8) and s["seeds"] == 3
    assert s["c45"]["examples_to_95_of_oracle"]["median"] == 16 and s["c45"]["verdict"] is None
    assert s["oc1"]["examples_to_95_of_oracle"]["median"] == 8
    assert s["oc1"]["ratio_to_c45"]["median"] == 0.5 and s["oc1"]["verdict"] == "fewer examples than c45"
    assert s["knn"]["examples_to_95_of_oracle"]["never"] == 3 and s["knn"]["verdict"] == "more examples than c45"
    assert s["knn"]["relative_at_top"] == 0.5
    text = (tmp_path / "report.md").read_text()
    assert text.startswith("# classifiers v2:") and "| servo | oc1 | 8 [8, 8] (0/3 never) | 0.5 [0.5, 0.5] |" in text
    assert (tmp_path / "servo.png").stat().st_size > 1000
    json.dumps(summary, allow_nan=False)


def test_the_verdict_reads_the_interval_of_the_ratio() -> None:
    assert cv2.verdict({"median": 0.7, "interval": [0.5, 1.0], "seeds": 5}) == "not decided (the interval contains 1)"
    assert cv2.verdict({"median": 2.0, "interval": [1.4, 2.8], "seeds": 3}) == "more examples than c45"
    assert cv2.verdict({"median": 2.0, "interval": [2.0, 2.0], "seeds": 2}) == "not decided (2 of the 3 seeds a verdict needs)"
    assert cv2.verdict({"median": None, "interval": [None, None], "seeds": 0}).startswith("not decided (no seed")
    assert cv2.verdict(None).startswith("not decided")

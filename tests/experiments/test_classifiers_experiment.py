"""The ``classifiers`` experiment: its grid, its runs on small configs, the ARFF reader, and its report."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hitab.experiments import Options, get
from hitab.experiments.classifiers import CLASSIFIERS, configs, report, run
from hitab.learn.weka import SAMPLES, find_weka, read_arff


def test_found_by_name_and_the_grid_covers_every_part_and_classifier():
    exp = get("classifiers")
    assert exp.run is run and "J48" in exp.rule
    full = configs(Options())
    parts = {c["part"] for c in full}
    assert parts == {"synthetic", "weka", "demo", "loop"}
    assert {c["classifier"] for c in full if c["part"] == "weka"} == {*CLASSIFIERS, "j48"}
    assert {c["classifier"] for c in full if c["part"] == "loop"} == set(CLASSIFIERS)
    assert len(configs(Options(quick=True))) < len(full)
    assert all("seed" in c for c in full)


def test_a_synthetic_run_measures_every_classifier_and_the_report_reads_it(tmp_path: Path):
    cfg = {"part": "synthetic", "task": "sequential", "n": 60, "seed": 0}
    got = run(cfg)
    assert set(got) == {"n", *CLASSIFIERS}
    for name in CLASSIFIERS:
        r = got[name]
        assert 0 <= r["accuracy"] <= 1 and r["fit_seconds"] >= 0 and r["predict_1_seconds"] > 0
        assert r["predict_10000_seconds_per_agent"] > 0 and r["size"] >= 1 and r["fit_peak_bytes"] > 0
    # The sequential task: only the classifier reading history gets the turns right.
    assert got["hmm"]["turn_accuracy"] > 0.95
    assert got["c45"]["turn_accuracy"] < 0.75
    summary = report([{"config": cfg, "result": got, "seconds": 0.0}], tmp_path)
    text = (tmp_path / "report.md").read_text()
    assert "### sequential" in text and "| hmm |" in text and "fit slope" in text
    assert (tmp_path / "fit-time-sequential.png").stat().st_size > 1000
    assert set(summary["synthetic"]["sequential"]) == set(CLASSIFIERS)


@pytest.mark.skipif(not (SAMPLES / "iris.arff").is_file(), reason="Debian's weka package (its sample data) is absent")
def test_the_weka_samples_are_read_and_cross_validated(tmp_path: Path):
    soy = read_arff(SAMPLES / "soybean.arff")  # quoted values, many missing ones
    assert soy.X.shape == (683, 35) and np.unique(soy.y).size == 19 and set(soy.kinds) == {"categorical"}
    r = run({"part": "weka", "dataset": "iris", "classifier": "oc1", "seed": 0})
    assert r["folds"] == 10 and r["accuracy"] > 0.9
    if find_weka() is not None:
        j = run({"part": "weka", "dataset": "iris", "classifier": "j48", "seed": 0})
        assert j["accuracy"] > 0.9 and j["size"] == 9
    with pytest.raises(ValueError, match="unknown Weka data set"):
        run({"part": "weka", "dataset": "mnist", "classifier": "c45", "seed": 0})

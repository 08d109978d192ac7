"""C45 against Weka's J48: stored J48 output (always) and a live J48 run (where Weka is installed)."""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

from hitab.learn.c45 import C45
from hitab.learn.weka import find_weka, run_j48, tree_size, tree_text, write_arff

DATA = Path(__file__).resolve().parent / "data"
sys.path.insert(0, str(DATA))
from make_j48_fixtures import OPTIONS, datasets  # noqa: E402

PARAMS = {
    "default": {},
    "unpruned": {"prune": False},
    "no_raising": {"subtree_raising": False},
    "c0.1_m5": {"confidence": 0.1, "min_leaf": 5},
}
TREES = json.loads((DATA / "j48_trees.json").read_text())
CV = json.loads((DATA / "j48_cv.json").read_text())
SETS = datasets()


@pytest.mark.parametrize("opt", sorted(OPTIONS))
@pytest.mark.parametrize("name", sorted(SETS))
def test_same_tree_as_j48(name: str, opt: str) -> None:
    X, labels, kinds, names, _classes = SETS[name]
    tree = C45(feature_kinds=kinds, **PARAMS[opt]).fit(X, labels)
    expected = TREES[name][opt]
    text = tree.to_text(names)
    assert text == expected["tree"], f"C45:\n{text}\n\nJ48:\n{expected['tree']}"
    assert (tree.get_n_leaves(), tree.node_count_) == (expected["leaves"], expected["size"])


@pytest.mark.parametrize("name", sorted(SETS))
def test_same_10_fold_predictions_as_j48(name: str) -> None:
    X, labels, kinds, _names, _classes = SETS[name]
    lab = np.array(labels)
    folds = np.arange(len(lab)) % 10
    pred = np.empty(len(lab), dtype=object)
    for f in range(10):
        tr, te = folds != f, folds == f
        pred[te] = C45(feature_kinds=kinds).fit(X[tr], lab[tr]).predict(X[te])
    expected = CV[name]
    assert list(pred) == expected["predicted"]
    assert np.mean(pred == lab) == pytest.approx(expected["accuracy"])


WEKA = find_weka()


@pytest.mark.skipif(WEKA is None, reason="no Weka jar installed (apt-get install weka, or set HITAB_WEKA_JAR)")
@pytest.mark.parametrize("seed", range(6))
def test_live_j48_on_fresh_data(seed: int) -> None:
    """New random mixed-kind data with missing values each seed; J48 must print the same tree."""
    assert WEKA is not None
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(30, 400))
    k = int(rng.integers(2, 6))
    X = np.column_stack(
        [
            rng.normal(size=n).round(2),
            rng.integers(0, int(rng.integers(2, 6)), size=n),
            rng.integers(0, 2, size=n),
            rng.uniform(-5, 5, size=n),
            rng.integers(0, 8, size=n),
        ]
    ).astype(float)
    kinds = ["continuous", "categorical", "boolean", "continuous", "continuous"]
    score = X[:, 0] + (X[:, 1] == 1) - X[:, 2] * 0.7 + X[:, 3] / 4 + rng.normal(scale=0.5, size=n)
    y = np.digitize(score, np.quantile(score, np.linspace(0, 1, k + 1)[1:-1]))
    X[rng.random(X.shape) < rng.uniform(0, 0.25)] = np.nan
    labels = [f"c{v}" for v in y]
    classes = sorted(set(labels))
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "t.arff"
        path.write_text(write_arff(X, labels, kinds, classes=classes))
        for flags, params in (([], {}), (["-U"], {"prune": False}), (["-S"], {"subtree_raising": False})):
            out = run_j48(path, flags, classpath=WEKA)
            tree = C45(feature_kinds=kinds, **params).fit(X, labels)
            assert tree.to_text() == tree_text(out), f"{flags}\nC45:\n{tree.to_text()}\nJ48:\n{tree_text(out)}"
            assert (tree.get_n_leaves(), tree.node_count_) == tree_size(out)

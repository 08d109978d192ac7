"""Weka's ARFF files and J48, read and run by ``hitab.learn.weka`` (live J48 where Weka is installed)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hitab.learn.c45 import C45
from hitab.learn.weka import (
    SAMPLES,
    cv_accuracy,
    find_weka,
    predictions,
    read_arff,
    run_j48,
    tree_size,
    tree_text,
    write_arff,
)

WEKA = find_weka()
live = pytest.mark.skipif(WEKA is None, reason="no Weka jar installed (apt-get install weka, or set HITAB_WEKA_JAR)")


def _mixed(n: int = 40) -> tuple[np.ndarray, list[str], list[str]]:
    rng = np.random.default_rng(3)
    X = np.column_stack([rng.normal(size=n), rng.choice([0.0, 2.0, 5.0], size=n), rng.integers(0, 2, size=n)])
    X[rng.random(X.shape) < 0.1] = np.nan
    labels = ["yes" if (x0 > 0) != (x2 == 1) else "no" for x0, _, x2 in X]
    return X, labels, ["continuous", "categorical", "boolean"]


def test_what_write_arff_writes_read_arff_reads_back(tmp_path: Path) -> None:
    X, labels, kinds = _mixed()
    path = tmp_path / "mixed.arff"
    path.write_text(write_arff(X, labels, kinds, names=["d", "colour", "lit"], classes=["no", "yes"], relation="m"))
    got = read_arff(path)
    assert got.kinds == kinds and got.names == ["d", "colour", "lit"] and got.classes == ["no", "yes"]
    assert got.relation == "m" and got.labels == labels and got.values[1] == ["0", "2", "5"]
    assert np.array_equal(got.X[:, [0, 2]], X[:, [0, 2]], equal_nan=True)
    # A categorical column's codes are the places of its declared values: 0, 2, 5 read as 0, 1, 2.
    back = np.array([{0.0: 0.0, 2.0: 1.0, 5.0: 2.0}.get(v, math.nan) for v in X[:, 1]])
    assert np.array_equal(got.X[:, 1], back, equal_nan=True)


def test_a_declared_category_missing_from_the_rows_is_still_declared(tmp_path: Path) -> None:
    X = np.array([[0.0], [1.0]])
    text = write_arff(X, ["a", "b"], ["categorical"], categories=[[0, 1, 7]])
    assert "@attribute x0 {0,1,7}" in text


@pytest.mark.parametrize("body, message", [
    ("@attribute a numeric\n@attribute class {x,y}\n@data\n1,x,3\n", "data row 1 has 3 values, expected 2"),
    ("@attribute a {p,q}\n@attribute class {x,y}\n@data\nr,x\n", "row 1, 'a': 'r' is not one of ['p', 'q']"),
    ("@attribute a numeric\n@attribute class {x,y}\n@data\nfive,x\n", "row 1, 'a': expected a number, got 'five'"),
    ("@attribute a string\n@attribute class {x,y}\n@data\nhi,x\n", "attribute 'a' is string; only nominal and numeric"),
    ("@attribute a numeric\n@attribute class numeric\n@data\n1,2\n", "the class (the last attribute, 'class') must be nominal"),
    ("@attribute a numeric\n@attribute class {x,y}\n@data\n{0 1, 1 x}\n", "data row 1 is sparse"),
    ("@relation empty\n", "expected @attribute lines and @data rows"),
])
def test_bad_arff_is_refused_naming_the_file_and_the_place(tmp_path: Path, body: str, message: str) -> None:
    path = tmp_path / "bad.arff"
    path.write_text(body)
    with pytest.raises(ValueError) as e:
        read_arff(path)
    assert str(e.value).startswith(f"{path}: ") and message in str(e.value)


def test_rows_without_a_class_are_left_out(tmp_path: Path) -> None:
    path = tmp_path / "t.arff"
    path.write_text("@attribute 'a b' numeric\n@attribute class {x,y}\n@data\n1,x\n2,?\n% a comment\n3,'y'\n")
    got = read_arff(path)
    assert got.names == ["a b"] and got.X[:, 0].tolist() == [1.0, 3.0] and got.labels == ["x", "y"]


@pytest.mark.skipif(not (SAMPLES / "soybean.arff").is_file(), reason="Debian's weka package (its sample data) is absent")
def test_weka_samples_are_read() -> None:
    vote = read_arff(SAMPLES / "vote.arff")
    assert vote.X.shape == (435, 16) and vote.classes == ["democrat", "republican"]
    assert set(vote.kinds) == {"categorical"} and np.isnan(vote.X).any()


@live
def test_j48_live_tree_predictions_and_cross_validation(tmp_path: Path) -> None:
    assert WEKA is not None
    X, labels, kinds = _mixed(80)
    train, test = tmp_path / "tr.arff", tmp_path / "te.arff"
    train.write_text(write_arff(X[:60], labels[:60], kinds, classes=["no", "yes"], categories=[None, [0, 2, 5], None]))
    test.write_text(write_arff(X[60:], labels[60:], kinds, classes=["no", "yes"], categories=[None, [0, 2, 5], None]))
    out = run_j48(train, classpath=WEKA)
    tree = C45(feature_kinds=kinds).fit(X[:60], labels[:60])
    assert tree_text(out) == tree.to_text() and tree_size(out) == (tree.get_n_leaves(), tree.node_count_)
    pred, dist = predictions(run_j48(train, classpath=WEKA, test=test, predictions=True))
    assert len(pred) == 20 and all(len(d) == 2 and abs(sum(d) - 1) < 0.01 for d in dist)
    assert [["no", "yes"][i] for i in pred] == list(tree.predict(X[60:]))
    acc = cv_accuracy(run_j48(train, ["-C", "0.25"], classpath=WEKA, folds=5, seed=2))
    assert 0 <= acc <= 1


def test_j48_output_without_a_tree_is_refused() -> None:
    for read in (tree_text, tree_size, cv_accuracy):
        with pytest.raises(ValueError, match=r"J48's output|no J48 tree"):
            read("Exception in thread main: java.lang.OutOfMemoryError\n")

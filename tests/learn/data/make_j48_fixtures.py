"""Run Weka's J48 on the comparison data sets and store what it printed and predicted.

    .venv/bin/python tests/learn/data/make_j48_fixtures.py

Needs Java and a Weka jar (see ``hitab.learn.weka.find_weka`` for where it is
looked for). Writes the synthetic data sets as ARFF beside this file, J48's trees
for several option sets to ``j48_trees.json`` and J48's 10-fold
predictions (fold = row index mod 10) to ``j48_cv.json``.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from sklearn.datasets import load_breast_cancer, load_iris, load_wine

from hitab.learn.weka import (
    find_weka,
    predictions,
    read_arff,
    run_j48,
    tree_size,
    tree_text,
    write_arff,
)

HERE = Path(__file__).resolve().parent

OPTIONS = {"default": [], "unpruned": ["-U"], "no_raising": ["-S"], "c0.1_m5": ["-C", "0.1", "-M", "5"]}
SYNTHETIC = {"synth_a": (0, 60, 3, 0.1), "synth_b": (1, 200, 4, 0.2), "synth_c": (2, 500, 5, 0.05), "synth_d": (4, 150, 3, 0.3)}


def datasets() -> dict[str, tuple[np.ndarray, list[str], list[str], list[str], list[str]]]:
    out = {}
    for name, loader in (("iris", load_iris), ("wine", load_wine), ("breast_cancer", load_breast_cancer)):
        X, y = loader(return_X_y=True)
        labels = [f"c{int(v)}" for v in y]
        m = X.shape[1]
        out[name] = (X, labels, ["continuous"] * m, [f"x{j}" for j in range(m)], sorted(set(labels)))
    for name, (seed, n, k, miss) in SYNTHETIC.items():
        path = HERE / f"{name}.arff"
        if not path.exists():
            X, y, kinds = synthetic(seed, n, k, miss)
            path.write_text(write_arff(X, [f"c{int(v)}" for v in y], kinds, classes=[f"c{i}" for i in range(k)],
                                       relation=name))
        d = read_arff(path)
        out[name] = (d.X, d.labels, d.kinds, d.names, d.classes)
    return out


def synthetic(seed: int, n: int, n_classes: int, missing: float) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Demonstration-like data: continuous, categorical and boolean columns, some values missing."""
    rng = np.random.default_rng(seed)
    c1 = rng.normal(size=n)
    c2 = rng.uniform(0, 10, size=n).round(1)
    cat = rng.integers(0, 4, size=n).astype(float)
    b = rng.integers(0, 2, size=n).astype(float)
    c3 = rng.integers(0, 20, size=n).astype(float)
    score = c1 + (cat == 2) * 1.5 - b * 0.8 + c2 / 5 + rng.normal(scale=0.7, size=n)
    y = np.digitize(score, np.quantile(score, np.linspace(0, 1, n_classes + 1)[1:-1]))
    X = np.column_stack([c1, c2, cat, b, c3])
    X[rng.random(X.shape) < missing] = np.nan
    return X, y, ["continuous", "continuous", "categorical", "boolean", "continuous"]


def main() -> None:
    cp = find_weka()
    if cp is None:
        sys.exit("no Weka jar found")
    out = subprocess.run(["java", "-cp", cp[0], "weka.core.Version"], capture_output=True, text=True).stdout
    version = "Weka " + out.split()[0]
    trees: dict = {"weka": version}
    cv: dict = {"weka": version}
    tmp = Path(tempfile.mkdtemp())
    for name, (X, labels, kinds, names, classes) in datasets().items():
        (tmp / "t.arff").write_text(write_arff(X, labels, kinds, names=names, classes=classes))
        trees[name] = {}
        for opt, flags in OPTIONS.items():
            out = run_j48(tmp / "t.arff", flags, classpath=cp)
            leaves, size = tree_size(out)
            trees[name][opt] = {"tree": tree_text(out), "leaves": leaves, "size": size}
        folds = np.arange(len(labels)) % 10
        pred = np.zeros(len(labels), dtype=int)
        lab = np.array(labels)
        for f in range(10):
            tr, te = folds != f, folds == f
            cats = [np.unique(X[tr][:, j][~np.isnan(X[tr][:, j])]) if k == "categorical" else None for j, k in enumerate(kinds)]
            Xte = X[te].copy()
            for j, k in enumerate(kinds):  # a value the training part never saw is unknown to both learners
                if k == "categorical":
                    Xte[~np.isin(Xte[:, j], cats[j]), j] = np.nan
            (tmp / "tr.arff").write_text(write_arff(X[tr], list(lab[tr]), kinds, names=names, classes=classes,
                                                    categories=cats))
            (tmp / "te.arff").write_text(write_arff(Xte, list(lab[te]), kinds, names=names, classes=classes,
                                                    categories=cats))
            p, _ = predictions(run_j48(tmp / "tr.arff", classpath=cp, test=tmp / "te.arff", predictions=True))
            pred[te] = p
        acc = float(np.mean(np.array(classes)[pred] == lab))
        cv[name] = {"predicted": [classes[i] for i in pred], "accuracy": acc}
        print(name, "10-fold accuracy", round(acc, 4))
    (HERE / "j48_trees.json").write_text(json.dumps(trees, indent=1) + "\n")
    (HERE / "j48_cv.json").write_text(json.dumps(cv) + "\n")


if __name__ == "__main__":
    main()

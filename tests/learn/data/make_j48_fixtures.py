"""Run Weka's J48 on the comparison data sets and store what it printed and predicted.

    .venv/bin/python tests/learn/data/make_j48_fixtures.py

Needs Java and a Weka jar (see ``tests/learn/weka.py`` for where it is looked
for). Writes the synthetic data sets as ARFF beside this file, J48's trees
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

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
from weka import arff, find_weka, predictions, read_arff, run_j48, synthetic, tree_size, tree_text  # noqa: E402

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
            path.write_text(arff(X, [f"c{int(v)}" for v in y], kinds, classes=[f"c{i}" for i in range(k)], relation=name))
        out[name] = read_arff(path.read_text())
    return out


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
        (tmp / "t.arff").write_text(arff(X, labels, kinds, names=names, classes=classes))
        trees[name] = {}
        for opt, flags in OPTIONS.items():
            out = run_j48(cp, tmp / "t.arff", flags)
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
            (tmp / "tr.arff").write_text(arff(X[tr], list(lab[tr]), kinds, names=names, classes=classes, categories=cats))
            (tmp / "te.arff").write_text(arff(Xte, list(lab[te]), kinds, names=names, classes=classes, categories=cats))
            p, _ = predictions(run_j48(cp, tmp / "tr.arff", test=tmp / "te.arff", predictions=True))
            pred[te] = p
        acc = float(np.mean(np.array(classes)[pred] == lab))
        cv[name] = {"predicted": [classes[i] for i in pred], "accuracy": acc}
        print(name, "10-fold accuracy", round(acc, 4))
    (HERE / "j48_trees.json").write_text(json.dumps(trees, indent=1) + "\n")
    (HERE / "j48_cv.json").write_text(json.dumps(cv) + "\n")


if __name__ == "__main__":
    main()

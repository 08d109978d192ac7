"""Talking to Weka's J48: ARFF writing, running J48, reading its tree and predictions.

Used by the fixture maker (``tests/learn/data/make_j48_fixtures.py``) and by
the live comparison test, which runs only where a Weka jar is installed.
"""

from __future__ import annotations

import math
import os
import re
import subprocess
from collections.abc import Sequence
from pathlib import Path

import numpy as np

CANDIDATE_JARS = [
    os.environ.get("HITAB_WEKA_JAR", ""),
    "/usr/share/java/weka.jar",
    str(Path.home() / ".m2/repository/nz/ac/waikato/cms/weka/weka-stable/3.8.7/weka-stable-3.8.7.jar"),
]


def find_weka() -> list[str] | None:
    """The classpath of an installed Weka, or None (the live tests skip then)."""
    jar = next((j for j in CANDIDATE_JARS if j and Path(j).is_file()), None)
    if jar is None:
        return None
    cp = [jar]
    m2 = Path.home() / ".m2/repository"
    if "m2" in jar and m2.is_dir():  # Maven's weka-stable needs its dependencies beside it
        cp += [str(p) for p in m2.rglob("*.jar") if "weka" not in p.name]
    return cp


def arff(
    X: np.ndarray,
    y: Sequence[object],
    kinds: Sequence[str],
    *,
    names: Sequence[str] | None = None,
    classes: Sequence[object] | None = None,
    categories: Sequence[Sequence[float] | None] | None = None,
    relation: str = "hitab",
) -> str:
    """ARFF text for ``X``, ``y``; categorical columns declare their codes in increasing order."""
    n, m = X.shape
    names = list(names) if names is not None else [f"x{j}" for j in range(m)]
    classes = list(classes) if classes is not None else sorted(set(y), key=str)
    lines = [f"@relation {relation}", ""]
    for j, kind in enumerate(kinds):
        if kind == "categorical":
            col = X[:, j]
            cats = categories[j] if categories is not None and categories[j] is not None else np.unique(col[~np.isnan(col)])
            vals = ",".join(str(int(v)) for v in cats)
            lines.append(f"@attribute {names[j]} {{{vals}}}")
        elif kind == "boolean":
            lines.append(f"@attribute {names[j]} {{false,true}}")
        else:
            lines.append(f"@attribute {names[j]} numeric")
    lines.append("@attribute class {" + ",".join(str(c) for c in classes) + "}")
    lines += ["", "@data"]
    for i in range(n):
        cells = []
        for j, kind in enumerate(kinds):
            v = float(X[i, j])
            if math.isnan(v):
                cells.append("?")
            elif kind == "categorical":
                cells.append(str(int(v)))
            elif kind == "boolean":
                cells.append("true" if v else "false")
            else:
                cells.append(repr(v))
        cells.append(str(y[i]))
        lines.append(",".join(cells))
    return "\n".join(lines) + "\n"


def run_j48(cp: Sequence[str], train: Path, options: Sequence[str] = (), test: Path | None = None, predictions: bool = False) -> str:
    """J48's printed output for ``train`` (and predictions on ``test`` with ``predictions``)."""
    cmd = ["java", "-cp", os.pathsep.join(cp), "weka.classifiers.trees.J48", "-t", str(train), *options]
    if test is not None:
        cmd += ["-T", str(test)]
    else:
        cmd += ["-no-cv"]
    if predictions:
        cmd += ["-p", "0", "-distribution"]
    return subprocess.run(cmd, check=True, capture_output=True, text=True, timeout=120).stdout


def tree_text(output: str) -> str:
    """The tree lines of J48's output, as :meth:`C45.to_text` prints them."""
    m = re.search(r"J48 (?:un)?pruned tree\n-+\n(.*?)\n\nNumber of Leaves", output, re.S)
    if m is None:
        raise ValueError(f"no J48 tree in output:\n{output}")
    body = m.group(1)
    return body if body.startswith(":") else "\n" + body.lstrip("\n")


def tree_size(output: str) -> tuple[int, int]:
    """(number of leaves, size of the tree) from J48's output."""
    leaves = int(re.search(r"Number of Leaves\s*:\s*(\d+)", output).group(1))  # type: ignore[union-attr]
    size = int(re.search(r"Size of the tree\s*:\s*(\d+)", output).group(1))  # type: ignore[union-attr]
    return leaves, size


def predictions(output: str) -> tuple[list[int], list[list[float]]]:
    """Predicted class indices and distributions from ``-p 0 -distribution`` output."""
    pred: list[int] = []
    dist: list[list[float]] = []
    for line in output.splitlines():
        m = re.match(r"\s*\d+\s+\S+\s+(\d+):\S*\s+(?:\+\s+)?(\S+)\s*$", line)
        if m:
            pred.append(int(m.group(1)) - 1)
            dist.append([float(v.strip("*")) for v in m.group(2).split(",")])
    return pred, dist


def read_arff(text: str) -> tuple[np.ndarray, list[str], list[str], list[str], list[str]]:
    """X, labels, kinds, attribute names and class values of an ARFF file written by :func:`arff`."""
    names: list[str] = []
    kinds: list[str] = []
    rows: list[list[str]] = []
    in_data = False
    for line in text.splitlines():
        line = line.strip()
        if not line or line.startswith("%"):
            continue
        if in_data:
            rows.append(line.split(","))
        elif line.lower().startswith("@attribute"):
            _, name, kind = line.split(None, 2)
            names.append(name)
            if kind == "{false,true}":
                kinds.append("boolean")
            elif kind.startswith("{"):
                kinds.append("categorical" if name != "class" else "class:" + kind)
            else:
                kinds.append("continuous")
        elif line.lower() == "@data":
            in_data = True
    classes = kinds[-1][len("class:{") : -1].split(",")
    kinds, names = kinds[:-1], names[:-1]

    def cell(v: str, kind: str) -> float:
        if v == "?":
            return math.nan
        if kind == "boolean":
            return 1.0 if v == "true" else 0.0
        return float(v)

    X = np.array([[cell(v, k) for v, k in zip(r[:-1], kinds, strict=True)] for r in rows])
    return X, [r[-1] for r in rows], kinds, names, classes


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

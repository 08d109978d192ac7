"""Weka's ARFF files and its J48, the reference ``C45`` builds the same trees as.

- ``read_arff(path)``: an ARFF file as hitab columns. Numeric attributes are
  ``continuous``; a nominal one is ``boolean`` when it is declared
  ``{false,true}`` and ``categorical`` otherwise, its values coded by their
  place in the declaration; ``?`` is a missing value (NaN); the class is the
  last attribute and must be nominal.
- ``write_arff(X, labels, kinds)``: the other way, for handing data to Weka
  (categorical columns declare their codes in increasing order), so that
  ``read_arff`` gives back the same columns.
- ``find_weka()`` and ``run_j48(train, options)``: J48 run by Java, with
  ``tree_text``, ``tree_size``, ``predictions`` and ``cv_accuracy`` reading
  what it printed.

Dense ARFF only (sparse rows and string, date or relational attributes are
refused with the file and attribute named), as Weka's sample sets are.
"""

from __future__ import annotations

import csv
import math
import os
import re
import subprocess
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = [
    "J48",
    "SAMPLES",
    "Arff",
    "cv_accuracy",
    "find_weka",
    "predictions",
    "read_arff",
    "run_j48",
    "tree_size",
    "tree_text",
    "write_arff",
]

J48 = "weka.classifiers.trees.J48"
SAMPLES = Path("/usr/share/doc/weka/examples")
"""Where Debian's weka package installs Weka's sample data sets."""


def _candidate_jars() -> list[Path]:
    found = [Path(os.environ["HITAB_WEKA_JAR"])] if os.environ.get("HITAB_WEKA_JAR") else []
    return [*found, Path("/usr/share/java/weka.jar"),
            Path.home() / ".m2/repository/nz/ac/waikato/cms/weka/weka-stable/3.8.7/weka-stable-3.8.7.jar"]


def find_weka() -> list[str] | None:
    """The classpath of an installed Weka (``$HITAB_WEKA_JAR`` first, then Debian's and Maven's), or None."""
    jar = next((j for j in _candidate_jars() if j.is_file()), None)
    if jar is None:
        return None
    cp = [str(jar)]
    m2 = Path.home() / ".m2/repository"
    if ".m2" in jar.parts and m2.is_dir():  # Maven's weka-stable needs its dependencies beside it
        cp += [str(p) for p in m2.rglob("*.jar") if "weka" not in p.name]
    return cp


# ------------------------------------------------------------------------------------------------ ARFF
@dataclass(frozen=True)
class Arff:
    """An ARFF file's rows as hitab columns: ``X[:, j]`` is attribute ``names[j]`` of kind ``kinds[j]``.

    ``y[i]`` is the place of row ``i``'s class in ``classes``; ``values[j]`` are
    the declared values of a nominal attribute (None for a numeric one), whose
    codes in ``X`` are their places there.
    """

    X: np.ndarray
    y: np.ndarray
    kinds: list[str]
    names: list[str]
    classes: list[str]
    values: list[list[str] | None] = field(repr=False)
    relation: str = ""

    @property
    def labels(self) -> list[str]:
        """Each row's class value."""
        return [self.classes[int(i)] for i in self.y]


def _cells(line: str) -> list[str]:
    """One ARFF line split at commas outside quotes, each cell unquoted and stripped."""
    row = next(csv.reader([line], skipinitialspace=True, quotechar="'"))
    return [c.strip().strip('"') for c in row]


def _attribute(path: str, rest: str) -> tuple[str, list[str] | None]:
    if rest.startswith(("'", '"')):
        q = rest[0]
        end = rest.index(q, 1)
        name, typ = rest[1:end], rest[end + 1:].strip()
    else:
        name, _, typ = rest.replace("\t", " ").partition(" ")
        typ = typ.strip()
    if typ.startswith("{"):
        return name, _cells(typ[1: typ.rindex("}")])
    if typ.lower() in ("numeric", "real", "integer"):
        return name, None
    raise ValueError(f"{path}: attribute {name!r} is {typ}; only nominal and numeric ones are read")


def read_arff(source: str | os.PathLike[str]) -> Arff:
    """The ARFF file at ``source``; rows whose class is missing are left out."""
    path = str(source)
    attrs: list[tuple[str, list[str] | None]] = []
    rows: list[list[str]] = []
    relation = ""
    in_data = False
    for raw in Path(path).read_text(encoding="utf-8", errors="replace").splitlines():
        line = raw.strip()
        if not line or line.startswith("%"):
            continue
        low = line.lower()
        if in_data:
            if line.startswith("{"):
                raise ValueError(f"{path}: data row {len(rows) + 1} is sparse ({{index value, …}}); only dense rows are read")
            rows.append(_cells(line))
        elif low.startswith("@attribute"):
            attrs.append(_attribute(path, line[len("@attribute"):].strip()))
        elif low.startswith("@relation"):
            relation = line[len("@relation"):].strip().strip("'\"")
        elif low.startswith("@data"):
            in_data = True
    if not attrs or not rows:
        raise ValueError(f"{path}: expected @attribute lines and @data rows")
    cols = np.full((len(rows), len(attrs)), np.nan)
    for i, row in enumerate(rows):
        if len(row) != len(attrs):
            raise ValueError(f"{path}: data row {i + 1} has {len(row)} values, expected {len(attrs)}")
        for j, (cell, (name, values)) in enumerate(zip(row, attrs, strict=True)):
            if cell == "?":
                continue
            if values is None:
                try:
                    cols[i, j] = float(cell)
                except ValueError:
                    raise ValueError(f"{path}: row {i + 1}, {name!r}: expected a number, got {cell!r}") from None
            else:
                if cell not in values:
                    raise ValueError(f"{path}: row {i + 1}, {name!r}: {cell!r} is not one of {values}")
                cols[i, j] = values.index(cell)
    class_name, classes = attrs[-1]
    if classes is None:
        raise ValueError(f"{path}: the class (the last attribute, {class_name!r}) must be nominal")
    keep = ~np.isnan(cols[:, -1])
    kinds = ["continuous" if v is None else "boolean" if v == ["false", "true"] else "categorical"
             for _, v in attrs[:-1]]
    return Arff(X=cols[keep, :-1], y=cols[keep, -1].astype(np.int64), kinds=kinds, names=[n for n, _ in attrs[:-1]],
                classes=classes, values=[v for _, v in attrs[:-1]], relation=relation)


def write_arff(
    X: np.ndarray,
    labels: Sequence[object],
    kinds: Sequence[str],
    *,
    names: Sequence[str] | None = None,
    classes: Sequence[object] | None = None,
    categories: Sequence[Sequence[float] | None] | None = None,
    relation: str = "hitab",
) -> str:
    """ARFF text for ``X`` and each row's class label; categorical columns declare their codes in increasing order.

    ``categories[j]`` declares column ``j``'s codes (default: those it holds),
    as a test part must when a code appears only in the training part.
    """
    n, m = X.shape
    names = list(names) if names is not None else [f"x{j}" for j in range(m)]
    classes = list(classes) if classes is not None else sorted(set(labels), key=str)
    lines = [f"@relation {relation}", ""]
    for j, kind in enumerate(kinds):
        if kind == "categorical":
            col = X[:, j]
            given = categories[j] if categories is not None else None
            cats = given if given is not None else np.unique(col[~np.isnan(col)])
            lines.append(f"@attribute {names[j]} {{{','.join(str(int(v)) for v in cats)}}}")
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
        cells.append(str(labels[i]))
        lines.append(",".join(cells))
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------------------------------- J48
def run_j48(
    train: str | os.PathLike[str],
    options: Sequence[str] = (),
    *,
    classpath: Sequence[str] | None = None,
    test: str | os.PathLike[str] | None = None,
    folds: int | None = None,
    seed: int = 1,
    predictions: bool = False,
    memory: str | None = None,
    timeout: float = 120,
) -> str:
    """What J48 prints, trained on the ARFF file ``train`` with Weka's ``options`` (such as ``-U``, ``-C 0.1``).

    With ``test``: evaluated on that file; with ``folds``: ``folds``-fold
    cross-validation shuffled by ``seed`` (Weka's ``-x``, ``-s``); otherwise
    no evaluation beyond the tree. ``predictions`` adds each test row's
    prediction and distribution (``-p 0 -distribution``); ``memory`` caps
    Java's heap (``-Xmx``).
    """
    cp = classpath if classpath is not None else find_weka()
    if cp is None:
        raise FileNotFoundError("no Weka jar found: apt-get install weka, or set HITAB_WEKA_JAR to weka.jar")
    cmd = ["java", *([f"-Xmx{memory}"] if memory else []), "-cp", os.pathsep.join(cp), J48, "-t", str(train), *options]
    if test is not None:
        cmd += ["-T", str(test)]
    elif folds is not None:
        cmd += ["-x", str(folds), "-s", str(seed)]
    else:
        cmd += ["-no-cv"]
    if predictions:
        cmd += ["-p", "0", "-distribution"]
    return subprocess.run(cmd, check=True, capture_output=True, text=True, timeout=timeout).stdout


def tree_text(output: str) -> str:
    """The tree lines of J48's output, as ``C45.to_text`` prints them."""
    m = re.search(r"J48 (?:un)?pruned tree\n-+\n(.*?)\n\nNumber of Leaves", output, re.S)
    if m is None:
        raise ValueError(f"no J48 tree in output:\n{output}")
    body = m.group(1)
    return body if body.startswith(":") else "\n" + body.lstrip("\n")


def tree_size(output: str) -> tuple[int, int]:
    """(number of leaves, size of the tree) from J48's output."""
    leaves = re.search(r"Number of Leaves\s*:\s*(\d+)", output)
    size = re.search(r"Size of the tree\s*:\s*(\d+)", output)
    if leaves is None or size is None:
        raise ValueError(f"no tree size in J48's output:\n{output}")
    return int(leaves.group(1)), int(size.group(1))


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


def cv_accuracy(output: str) -> float:
    """The share of rows classified right in the stratified cross-validation of J48's output (``folds``)."""
    cv = output[output.find("Stratified cross-validation"):]
    m = re.search(r"Correctly Classified Instances\s+\d+\s+([\d.]+)\s*%", cv)
    if m is None:
        raise ValueError(f"no cross-validation in J48's output:\n{output}")
    return float(m.group(1)) / 100

"""``classifiers``: which transition classifier to use, and what each costs.

Every registered classifier (``c45``, ``oc1``, ``hmm``, ``svm``, ``knn``,
``cart``, ``forest``) on four kinds of data, each a part of the grid:

- ``synthetic``: made-up transition data where the structure is known: an
  ``axis`` task (thresholds on a distance and an angle, C4.5's home ground),
  an ``oblique`` one (two classes split by a hyperplane at an angle to every
  axis, 5% of labels flipped) and a ``sequential`` one (a corridor whose
  right turn depends on a light seen three ticks earlier; scored at every
  tick an agent decides). Training sizes 50 to 3,200; a 5,000-row test set.
  Here fit time against n, prediction cost per agent-tick at 1 and 10,000
  agents, and memory are measured.
- ``weka``: the ten classification data sets Weka ships as samples, 10-fold
  cross-validation shuffled by the seed; Weka's own J48 (run by Java, its own
  folds from the same seed) is the reference.
- ``demo``: the examples a scenario's scripted demonstrator records while it
  teaches the scenario's curriculum (with C4.5 in the loop, and four ticks of
  history recorded with each example), one data set per (HFA, state);
  k-fold cross-validation on half and all of each training fold.
- ``loop``: each classifier in the loop: the demonstrator teaches the servo
  and harvest scenarios with that classifier learning every state, then 50
  fresh episodes are judged; success against the examples it took.

Fit and prediction times are process CPU seconds (the machine is shared, so
wall time would measure the neighbours); memory is the peak Python-traced
allocation during one fit and the size of the model's JSON.
"""

from __future__ import annotations

import json
import math
import time
import tracemalloc
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hitab.experiments.registry import Experiment, Options, register
from hitab.experiments.report import fmt, line_plot, markdown_table, mean_ci

__all__ = ["CLASSIFIERS", "EXPERIMENT", "WEKA_DATASETS", "configs", "report", "run"]

CLASSIFIERS = ("c45", "oc1", "hmm", "svm", "knn", "cart", "forest")
HISTORY = 4  # the hmm's default: the current tick and four before it
WEKA_DATASETS = ("breast-cancer", "contact-lenses", "credit-g", "diabetes", "glass", "ionosphere", "iris", "labor",
                 "soybean", "vote")
WEKA_DIR = Path("/usr/share/doc/weka/examples")
WEKA_JAR = Path("/usr/share/java/weka.jar")
TASKS = ("axis", "oblique", "sequential")
SIZES = (50, 100, 200, 400, 800, 1600, 3200)
DEMO_SCENARIOS = ("servo", "forage", "patrol", "harvest")
LOOP_SCENARIOS = ("servo", "harvest")
TEST_ROWS = 5000

RULE = """\
Every classifier runs with its registered defaults, on every data set, and nothing is tuned for any of them:
`c45` J48's defaults (confidence 0.25, 2 cases a leaf, subtree raising); `oc1` twoing rule, 20 restarts, 5 random
jumps, 10% held out for cost-complexity pruning (0-SE); `hmm` 4 ticks of history, 3 hidden states per next state,
25 Baum-Welch iterations; `svm` RBF kernel with scikit-learn's C and gamma; `knn` k = 5; `cart` scikit-learn's tree
grown until pure; `forest` 100 trees. Each is given the seed of the run. J48 is Weka's own, `-C 0.25 -M 2`,
10-fold with `-s seed`. Memoryless classifiers see the current features only; `hmm` sees the current features and
the past blocks (absent, NaN, where a data set has none: then it is a per-class Gaussian mixture). All learners see
the same training rows and are scored on the same test rows."""


# ------------------------------------------------------------------------------------------------ the grid
def configs(options: Options) -> list[dict[str, Any]]:
    """The grid, seed by seed (so that a run cut short has every part at its first seeds).

    Full: synthetic data 2 seeds, the rest 1 (``--seeds N`` gives every part N). ``--quick``: two
    sizes, three Weka sets, servo only, one seed.
    """
    q = options.quick
    seeds = options.seeds_or(1 if q else 2)
    others = options.seeds_or(1)
    out: list[dict[str, Any]] = []
    for s in range(seeds):
        for task in TASKS:
            out += [{"part": "synthetic", "task": task, "n": n, "seed": s} for n in ((50, 400) if q else SIZES)]
        if s < others:
            for sc in ("servo",) if q else LOOP_SCENARIOS:
                out += [{"part": "loop", "scenario": sc, "classifier": c, "seed": s} for c in CLASSIFIERS]
            for sc in ("servo",) if q else DEMO_SCENARIOS:
                out.append({"part": "demo", "scenario": sc, "seed": s})
            for d in ("iris", "contact-lenses", "diabetes") if q else WEKA_DATASETS:
                out += [{"part": "weka", "dataset": d, "classifier": c, "seed": s} for c in (*CLASSIFIERS, "j48")]
    return out


def run(config: dict[str, Any]) -> dict[str, Any]:
    """One run of any part of the grid (a pure function of the config)."""
    part = config.get("part")
    if part == "synthetic":
        return _run_synthetic(config)
    if part == "weka":
        return _run_weka(config)
    if part == "demo":
        return _run_demo(config)
    if part == "loop":
        return _run_loop(config)
    raise ValueError(f"unknown part {part!r}; expected synthetic, weka, demo or loop")


# ----------------------------------------------------------------------------------------- measuring one fit
def _reads_history(name: str) -> int:
    from hitab.learn.classifiers import make_classifier

    return int(getattr(make_classifier(name), "history", 0))


def _inputs(name: str, X: np.ndarray, m: int) -> np.ndarray:
    """The columns a classifier reads: the current block, or all 1 + HISTORY blocks for one that reads history."""
    h = _reads_history(name)
    if not h:
        return X[:, :m]
    if X.shape[1] >= (1 + h) * m:
        return X[:, : (1 + h) * m]
    return np.hstack([X, np.full((X.shape[0], (1 + h) * m - X.shape[1]), np.nan)])


def _size(clf: Any) -> int:
    """Nodes of a tree (leaves + tests), support vectors, stored rows, or the forest's nodes."""
    est: Any = getattr(clf, "estimator_", None)
    if hasattr(est, "node_count_"):
        return int(est.node_count_)
    if est is None:
        if hasattr(clf, "models_"):  # hmm: parameters of every class's model
            return int(sum(mm.mu.size + mm.var.size + mm.A.size + mm.pi.size for mm in clf.models_))
        return 1
    if hasattr(est, "support_vectors_"):
        return int(est.support_vectors_.shape[0])
    if hasattr(est, "tree_"):
        return int(est.tree_.node_count)
    if hasattr(est, "estimators_"):
        return int(sum(t.tree_.node_count for t in est.estimators_))
    if hasattr(est, "n_samples_fit_"):
        return int(est.n_samples_fit_)
    return 1


def _measure(name: str, X: np.ndarray, y: np.ndarray, kinds: Sequence[str], periods: Sequence[float | None],
             seed: int, *, m: int, stay: int | None = None, costs: bool = False,
             X_cost: np.ndarray | None = None) -> tuple[Any, dict[str, Any]]:
    """Fit ``name`` on the columns it reads; its size, CPU seconds, traced peak memory and (optionally) predict costs."""
    from hitab.learn.classifiers import make_classifier

    h = _reads_history(name)
    Xin = _inputs(name, X, m)
    k = list(kinds[:m]) * (1 + h)
    p = list(periods[:m]) * (1 + h)
    def fit() -> Any:
        clf = make_classifier(name)
        if h and stay is not None:
            return clf.fit(Xin, y, kinds=k, periods=p, seed=seed, stay=stay)  # type: ignore[call-arg]
        return clf.fit(Xin, y, kinds=k, periods=p, seed=seed)

    t0 = time.process_time()
    clf = fit()
    fit_s = time.process_time() - t0
    out: dict[str, Any] = {"fit_seconds": fit_s, "size": _size(clf), "fit_peak_bytes": None,
                           "json_bytes": len(json.dumps(clf.to_json())) if clf.supports_json else None}
    if costs:
        # Memory in a second fit: tracing allocations slows Python code, so it is not timed.
        tracemalloc.start()
        fit()
        out["fit_peak_bytes"] = int(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
    if costs and X_cost is not None:
        Xc = _inputs(name, X_cost, m)
        one = Xc[:1]
        clf.predict(one)  # warm
        reps = 50
        t0 = time.process_time()
        for _ in range(reps):
            clf.predict(one)
        out["predict_1_seconds"] = (time.process_time() - t0) / reps
        big = Xc[:10_000]
        t0 = time.process_time()
        clf.predict(big)
        out["predict_10000_seconds_per_agent"] = (time.process_time() - t0) / big.shape[0]
    return clf, out


# ----------------------------------------------------------------------------------------------- synthetic
def _synthetic(task: str, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, list[str], list[Any], int | None]:
    """(X with any history blocks, y, kinds of the current block, periods, the stay label or None)."""
    if task == "axis":
        X = np.column_stack([rng.uniform(0, 10, n), rng.uniform(-math.pi, math.pi, n), rng.integers(0, 3, n),
                             rng.integers(0, 2, n)]).astype(float)
        y = np.where(X[:, 0] < 3, 2, np.where(np.cos(X[:, 1]) > 0, 0, 1)).astype(np.int64)
        X[rng.random(n) < 0.05, 0] = np.nan
        return X, y, ["continuous", "toroidal", "categorical", "boolean"], [None, 2 * math.pi, None, None], None
    if task == "oblique":
        X = rng.uniform(-1, 1, (n, 4))
        y = (X @ np.array([1.0, -0.8, 0.6, 0.0]) > 0.2).astype(np.int64)
        flip = rng.random(n) < 0.05
        y = np.where(flip, 1 - y, y)
        return X, y, ["continuous"] * 4, [None] * 4, None
    if task == "sequential":
        return _corridor(n, rng)
    raise ValueError(f"unknown synthetic task {task!r}; expected one of {TASKS}")


def _corridor(n: int, rng: np.random.Generator, *, every_tick: bool = False) -> tuple[np.ndarray, np.ndarray, list[str], list[Any], int]:
    """Windows (light, junction, a noise reading) of corridor walks: turn left after red, right after green.

    Training data is what a demonstration records: the turn at the junction with the window before
    it, and a "stay" default when the walk starts. With ``every_tick`` it is every decision an agent
    makes at run time (stay until the junction, then the turn): the test set.
    """
    rows: list[np.ndarray] = []
    ys: list[int] = []
    nan = np.full(3, np.nan)
    while len(rows) < n:
        light = int(rng.integers(1, 3))
        t0 = int(rng.integers(2, 5))
        T = t0 + 3
        F = np.zeros((T + 1, 3))
        F[:, 2] = rng.normal(0, 1, T + 1)
        F[t0, 0] = light
        F[T, 1] = 1
        ticks = range(T + 1) if every_tick else (0, T)
        for cur in ticks:
            past = [F[cur - k] if cur - k >= 0 else nan for k in range(1, HISTORY + 1)]
            if not every_tick and cur == 0:
                past = [nan] * HISTORY  # a default example: recorded on entering the state
            rows.append(np.concatenate([F[cur], *past]))
            ys.append((0 if light == 1 else 1) if cur == T else 2)
    return np.array(rows[:n]), np.array(ys[:n], dtype=np.int64), ["categorical", "boolean", "continuous"], [None] * 3, 2


def _run_synthetic(config: dict[str, Any]) -> dict[str, Any]:
    task, n, seed = str(config["task"]), int(config["n"]), int(config["seed"])
    rng = np.random.default_rng([seed, n, TASKS.index(task)])
    X, y, kinds, periods, stay = _synthetic(task, n, rng)
    test_rng = np.random.default_rng([seed, 99, TASKS.index(task)])
    if task == "sequential":
        Xt, yt, *_ = _corridor(TEST_ROWS, test_rng, every_tick=True)
    else:
        Xt, yt, *_ = _synthetic(task, TEST_ROWS, test_rng)
    if task == "oblique":  # score against the true boundary, not the flipped labels
        yt = (Xt @ np.array([1.0, -0.8, 0.6, 0.0]) > 0.2).astype(np.int64)
    m = len(kinds)
    big = np.vstack([Xt] * (10_000 // len(Xt) + 1))[:10_000]
    out: dict[str, Any] = {"n": n}
    for name in CLASSIFIERS:
        clf, stats = _measure(name, X, y, kinds, periods, seed, m=m, stay=stay, costs=True, X_cost=big)
        pred = clf.predict(_inputs(name, Xt, m))
        stats["accuracy"] = float(np.mean(pred == yt))
        if task == "sequential":
            turn = yt != 2
            stats["turn_accuracy"] = float(np.mean(pred[turn] == yt[turn]))
        out[name] = stats
    return out


# ------------------------------------------------------------------------------------------------- weka
def _arff_cells(line: str) -> list[str]:
    """One ARFF line split at commas outside quotes, each cell unquoted and stripped."""
    import csv

    row = next(csv.reader([line], skipinitialspace=True, quotechar="'"))
    return [c.strip().strip('"') for c in row]


def read_arff(path: Path) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """An ARFF file's attributes as hitab columns (nominal → categorical codes, numeric → continuous), and its class.

    The class is the last attribute; '?' is a missing value (NaN). Dense ARFF only, as Weka's samples are.
    """
    attrs: list[tuple[str, list[str] | None]] = []
    rows: list[list[str]] = []
    in_data = False
    for raw in path.read_text(encoding="utf-8", errors="replace").splitlines():
        line = raw.strip()
        if not line or line.startswith("%"):
            continue
        low = line.lower()
        if in_data:
            rows.append(_arff_cells(line))
        elif low.startswith("@attribute"):
            rest = line[len("@attribute"):].strip()
            if rest.startswith(("'", '"')):
                q = rest[0]
                end = rest.index(q, 1)
                name, typ = rest[1:end], rest[end + 1:].strip()
            else:
                name, _, typ = rest.replace("\t", " ").partition(" ")
                typ = typ.strip()
            if typ.startswith("{"):
                attrs.append((name, _arff_cells(typ[1: typ.rindex("}")])))
            elif typ.lower() in ("numeric", "real", "integer"):
                attrs.append((name, None))
            else:
                raise ValueError(f"{path}: attribute {name!r} is {typ}; only nominal and numeric ones are read")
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
                cols[i, j] = float(cell)
            else:
                if cell not in values:
                    raise ValueError(f"{path}: row {i + 1}, {name!r}: {cell!r} is not one of {values}")
                cols[i, j] = values.index(cell)
    kinds = ["continuous" if v is None else "categorical" for _, v in attrs[:-1]]
    if attrs[-1][1] is None:
        raise ValueError(f"{path}: the class (the last attribute) must be nominal")
    keep = ~np.isnan(cols[:, -1])
    return cols[keep, :-1], cols[keep, -1].astype(np.int64), kinds


def _j48_cv(path: Path, seed: int) -> dict[str, Any]:
    import re
    import subprocess

    cmd = ["java", "-Xmx512m", "-cp", str(WEKA_JAR), "weka.classifiers.trees.J48", "-C", "0.25", "-M", "2", "-t",
           str(path), "-x", "10", "-s", str(seed + 1)]
    t0 = time.perf_counter()
    text = subprocess.run(cmd, check=True, capture_output=True, text=True, timeout=600).stdout
    wall = time.perf_counter() - t0
    cv = text[text.find("Stratified cross-validation"):]
    acc = float(re.search(r"Correctly Classified Instances\s+\d+\s+([\d.]+)\s*%", cv).group(1)) / 100  # type: ignore[union-attr]
    size = re.search(r"Size of the tree\s*:\s*(\d+)", text)
    return {"accuracy": acc, "size": int(size.group(1)) if size else None, "wall_seconds": wall}


def _run_weka(config: dict[str, Any]) -> dict[str, Any]:
    from sklearn.model_selection import StratifiedKFold

    d, name, seed = str(config["dataset"]), str(config["classifier"]), int(config["seed"])
    if d not in WEKA_DATASETS:
        raise ValueError(f"unknown Weka data set {d!r}; expected one of {', '.join(WEKA_DATASETS)}")
    path = WEKA_DIR / f"{d}.arff"
    if not path.is_file():
        raise FileNotFoundError(f"{path} is missing: Debian's weka package installs Weka's sample data sets there")
    if name == "j48":
        return _j48_cv(path, seed)
    X, y, kinds = read_arff(path)
    periods: list[float | None] = [None] * len(kinds)
    import warnings

    folds = StratifiedKFold(n_splits=min(10, len(y)), shuffle=True, random_state=seed)
    acc, size, fit_s = [], [], []
    with warnings.catch_warnings():  # a class with fewer rows than folds (contact-lenses, labor): Weka stratifies the same way
        warnings.simplefilter("ignore", UserWarning)
        splits = list(folds.split(X, y))
    for train, test in splits:
        clf, stats = _measure(name, X[train], y[train], kinds, periods, seed, m=len(kinds))
        acc.append(float(np.mean(clf.predict(_inputs(name, X[test], len(kinds))) == y[test])))
        size.append(stats["size"])
        fit_s.append(stats["fit_seconds"])
    return {"accuracy": float(np.mean(acc)), "fold_accuracy": acc, "size": float(np.mean(size)),
            "fit_seconds": float(np.mean(fit_s)), "rows": len(y),
            "folds": len(acc)}


# ------------------------------------------------------------------------------------------------- demo
def _run_demo(config: dict[str, Any]) -> dict[str, Any]:
    import tempfile

    from hitab.learn.trainer import column_kinds
    from hitab.model.examples import history_columns
    from hitab.scenarios import scenario as get_scenario
    from hitab.store.project import Project
    from hitab.teach.demo import run_demo

    sc_name, seed = str(config["scenario"]), int(config["seed"])
    with tempfile.TemporaryDirectory(prefix="hitab-classifiers-") as tmp:
        path = Path(tmp) / "demo.hitab"
        demo = run_demo(sc_name, seed=seed, episodes=10, project=path, history=HISTORY)
        project = Project.open(path)
        examples = project.examples()
        sc = get_scenario(sc_name)
        from hitab.teach.session import load_project_library

        lib = load_project_library(project, sc.library())
        datasets: dict[str, Any] = {}
        for hfa_name in sorted({e.hfa for e in examples}):
            h = lib.hfa(hfa_name)
            cols, kinds, periods = column_kinds(lib, h)
            for state in h.state_names:
                mine = [e for e in examples if e.hfa == hfa_name and e.from_state == state]
                labels = sorted({e.to_state for e in mine})
                if len(mine) < 6 or len(labels) < 2:
                    continue
                names = [*h.state_names]
                X = np.array([e.vector([*cols, *history_columns(cols, HISTORY)]) for e in mine], dtype=float)
                y = np.array([names.index(e.to_state) for e in mine], dtype=np.int64)
                datasets[f"{hfa_name}/{state}"] = _cv_demo(X, y, kinds, periods, seed, len(cols),
                                                           stay=names.index(state))
        project.close()
    return {"success_rate": demo["success_rate"], "examples": demo["examples"], "datasets": datasets}


def _cv_demo(X: np.ndarray, y: np.ndarray, kinds: list[str], periods: list[Any], seed: int, m: int,
             *, stay: int) -> dict[str, Any]:
    """k-fold (k = min(5, n)) accuracy of every classifier on half and all of each training fold."""
    rng = np.random.default_rng(seed)
    order = rng.permutation(len(y))
    k = min(5, len(y))
    fold_of = np.empty(len(y), dtype=np.int64)
    fold_of[order] = np.arange(len(y)) % k
    out: dict[str, Any] = {"n": len(y), "classes": int(np.unique(y).size)}
    for frac in (0.5, 1.0):
        for name in CLASSIFIERS:
            right = 0
            total = 0
            for f in range(k):
                train = order[fold_of[order] != f]
                test = np.flatnonzero(fold_of == f)
                keep = train[: max(1, math.ceil(frac * len(train)))]
                clf, _ = _measure(name, X[keep], y[keep], kinds, periods, seed, m=m, stay=stay)
                right += int(np.sum(clf.predict(_inputs(name, X[test], m)) == y[test]))
                total += len(test)
            out.setdefault(str(frac), {})[name] = right / total
    return out


# ------------------------------------------------------------------------------------------------- loop
def _run_loop(config: dict[str, Any]) -> dict[str, Any]:
    from hitab.teach.demo import run_demo

    t0 = time.process_time()
    r = run_demo(str(config["scenario"]), seed=int(config["seed"]), episodes=50, classifier=str(config["classifier"]))
    return {"success_rate": r["success_rate"], "examples": r["examples"], "cpu_seconds": time.process_time() - t0,
            "per_hfa": {k: {"examples": v.get("examples"), "learned": v.get("learned")} for k, v in r["per_hfa"].items()}}


# ------------------------------------------------------------------------------------------------ report
def _cell(values: Sequence[float], digits: int = 3) -> str:
    if not values:
        return "–"
    mean, lo, hi = mean_ci(values)
    return f"{mean:.{digits}f}" if math.isnan(lo) else f"{mean:.{digits}f} ± {(hi - lo) / 2:.{digits}f}"


def _count(x: float) -> str:
    return f"{x:,.0f}" if x >= 100 else fmt(x, 3)


def _slope(points: list[tuple[float, float]]) -> float:
    xs = np.log([p[0] for p in points if p[1] > 0])
    ys = np.log([p[1] for p in points if p[1] > 0])
    return float(np.polyfit(xs, ys, 1)[0]) if xs.size >= 2 else math.nan


def report(records: list[dict[str, Any]], out: Path) -> dict[str, Any]:
    """``report.md``: one table a part, fit-time and accuracy plots; the summary holds the tables' numbers."""
    parts: dict[str, list[dict[str, Any]]] = {}
    for r in records:
        parts.setdefault(r["config"]["part"], []).append(r)
    lines = ["# Transition classifiers compared", "",
             "Every registered classifier with its defaults (the rule below). `±` is the half-width of the 95% "
             "confidence interval over seeds (Student's t); times are CPU seconds measured on a shared 2-core "
             "machine, so compare them within a column rather than across runs.", ""]
    summary: dict[str, Any] = {}
    syn = parts.get("synthetic", [])
    if syn:
        lines += _synthetic_section(syn, out, summary)
    if parts.get("weka"):
        lines += _weka_section(parts["weka"], summary)
    if parts.get("demo"):
        lines += _demo_section(parts["demo"], summary)
    if parts.get("loop"):
        lines += _loop_section(parts["loop"], summary)
    overview = _overview(summary)
    if overview:
        lines[4:4] = overview
    (out / "report.md").write_text("\n".join(lines) + "\n")
    return summary


def _overview(summary: dict[str, Any]) -> list[str]:
    """One row a classifier: what the sections below found, side by side."""
    syn = summary.get("synthetic", {})
    weka = summary.get("weka", {})
    loop = summary.get("loop", {})
    if not syn and not weka:
        return []
    rows = []
    for c in CLASSIFIERS:
        def acc(task: str, c: str = c) -> str:
            v = syn.get(task, {}).get(c, {}).get("accuracy")
            return "–" if v is None else f"{v:.3f}"
        every = [d for d in weka if all(x in weka[d] for x in (*CLASSIFIERS, "j48"))]
        w = [weka[d][c] for d in every]
        ob = syn.get("oblique", {}).get(c, {})
        lp = [f"{loop[sc][c]['success']:.2f} / {loop[sc][c]['examples']:.0f}" for sc in LOOP_SCENARIOS
              if sc in loop and c in loop[sc]]
        rows.append([c, acc("axis"), acc("oblique"), acc("sequential"), f"{np.mean(w):.3f}" if w else "–",
                     "; ".join(lp) or "–", _count(ob["size"]) if ob else "–",
                     f"{ob['fit_slope']:.2f}" if ob else "–", f"{ob['predict_1_us']:.0f}" if ob else "–",
                     f"{ob['predict_10000_us_per_agent']:.2f}" if ob else "–",
                     f"{ob['fit_peak_mb']:.1f}" if ob and ob.get("fit_peak_mb") is not None else "–"])
    j48 = [weka[d]["j48"] for d in weka if all(x in weka[d] for x in (*CLASSIFIERS, "j48"))]
    if j48:
        rows.append(["j48 (Weka)", "–", "–", "–", f"{np.mean(j48):.3f}", "–", "–", "–", "–", "–", "–"])
    loops = " and ".join(sc for sc in LOOP_SCENARIOS if sc in loop)
    return ["## Overview", "",
            "Accuracy on the synthetic tasks at the largest n (`sequential`: the turns at the junction), the mean "
            "10-fold accuracy over Weka's sample sets (those every method was run on), success / examples in the loop (" + (loops or "none run") +
            "), and on the oblique task at the largest n: model size, the log-log slope of fit time against n, "
            "predict cost for one agent and per agent among 10,000, and the traced peak memory of a fit.", "",
            markdown_table(["classifier", "axis", "oblique", "sequential", "Weka mean", "loop success / examples",
                            "size", "fit slope", "µs, 1 agent", "µs/agent at 10,000", "fit MB"], rows), ""]


def _synthetic_section(recs: list[dict[str, Any]], out: Path, summary: dict[str, Any]) -> list[str]:
    lines = ["## Synthetic transition data", ""]
    by: dict[tuple[str, int], list[dict[str, Any]]] = {}
    for r in recs:
        by.setdefault((r["config"]["task"], r["config"]["n"]), []).append(r["result"])
    summary["synthetic"] = {}
    for task in TASKS:
        sizes = sorted(n for t, n in by if t == task)
        if not sizes:
            continue
        top = sizes[-1]
        res = by[(task, top)]
        key = "turn_accuracy" if task == "sequential" else "accuracy"
        rows = []
        summary["synthetic"][task] = {}
        for name in CLASSIFIERS:
            acc = [x[name][key] for x in res]
            pts = [(float(n), float(np.mean([x[name]["fit_seconds"] for x in by[(task, n)]]))) for n in sizes]
            slope = _slope([p for p in pts if p[0] >= 200])
            mem = max(x[name]["fit_peak_bytes"] or 0 for x in res)
            jb = res[0][name]["json_bytes"]
            extra = [_cell([x[name]["accuracy"] for x in res])] if task == "sequential" else []
            rows.append([name, _cell(acc), *extra, _count(float(np.mean([x[name]["size"] for x in res]))),
                         fmt(float(np.mean([x[name]["fit_seconds"] for x in res])), 3), f"{slope:.2f}",
                         f"{np.mean([x[name]['predict_1_seconds'] for x in res]) * 1e6:.0f}",
                         f"{np.mean([x[name]['predict_10000_seconds_per_agent'] for x in res]) * 1e6:.2f}",
                         f"{mem / 1e6:.1f}", "–" if jb is None else f"{jb / 1e3:.0f}"])
            summary["synthetic"][task][name] = {
                "accuracy": float(np.mean(acc)), "fit_seconds": pts[-1][1], "fit_slope": slope,
                "predict_1_us": float(np.mean([x[name]["predict_1_seconds"] for x in res]) * 1e6),
                "predict_10000_us_per_agent": float(np.mean([x[name]["predict_10000_seconds_per_agent"] for x in res]) * 1e6),
                "size": float(np.mean([x[name]["size"] for x in res])), "fit_peak_mb": mem / 1e6}
        what = {"axis": "thresholds on a distance and an angle", "oblique": "one oblique hyperplane, 5% label noise",
                "sequential": "the turn depends on a light three ticks back"}[task]
        acc_head = "turn accuracy" if task == "sequential" else "accuracy"
        lines += [f"### {task}: {what} (n = {top}, {len(res)} seeds)", "",
                  markdown_table(["classifier", acc_head, *(["every-tick accuracy"] if task == "sequential" else []),
                                  "size", "fit s", "fit slope", "predict 1 agent µs", "µs / agent at 10,000",
                                  "fit peak MB", "JSON kB"], rows), "",
                  f"![{task} accuracy](accuracy-{task}.png) ![{task} fit time](fit-time-{task}.png)", ""]
        line_plot(out / f"accuracy-{task}.png",
                  {name: [(float(n), [x[name][key] for x in by[(task, n)]]) for n in sizes] for name in CLASSIFIERS},
                  "training examples", acc_head, f"{task}: {acc_head} against n", logx=True)
        line_plot(out / f"fit-time-{task}.png",
                  {name: [(float(n), [max(x[name]["fit_seconds"], 1e-6) for x in by[(task, n)]]) for n in sizes]
                   for name in CLASSIFIERS},
                  "training examples", "fit CPU seconds", f"{task}: fit time against n (log-log)", logx=True)
        _log_y(out / f"fit-time-{task}.png", by, task, sizes)
    lines += ["`size`: tree nodes (c45, oc1, cart), support vectors (svm), stored rows (knn), nodes of all trees "
              "(forest), parameters (hmm). `fit slope`: the slope of log fit time against log n for n ≥ 200 "
              "(1 is linear). For `sequential`, `turn accuracy` is scored at the junctions (where the answer depends "
              "on the past) and `every-tick accuracy` over every tick an agent decides.", ""]
    return lines


def _log_y(path: Path, by: dict[tuple[str, int], list[dict[str, Any]]], task: str, sizes: list[int]) -> None:
    """Redraw the fit-time plot with a logarithmic y axis too (its slope is the exponent)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.2), dpi=120)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    for name in CLASSIFIERS:
        ys = [max(float(np.mean([x[name]["fit_seconds"] for x in by[(task, n)]])), 1e-6) for n in sizes]
        ax.plot(sizes, ys, marker="o", markersize=3.5, label=name)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("training examples")
    ax.set_ylabel("fit CPU seconds (mean over seeds)")
    ax.set_title(f"{task}: fit time against n (log-log)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.savefig(path)


def _weka_section(recs: list[dict[str, Any]], summary: dict[str, Any]) -> list[str]:
    by: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in recs:
        by.setdefault((r["config"]["dataset"], r["config"]["classifier"]), []).append(r["result"])
    methods = [*CLASSIFIERS, "j48"]
    rows = []
    summary["weka"] = {}
    wins = dict.fromkeys(methods, 0)
    for d in WEKA_DATASETS:
        if not any((d, mm) in by for mm in methods):
            continue
        accs = {mm: float(np.mean([x["accuracy"] for x in by[(d, mm)]])) for mm in methods if (d, mm) in by}
        best = max(accs.values())
        for mm, a in accs.items():
            wins[mm] += a >= best - 1e-9
        rows.append([d, by[(d, "c45")][0]["rows"] if (d, "c45") in by else "",
                     *[("**" + f"{accs[mm]:.3f}" + "**") if mm in accs and accs[mm] >= best - 1e-9 else
                       (f"{accs[mm]:.3f}" if mm in accs else "–") for mm in methods]])
        summary["weka"][d] = accs
    complete = [d for d in summary["weka"] if all(mm in summary["weka"][d] for mm in methods)]
    mean_row = [f"mean over the {len(complete)} sets every method has", ""]
    for mm in methods:
        vals = [summary["weka"][d][mm] for d in complete]
        mean_row.append(f"{np.mean(vals):.3f}" if vals else "–")
    rows.append(mean_row)
    rows.append(["best on", "", *[str(wins[mm]) for mm in methods]])
    size_rows = []
    for d in summary["weka"]:
        size_rows.append([d, *[fmt(float(np.mean([x["size"] for x in by[(d, mm)]])), 4) if (d, mm) in by and
                               by[(d, mm)][0].get("size") is not None else "–" for mm in methods],
                          *[fmt(float(np.mean([x["fit_seconds"] for x in by[(d, mm)]])), 3) if (d, mm) in by else "–"
                            for mm in ("c45", "oc1", "hmm")]])
    return ["## Weka's sample data sets (10-fold cross-validation)", "",
            "Mean test accuracy over the folds, averaged over seeds; the best of each row in bold. `j48` is Weka's "
            "own J48 with its own folds (the same seed count), the reference for `c45`, which builds J48's trees.", "",
            markdown_table(["data set", "rows", *methods], rows), "",
            "Model size (as in the synthetic tables; J48's 'size of the tree' on all rows) and mean fit CPU seconds "
            "a fold:", "",
            markdown_table(["data set", *[f"{mm} size" for mm in methods], "c45 fit s", "oc1 fit s", "hmm fit s"],
                           size_rows), ""]


def _demo_section(recs: list[dict[str, Any]], summary: dict[str, Any]) -> list[str]:
    rows = []
    summary["demo"] = {}
    for sc in DEMO_SCENARIOS:
        rs = [r["result"] for r in recs if r["config"]["scenario"] == sc]
        if not rs:
            continue
        for frac in ("0.5", "1.0"):
            per: dict[str, list[float]] = {c: [] for c in CLASSIFIERS}
            ns = []
            for r in rs:
                for ds in r["datasets"].values():
                    ns.append(ds["n"])
                    for c in CLASSIFIERS:
                        per[c].append(ds[frac][c])
            if not ns:
                continue
            best = max(np.mean(v) for v in per.values())
            rows.append([sc, frac, f"{len(ns)} ({int(np.median(ns))})",
                         *[("**" + _cell(per[c]) + "**") if np.mean(per[c]) >= best - 1e-9 else _cell(per[c])
                           for c in CLASSIFIERS]])
            summary["demo"].setdefault(sc, {})[frac] = {c: float(np.mean(per[c])) for c in CLASSIFIERS}
    return ["## Demonstration data (what a scripted demonstrator records)", "",
            "One data set per (HFA, state) with at least 6 examples and 2 next states, from the demonstrator "
            "teaching the scenario's curriculum with C4.5 in the loop (4 ticks of history recorded). Accuracy by "
            "k-fold cross-validation (k = min(5, n)) trained on half or all of each training fold, averaged over "
            "the data sets and seeds (± over them).", "",
            markdown_table(["scenario", "share of fold", "data sets (median n)", *CLASSIFIERS], rows), ""]


def _loop_section(recs: list[dict[str, Any]], summary: dict[str, Any]) -> list[str]:
    rows = []
    summary["loop"] = {}
    for sc in LOOP_SCENARIOS:
        for c in CLASSIFIERS:
            rs = [r["result"] for r in recs if r["config"]["scenario"] == sc and r["config"]["classifier"] == c]
            if not rs:
                continue
            rows.append([sc, c, _cell([r["success_rate"] for r in rs]), _cell([float(r["examples"]) for r in rs], 1),
                         fmt(float(np.mean([r["cpu_seconds"] for r in rs])), 3), len(rs)])
            summary["loop"].setdefault(sc, {})[c] = {"success": float(np.mean([r["success_rate"] for r in rs])),
                                                    "examples": float(np.mean([r["examples"] for r in rs]))}
    return ["## In the loop: each classifier learning every state while the demonstrator teaches", "",
            "The scenario's scripted demonstrator (its default settings: `hitab demo`'s) teaches the curriculum "
            "with the classifier learning every state, corrects until clean, then 50 fresh episodes are judged.", "",
            markdown_table(["scenario", "classifier", "success", "examples", "CPU s (teach + judge)", "seeds"], rows),
            ""]


EXPERIMENT = register(Experiment(
    name="classifiers",
    description="Every registered transition classifier (c45, oc1, hmm, svm, knn, cart, forest) on synthetic "
                "axis-parallel, oblique and sequential transition data (accuracy, size, fit time against n with its "
                "log-log slope, prediction cost per agent-tick at 1 and 10,000 agents, memory), on Weka's ten sample "
                "data sets with Weka's J48 as the reference, on the examples scenarios' demonstrators record, and in "
                "the teaching loop.",
    configs=configs, run=run, report=report, rule=RULE))


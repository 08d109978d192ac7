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

This module is the grid and its runs; the grid's axes and the synthetic data
are in ``_classifier_data``, the report in ``_classifiers_report``, and
Weka's files and J48 in ``hitab.learn.weka``.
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

from hitab.experiments._classifier_data import (
    CLASSIFIERS,
    DEMO_SCENARIOS,
    HISTORY,
    LOOP_SCENARIOS,
    SIZES,
    TASKS,
    TEST_ROWS,
    WEKA_DATASETS,
    corridor,
    synthetic,
)
from hitab.experiments._classifiers_report import report
from hitab.experiments.registry import Experiment, Options, register
from hitab.learn.weka import SAMPLES, cv_accuracy, read_arff, run_j48, tree_size

__all__ = ["CLASSIFIERS", "EXPERIMENT", "WEKA_DATASETS", "configs", "report", "run"]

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
def _run_synthetic(config: dict[str, Any]) -> dict[str, Any]:
    task, n, seed = str(config["task"]), int(config["n"]), int(config["seed"])
    rng = np.random.default_rng([seed, n, TASKS.index(task)])
    X, y, kinds, periods, stay = synthetic(task, n, rng)
    test_rng = np.random.default_rng([seed, 99, TASKS.index(task)])
    if task == "sequential":
        Xt, yt, *_ = corridor(TEST_ROWS, test_rng, every_tick=True)
    else:
        Xt, yt, *_ = synthetic(task, TEST_ROWS, test_rng)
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
def _j48_cv(path: Path, seed: int) -> dict[str, Any]:
    t0 = time.perf_counter()
    text = run_j48(path, ["-C", "0.25", "-M", "2"], folds=10, seed=seed + 1, memory="512m", timeout=600)
    wall = time.perf_counter() - t0
    return {"accuracy": cv_accuracy(text), "size": tree_size(text)[1], "wall_seconds": wall}


def _run_weka(config: dict[str, Any]) -> dict[str, Any]:
    from sklearn.model_selection import StratifiedKFold

    d, name, seed = str(config["dataset"]), str(config["classifier"]), int(config["seed"])
    if d not in WEKA_DATASETS:
        raise ValueError(f"unknown Weka data set {d!r}; expected one of {', '.join(WEKA_DATASETS)}")
    path = SAMPLES / f"{d}.arff"
    if not path.is_file():
        raise FileNotFoundError(f"{path} is missing: Debian's weka package installs Weka's sample data sets there")
    if name == "j48":
        return _j48_cv(path, seed)
    data = read_arff(path)
    X, y, kinds = data.X, data.y, data.kinds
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
    from hitab.teach.demonstrator import CLASSIC

    sc_name, seed = str(config["scenario"]), int(config["seed"])
    with tempfile.TemporaryDirectory(prefix="hitab-classifiers-") as tmp:
        path = Path(tmp) / "demo.hitab"
        demo = run_demo(sc_name, seed=seed, episodes=10, project=path, history=HISTORY, **CLASSIC)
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
    from hitab.teach.demonstrator import CLASSIC

    t0 = time.process_time()
    r = run_demo(str(config["scenario"]), seed=int(config["seed"]), episodes=50, classifier=str(config["classifier"]),
                 **CLASSIC)
    return {"success_rate": r["success_rate"], "examples": r["examples"], "cpu_seconds": time.process_time() - t0,
            "per_hfa": {k: {"examples": v.get("examples"), "learned": v.get("learned")} for k, v in r["per_hfa"].items()}}



EXPERIMENT = register(Experiment(
    name="classifiers",
    description="Every registered transition classifier (c45, oc1, hmm, svm, knn, cart, forest) on synthetic "
                "axis-parallel, oblique and sequential transition data (accuracy, size, fit time against n with its "
                "log-log slope, prediction cost per agent-tick at 1 and 10,000 agents, memory), on Weka's ten sample "
                "data sets with Weka's J48 as the reference, on the examples scenarios' demonstrators record, and in "
                "the teaching loop.",
    configs=configs, run=run, report=report, rule=RULE))


"""``unlearning``: does unlearning after corrections beat adding them, and the well-kept label cleaners?

Two parts, one grid.

**(a) The published protocol** (Sullivan, ElMolla, Squires & Luke, IJCAI
2013), on data sets shipped with scikit-learn (iris, wine, breast cancer) and
with Debian's Weka (diabetes, glass, ionosphere, from
``/usr/share/doc/weka/examples``). Each run is one (data set, sparsity, label
noise, classifier, seed): a stratified split by the seed gives a test set
(25%), a clean pool for corrections (25%) and the rest, from which the training
set is the first ``sparsity`` × n rows of a seeded permutation; ``noise`` of
the training labels are flipped to another class drawn at random. Then the
"demonstrator" walks the pool in a seeded order and corrects the first point
the current model gets wrong, one at a time, up to ``CORRECTIONS`` times (or
until no pool point is wrong). Four methods, each with its own stream of
corrections from the same pool order:

- ``add-only``: the correction is added; nothing is removed;
- ``hitab``: :func:`hitab.learn.unlearn.unlearn` on the current training set
  (earlier corrections marked trusted): the rows it judges noise are removed,
  then the correction is added;
- ``cleanlab``: after each correction, cleanlab's ``find_label_issues`` (its
  defaults) on out-of-fold probabilities of the same classifier (5-fold, fewer
  when a class has fewer rows) over the original training rows and the
  corrections so far; the rows it flags are left out of the next fit;
- ``enn``: the same with imbalanced-learn's
  ``EditedNearestNeighbours(sampling_strategy="all")`` (its defaults) on the
  standardised features.

The cleaners are stateless (each moment cleans the original rows plus the
corrections anew); corrections are never removed by any method. Measured: test
accuracy after 0, 1, 2, 3, 5, 10, 15 and 20 corrections, and the precision and
recall of the removed rows against the truly flipped ones at the end.

The committed run (``docs/experiments/unlearning/``) measured the judge of
revision c19ab8e (nearest-neighbour votes, corrections trusted); hitab's
unlearning has since been remade, so running this experiment again measures
the current one under this protocol. ``unlearning-v2`` is the protocol made
for the current judge (per decision, cleaners like for like).

**(b) In the loop**: the servo and patrol curricula taught by the scripted
demonstrator with a 10% wrong-key rate (``ErrorModel(wrong_key=0.1)``), with
and without ``Session.correct(..., unlearn=True)``; each taught library is
judged on fresh episodes: success rate, examples and corrections needed, and
how many examples were unlearned.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from hitab.experiments.registry import Experiment, Options, register
from hitab.experiments.report import fmt, line_plot, markdown_table, mean_ci

__all__ = ["CLASSIFIERS", "DATASETS", "EXPERIMENT", "METHODS", "NOISE", "SPARSITY", "configs", "enn_flags", "load_dataset", "report", "run",
           "split"]

SKLEARN_DATASETS = ("iris", "wine", "breast_cancer")
WEKA_DATASETS = ("diabetes", "glass", "ionosphere")
DATASETS = SKLEARN_DATASETS + WEKA_DATASETS
WEKA_DIR = Path("/usr/share/doc/weka/examples")
SPARSITY = (0.05, 0.1, 0.25, 0.5)
NOISE = (0.0, 0.05, 0.1, 0.2)
CLASSIFIERS = ("c45", "knn", "svm")
METHODS = ("add-only", "hitab", "cleanlab", "enn")
CORRECTIONS = 20
CHECKPOINTS = (0, 1, 2, 3, 5, 10, 15, 20)
SCENARIOS = ("servo", "patrol")
WRONG_KEY = 0.1
LOOP_EPISODES = 50

RULE = """\
Every method sees the same noisy training rows, the same clean pool walked in the same seeded order and the
same test set; each corrects the first pool point its own current model gets wrong, up to 20 times.
`add-only` adds the correction. `hitab` runs `hitab.learn.unlearn.unlearn` (its defaults: k = 5 neighbours,
a correction counts twice, a lone witness needs 2 contradicting corrections) on the current rows, removes what it
judges noise and adds the correction. `cleanlab` is `cleanlab.filter.find_label_issues(labels, pred_probs, n_jobs=1)`
(its defaults; one process changes nothing but speed), the probabilities out-of-fold (5-fold stratified, fewer when a class has fewer rows) from the
same classifier; `enn` is `imblearn.under_sampling.EditedNearestNeighbours(sampling_strategy="all")` with its
defaults on features standardised by the current rows' mean and spread. Both cleaners run after every
correction on the original rows plus the corrections so far and their flagged rows are left out of the next
fit; corrections are never removed by any method. The classifiers are hitab's registered ones with their
defaults (`c45`: J48's; `knn`: k = 5; `svm`: RBF, C = 1), untuned for any data set. Precision and recall
compare the rows removed at the end with the rows whose labels were flipped (undefined when there are none).
In the loop, both arms use the same scripted demonstrator, seeds and 10% wrong-key rate; the only difference
is `unlearn=True` on its corrections."""


def configs(options: Options) -> list[dict[str, Any]]:
    """(a) data sets × sparsity × noise × classifiers × seeds, and (b) scenarios × with/without × seeds."""
    seeds = options.seeds_or(1 if options.quick else 2)
    if options.quick:
        data = [{"part": "data", "dataset": d, "sparsity": s, "noise": z, "classifier": c, "seed": k}
                for d in ("iris", "wine") for s in (0.1, 0.5) for z in (0.0, 0.1) for c in CLASSIFIERS
                for k in range(seeds)]
        loop = [{"part": "loop", "scenario": "servo", "unlearn": u, "episodes": 10, "seed": k}
                for u in (False, True) for k in range(seeds)]
        return loop + data
    # 10% noise first (the headline), then the others: a run cut short still covers every data set.
    order = (0.1, 0.0, 0.2, 0.05)
    data = [{"part": "data", "dataset": d, "sparsity": s, "noise": z, "classifier": c, "seed": k}
            for k in range(seeds) for z in order for d in DATASETS for s in SPARSITY for c in CLASSIFIERS]
    loop = [{"part": "loop", "scenario": sc, "unlearn": u, "episodes": LOOP_EPISODES, "seed": k}
            for sc in SCENARIOS for u in (False, True) for k in range(max(seeds, 3))]
    return loop + data  # the slow loop runs first, so that they are not the stragglers


def run(config: dict[str, Any]) -> dict[str, Any]:
    """One run of either part (``config["part"]``); see the module's docstring."""
    from threadpoolctl import threadpool_limits

    part = config.get("part")
    # One thread: the fits are small, and a thread pool per call costs more than it gives on a busy machine.
    with threadpool_limits(limits=1):
        if part == "data":
            return _run_data(config)
        if part == "loop":
            return _run_loop(config)
    raise ValueError(f"an unlearning config's 'part' must be 'data' or 'loop'. Got {part!r} instead.")


# ---------------------------------------------------------------------- (a) data sets
def load_dataset(name: str) -> tuple[np.ndarray, np.ndarray]:
    """Features (float) and labels (0..C-1) of one of ``DATASETS``."""
    if name in SKLEARN_DATASETS:
        import sklearn.datasets

        X, y = getattr(sklearn.datasets, f"load_{name}")(return_X_y=True)
        return np.asarray(X, dtype=float), np.unique(y, return_inverse=True)[1].astype(np.int64)
    if name in WEKA_DATASETS:
        from scipy.io import arff

        path = WEKA_DIR / f"{name}.arff"
        if not path.is_file():
            raise FileNotFoundError(f"{path}: the {name!r} data set ships with Debian's weka package "
                                    "(apt-get install weka; make test installs it as root)")
        data, meta = arff.loadarff(str(path))
        names = meta.names()
        cls = names[-1]
        cols = [n for n in names[:-1] if meta[n][0] == "numeric"]
        X = np.column_stack([np.asarray(data[c], dtype=float) for c in cols])
        labels = np.asarray([v.decode() if isinstance(v, bytes) else str(v) for v in data[cls]])
        return X, np.unique(labels, return_inverse=True)[1].astype(np.int64)
    raise ValueError(f"unknown data set {name!r}; expected one of {', '.join(DATASETS)}")


def split(X: np.ndarray, y: np.ndarray, sparsity: float, noise: float, seed: int) -> dict[str, Any]:
    """The seed's test quarter, clean pool and noisy training rows (``sparsity`` of the data, ``noise`` flipped)."""
    from sklearn.model_selection import train_test_split

    idx = np.arange(len(y))
    rest, test = train_test_split(idx, test_size=0.25, stratify=y, random_state=seed)
    rest, pool = train_test_split(rest, test_size=1 / 3, stratify=y[rest], random_state=seed)
    rng = np.random.default_rng([seed, 1])
    # Half the data is left for training after the test set and the pool; 50% may round to one row more.
    n_train = min(len(rest), max(4, round(sparsity * len(y))))
    train = rng.permutation(rest)[:n_train]
    C = int(y.max()) + 1
    noisy = y[train].copy()
    flip = rng.permutation(n_train)[: round(noise * n_train)]
    for i in flip:
        noisy[i] = rng.choice([c for c in range(C) if c != noisy[i]])
    flipped = np.zeros(n_train, dtype=bool)
    flipped[flip] = True
    return {"train": train, "noisy": noisy, "flipped": flipped, "pool": rng.permutation(pool), "test": test, "C": C}


def _make(name: str) -> Any:
    from hitab.learn.classifiers import make_classifier

    return lambda: make_classifier(name)


def _fit(make: Any, X: np.ndarray, y: np.ndarray) -> Any:
    m = X.shape[1]
    return make().fit(X, y, kinds=["continuous"] * m, periods=[None] * m, seed=0)


def _cleanlab_flags(make: Any, X: np.ndarray, y: np.ndarray, C: int, seed: int) -> np.ndarray:
    from cleanlab.filter import find_label_issues
    from sklearn.model_selection import StratifiedKFold

    counts = np.bincount(y, minlength=C)
    k = int(min(5, counts[counts > 0].min()))
    if k < 2 or (counts > 0).sum() < 2:
        return np.zeros(len(y), dtype=bool)
    probs = np.zeros((len(y), C))
    for tr, te in StratifiedKFold(n_splits=k, shuffle=True, random_state=seed).split(X, y):
        clf = _fit(make, X[tr], y[tr])
        p = clf.predict_proba(X[te])
        for j, c in enumerate(np.asarray(clf.classes_)):
            probs[te, int(c)] = p[:, j]
    probs = np.clip(probs, 1e-6, None)
    probs /= probs.sum(axis=1, keepdims=True)
    # cleanlab wants every class 0..C-1 among the labels: absent ones are dropped from the problem.
    present = np.flatnonzero(counts > 0)
    remap = {int(c): i for i, c in enumerate(present)}
    sub = probs[:, present]
    sub /= sub.sum(axis=1, keepdims=True)
    labels = np.array([remap[int(v)] for v in y])
    try:
        return np.asarray(find_label_issues(labels, sub, n_jobs=1), dtype=bool)
    except (ValueError, ZeroDivisionError):
        return np.zeros(len(y), dtype=bool)


def enn_flags(X: np.ndarray, y: np.ndarray) -> np.ndarray:
    """imbalanced-learn's ENN (all classes, its defaults) on standardised rows: which rows it would remove."""
    from imblearn.under_sampling import EditedNearestNeighbours

    mu, sd = X.mean(axis=0), X.std(axis=0)
    Z = (X - mu) / np.where(sd > 0, sd, 1.0)
    if len(y) <= 3 or np.unique(y).size < 2:
        return np.zeros(len(y), dtype=bool)
    try:
        enn = EditedNearestNeighbours(sampling_strategy="all").fit(Z, y)
        enn.fit_resample(Z, y)
    except ValueError:
        return np.zeros(len(y), dtype=bool)
    keep = np.zeros(len(y), dtype=bool)
    keep[enn.sample_indices_] = True
    return ~keep


def _stream(method: str, clf_name: str, X: np.ndarray, y: np.ndarray, parts: dict[str, Any], seed: int) -> dict[str, Any]:
    from hitab.learn.unlearn import unlearn

    make = _make(clf_name)
    tr, test, pool = parts["train"], parts["test"], parts["pool"]
    Xr, yr = X[tr], parts["noisy"].copy()
    n0 = len(tr)
    rows_X, rows_y = list(Xr), list(yr)
    trusted = [False] * n0
    removed = np.zeros(n0, dtype=bool)  # hitab: cumulative; cleaners: the latest cleaning
    m = X.shape[1]
    kinds, periods = ["continuous"] * m, [None] * m
    verdicts: dict[str, int] = {}

    def active() -> np.ndarray:
        keep = np.ones(len(rows_y), dtype=bool)
        keep[:n0] = ~removed
        return keep

    def current() -> tuple[Any, np.ndarray]:
        keep = active()
        XA, yA = np.asarray(rows_X)[keep], np.asarray(rows_y)[keep]
        return _fit(make, XA, yA), keep

    model, _ = current()
    curve = [float(np.mean(model.predict(X[test]) == y[test]))]
    ptr = 0
    done = 0
    while done < CORRECTIONS:
        x_pt = None
        while ptr < len(pool):
            p = pool[ptr]
            ptr += 1
            if int(model.predict(X[p][None])[0]) != y[p]:
                x_pt = p
                break
        if x_pt is None:
            break
        if method == "hitab":
            keep = active()
            XA, yA = np.asarray(rows_X)[keep], np.asarray(rows_y)[keep]
            tA = np.asarray(trusted)[keep]
            d = unlearn(model, XA, yA, X[x_pt], int(y[x_pt]), kinds=kinds, periods=periods, seed=0,
                        corrections=tA)
            verdicts[d.verdict.value] = verdicts.get(d.verdict.value, 0) + 1
            where = np.flatnonzero(keep)
            for i in d.remove:
                j = int(where[i])
                if j < n0:
                    removed[j] = True
        rows_X.append(X[x_pt])
        rows_y.append(int(y[x_pt]))
        trusted.append(True)
        if method in ("cleanlab", "enn"):
            XA, yA = np.asarray(rows_X), np.asarray(rows_y)
            flags = _cleanlab_flags(make, XA, yA, parts["C"], seed) if method == "cleanlab" else enn_flags(XA, yA)
            removed = flags[:n0].copy()  # corrections are never removed
        done += 1
        model, _ = current()
        curve.append(float(np.mean(model.predict(X[test]) == y[test])))
    curve += [curve[-1]] * (CORRECTIONS + 1 - len(curve))
    flipped = parts["flipped"]
    hit = int((removed & flipped).sum())
    precision = hit / int(removed.sum()) if removed.any() else None
    recall = hit / int(flipped.sum()) if flipped.any() else None
    return {"accuracy": {str(c): curve[c] for c in CHECKPOINTS}, "corrections": done,
            "removed": int(removed.sum()), "removed_flipped": hit, "precision": precision, "recall": recall,
            "verdicts": verdicts}


def _run_data(config: dict[str, Any]) -> dict[str, Any]:
    X, y = load_dataset(str(config["dataset"]))
    seed = int(config["seed"])
    sparsity, noise = float(config["sparsity"]), float(config["noise"])
    if not 0 < sparsity <= 0.5 or not 0 <= noise < 1:
        raise ValueError(f"sparsity must be in (0, 0.5] and noise in [0, 1). Got {sparsity!r} and {noise!r}.")
    parts = split(X, y, sparsity, noise, seed)
    out: dict[str, Any] = {"train": len(parts["train"]), "flipped": int(parts["flipped"].sum()),
                           "pool": len(parts["pool"]), "test": len(parts["test"])}
    for method in METHODS:
        out[method] = _stream(method, str(config["classifier"]), X, y, parts, seed)
    return out


# ---------------------------------------------------------------------- (b) in the loop
def _run_loop(config: dict[str, Any]) -> dict[str, Any]:
    from hitab.model.examples import ExampleKind, ExampleStatus
    from hitab.store.project import Project
    from hitab.teach.demo import run_demo
    from hitab.teach.demonstrator import CLASSIC, ErrorModel

    seed = int(config["seed"])
    with tempfile.TemporaryDirectory(prefix="hitab-unlearning-") as tmp:
        path = Path(tmp) / "loop.hitab"
        rep = run_demo(str(config["scenario"]), seed=seed, episodes=int(config.get("episodes", LOOP_EPISODES)),
                       project=path, errors=ErrorModel(wrong_key=WRONG_KEY), unlearn=bool(config["unlearn"]),
                       **CLASSIC)
        with Project.open(path) as p:
            unlearned = p.count(None, statuses=(ExampleStatus.UNLEARNED,))
            corrections = len(p.examples(None, statuses=None, kinds=(ExampleKind.CORRECTION,)))
    per = rep["per_hfa"]
    return {"success_rate": rep["success_rate"], "examples": rep["examples"], "corrections": corrections,
            "mistakes": sum(int(v.get("mistakes", 0)) for v in per.values()), "unlearned": unlearned,
            "learned": all(bool(v.get("learned")) for v in per.values())}


# ---------------------------------------------------------------------- report
def _mean(xs: list[float]) -> float | None:
    return float(np.mean(xs)) if xs else None


def _cell(xs: list[float], signed: bool = False) -> str:
    if not xs:
        return "–"
    m, lo, hi = mean_ci(xs)
    sign = "+" if signed and m > 0 else ""
    if math.isnan(lo):
        return f"{sign}{m:.3f}"
    return f"{sign}{m:.3f} [{lo:.3f}, {hi:.3f}]"


def report(records: list[dict[str, Any]], out: Path) -> dict[str, Any]:
    """``report.md`` (tables per classifier and noise, the loop), accuracy-curve plots; the summary."""
    data = [r for r in records if r["config"].get("part") == "data"]
    loop = [r for r in records if r["config"].get("part") == "loop"]
    last = str(CHECKPOINTS[-1])
    summary: dict[str, Any] = {}
    lines = ["# Unlearning: corrections that remove the examples behind an error", "",
             "Part (a): the published protocol on scikit-learn's and Weka's data sets. Each cell is the mean over "
             "data sets, sparsities and seeds with its 95% confidence interval (Student's t over runs). "
             f"`gain` is a method's test accuracy after {CORRECTIONS} corrections minus add-only's on the same run; "
             "`sparse` keeps the runs at 5% and 10% of the data. Precision and recall: the removed rows against "
             "the truly flipped ones (runs that removed nothing have no precision).", ""]
    rows: list[list[Any]] = []
    for clf in CLASSIFIERS:
        summary[clf] = {}
        for z in NOISE:
            rs = [r for r in data if r["config"]["classifier"] == clf and r["config"]["noise"] == z]
            if not rs:
                continue
            entry: dict[str, Any] = {}
            for method in METHODS[1:]:
                prec = [r["result"][method]["precision"] for r in rs if r["result"][method]["precision"] is not None]
                rec = [r["result"][method]["recall"] for r in rs if r["result"][method]["recall"] is not None]
                gain = [r["result"][method]["accuracy"][last] - r["result"]["add-only"]["accuracy"][last] for r in rs]
                sparse = [r["result"][method]["accuracy"][last] - r["result"]["add-only"]["accuracy"][last]
                          for r in rs if r["config"]["sparsity"] <= 0.1]
                entry[method] = {"precision": _mean(prec), "recall": _mean(rec),
                                 "accuracy_gain_vs_add_only": _mean(gain), "sparse_gain_vs_add_only": _mean(sparse),
                                 "removed": _mean([float(r["result"][method]["removed"]) for r in rs]),
                                 "runs": len(rs)}
                rows.append([clf, z, method, _cell(prec), _cell(rec), _cell(gain, True), _cell(sparse, True),
                             fmt(entry[method]["removed"], 3)])
            entry["add-only"] = {"accuracy": _mean([r["result"]["add-only"]["accuracy"][last] for r in rs])}
            summary[clf][str(z)] = {"precision": entry["hitab"]["precision"], "recall": entry["hitab"]["recall"],
                                    "accuracy_gain_vs_add_only": entry["hitab"]["accuracy_gain_vs_add_only"],
                                    "sparse_gain_vs_add_only": entry["hitab"]["sparse_gain_vs_add_only"],
                                    "baselines": {m: entry[m] for m in ("add-only", "cleanlab", "enn")}}
    lines += [markdown_table(["classifier", "noise", "method", "precision", "recall", "gain", "gain (sparse)",
                              "rows removed"], rows), ""]
    for clf in CLASSIFIERS:
        rs = [r for r in data if r["config"]["classifier"] == clf and r["config"]["noise"] == 0.1
              and r["config"]["sparsity"] <= 0.1]
        if not rs:
            continue
        series = {m: [(float(c), [r["result"][m]["accuracy"][str(c)] for r in rs]) for c in CHECKPOINTS]
                  for m in METHODS}
        name = f"accuracy-{clf}.png"
        line_plot(out / name, series, "corrections", "test accuracy",
                  f"{clf}, 10% noise, 5-10% of the data: accuracy against corrections")
        lines += [f"![{clf}]({name})", ""]
    if loop:
        lines += ["Part (b): in the loop, the scripted demonstrator with a "
                  f"{WRONG_KEY:.0%} wrong-key rate; success on fresh episodes, over seeds.", ""]
        lrows = []
        summary["loop"] = {}
        for sc in SCENARIOS:
            for u in (False, True):
                rs = [r["result"] for r in loop if r["config"]["scenario"] == sc and r["config"]["unlearn"] is u]
                if not rs:
                    continue
                arm = "unlearning" if u else "add-only"
                summary["loop"].setdefault(sc, {})[arm] = {
                    "success_rate": _mean([x["success_rate"] for x in rs]),
                    "corrections": _mean([float(x["corrections"]) for x in rs]),
                    "examples": _mean([float(x["examples"]) for x in rs]),
                    "unlearned": _mean([float(x["unlearned"]) for x in rs]), "runs": len(rs)}
                lrows.append([sc, arm, _cell([x["success_rate"] for x in rs]),
                              _cell([float(x["corrections"]) for x in rs]), _cell([float(x["examples"]) for x in rs]),
                              _cell([float(x["unlearned"]) for x in rs]), len(rs)])
        lines += [markdown_table(["scenario", "arm", "success rate", "corrections", "examples", "unlearned",
                                  "seeds"], lrows), ""]
    (out / "report.md").write_text("\n".join(lines))
    return summary


EXPERIMENT = register(Experiment(
    name="unlearning",
    description=("Corrections with unlearning against add-only and two label cleaners (cleanlab, imbalanced-learn's "
                 "ENN) on scikit-learn's and Weka's data sets × sparsity × noise × C4.5/k-NN/SVM, and servo and "
                 "patrol taught by a demonstrator with a 10% wrong-key rate, with and without unlearning."),
    configs=configs, run=run, report=report, rule=RULE,
), replace=True)

"""``classifier_api_test``: the contract every transition classifier honours, as one function.

::

    >>> from hitab.learn.conformance import classifier_api_test
    >>> classifier_api_test("c45")   # raises AssertionError naming what fails

Like ``world_api_test`` for worlds: a registered name or a factory goes in;
the check fits on data of every feature kind with missing values, one class,
one row, duplicate rows with different labels, predicts for no rows and for
many, round-trips JSON (when the classifier says it can), fits twice with
one seed to compare the models, and asks ``blame`` about a decision that a
planted cluster of wrong labels makes wrong (the suspects are responsible
rows of other labels, nearest first; without them the refit finds the wrong
state less likely there), about one that is right (nobody to blame), and about a
classifier that saw one class (every example). A classifier that reads history (its
``history`` attribute, e.g. ``"hmm"``) gets windows: the current features
then ``history`` past blocks, NaN where a tick is not known.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from hitab.errors import NotFittedError
from hitab.learn.blame import Blame, distances
from hitab.learn.classifiers import TransitionClassifier, classifier_from_json, make_classifier

__all__ = ["classifier_api_test"]

KINDS = ["continuous", "toroidal", "categorical", "boolean"]
PERIODS: list[float | None] = [None, 2 * math.pi, None, None]


def _rows(n: int, rng: np.random.Generator) -> np.ndarray:
    return np.column_stack(
        [rng.uniform(0, 10, n), rng.uniform(-math.pi, math.pi, n), rng.integers(0, 3, n), rng.integers(0, 2, n)]
    ).astype(float)


def _task(n: int, seed: int, history: int) -> tuple[np.ndarray, np.ndarray]:
    """Rows of every kind, labels 0/1/2 from the current features; past blocks (if any) a noisy copy."""
    rng = np.random.default_rng(seed)
    X = _rows(n, rng)
    y = np.where(X[:, 0] < 3, 2, np.where(np.cos(X[:, 1]) > 0, 0, 1)).astype(np.int64)
    if history:
        past = []
        for k in range(history):
            block = X + np.column_stack([rng.normal(0, 0.1, n), rng.normal(0, 0.05, n), np.zeros(n), np.zeros(n)])
            block[rng.random(n) < 0.2 * (k + 1)] = np.nan  # shorter histories: the agent entered later
            past.append(block)
        X = np.hstack([X, *past])
    return X, y


def classifier_api_test(
    classifier: str | Callable[[], TransitionClassifier], *, seed: int = 0, min_accuracy: float = 0.8,
    local: bool = True,
) -> None:
    """Check that a transition classifier honours the ``TransitionClassifier`` contract; AssertionError names what fails.

    ``classifier`` is a registered name or a factory of unfitted instances.
    ``min_accuracy`` is the training accuracy expected on an easy task of
    every feature kind (a decision depending on a distance and an angle).
    ``local``: the classifier decides by the examples near the query (every
    one of hitab's does), so eight wrong labels planted around a point decide
    it, and ``blame`` must name them.
    """
    make: Callable[[], TransitionClassifier] = (
        (lambda: make_classifier(classifier)) if isinstance(classifier, str) else classifier
    )
    probe = make()
    label = getattr(probe, "name", type(probe).__name__)
    h = int(getattr(probe, "history", 0))
    width = 1 + h
    kinds = KINDS * width
    periods = PERIODS * width

    def fit(X: np.ndarray, y: np.ndarray, s: int = seed) -> TransitionClassifier:
        clf = make().fit(X, y, kinds=kinds, periods=periods, seed=s)
        assert isinstance(clf, TransitionClassifier), f"{label}: fit must return the classifier itself"
        return clf

    def outputs(clf: TransitionClassifier, X: np.ndarray, what: str) -> np.ndarray:
        p = clf.predict(X)
        proba = clf.predict_proba(X)
        assert isinstance(p, np.ndarray) and p.dtype == np.int64, f"{label}, {what}: predict must give int64 labels, got {getattr(p, 'dtype', type(p))}"
        assert p.shape == (X.shape[0],), f"{label}, {what}: predict gave shape {p.shape} for {X.shape[0]} rows"
        assert set(p.tolist()) <= set(clf.classes_.tolist()), f"{label}, {what}: predicted labels outside classes_"
        assert proba.shape == (X.shape[0], clf.classes_.size), f"{label}, {what}: predict_proba gave shape {proba.shape}"
        assert np.all(np.isfinite(proba)) and np.allclose(proba.sum(axis=1), 1.0, atol=1e-6), (
            f"{label}, {what}: probabilities must be finite and sum to 1"
        )
        if X.shape[0] and clf.classes_.size > 1:
            # Where one class is clearly the most probable, predict must answer it (ties may go either way).
            srt = np.sort(proba, axis=1)
            clear = srt[:, -1] - srt[:, -2] > 1e-6
            top = clf.classes_[np.argmax(proba, axis=1)]
            bad = np.count_nonzero(clear & (top != p))
            assert bad == 0, f"{label}, {what}: predict disagrees with the clearly most probable class on {bad} rows"
        return p

    # Not fitted.
    try:
        make().predict(_task(2, seed, h)[0])
    except NotFittedError:
        pass
    else:
        raise AssertionError(f"{label}: predict before fit must raise NotFittedError")

    # Every feature kind, missing values in training.
    X, y = _task(150, seed, h)
    X[::9, 0] = np.nan
    X[::13, 1] = np.nan
    clf = fit(X, y)
    assert np.array_equal(clf.classes_, np.array([0, 1, 2])), f"{label}: classes_ must be the sorted labels, got {clf.classes_}"
    acc = float(np.mean(outputs(clf, X, "training rows") == y))
    assert acc >= min_accuracy, f"{label}: training accuracy {acc:.2f} on an easy task, expected >= {min_accuracy}"
    text = clf.describe(["distance", "bearing", "colour", "touching"], ["forward", "turn", "stop"])
    assert isinstance(text, str) and text, f"{label}: describe must return text"

    # Missing and unseen values at predict time; no rows; many rows.
    Xq = _task(40, seed + 1, h)[0]
    Xq[:5, 2] = 9  # a category never seen in training
    Xq[5:10, 0] = np.nan
    Xq[10:15, 1] = np.nan
    Xq[15:20, :] = np.nan
    outputs(clf, Xq, "missing and unseen values")
    empty = clf.predict(np.zeros((0, X.shape[1])))
    assert empty.shape == (0,), f"{label}: predicting no rows must give shape (0,), got {empty.shape}"
    assert clf.predict_proba(np.zeros((0, X.shape[1]))).shape == (0, 3), f"{label}: predict_proba of no rows"
    many = _task(10_000, seed + 2, h)[0]
    assert clf.predict(many).shape == (10_000,), f"{label}: predict for 10,000 agents at once"

    # One class; one row; duplicate rows that disagree; a column that is always missing.
    one = fit(X[:10], np.full(10, 4, dtype=np.int64))
    assert one.classes_.tolist() == [4], f"{label}: one class seen, classes_ {one.classes_}"
    assert one.predict(Xq).tolist() == [4] * len(Xq), f"{label}: a classifier that saw one class must answer it"
    assert np.allclose(one.predict_proba(Xq), 1.0), f"{label}: one class, probability 1"
    single = fit(X[:1], np.array([2], dtype=np.int64))
    assert single.predict(Xq).tolist() == [2] * len(Xq), f"{label}: fitted on one row, it must answer that row's label"
    dup = np.repeat(X[:3], 4, axis=0)
    outputs(fit(dup, np.array([0, 1, 0, 1] * 3, dtype=np.int64)), dup, "duplicate rows with different labels")
    gone = X.copy()
    gone[:, 2::4] = np.nan
    outputs(fit(gone, y), gone, "a column always missing")

    _check_blame(label, fit, X, y, h, seed, kinds, periods, local)

    # Same seed, same model; JSON round trip.
    a, b = fit(X, y, seed + 7), fit(X, y, seed + 7)
    assert np.array_equal(a.predict_proba(Xq), b.predict_proba(Xq)), f"{label}: same data and seed, different models"
    if not getattr(a, "supports_json", False):
        try:
            a.to_json()
        except NotImplementedError:
            return
        raise AssertionError(f"{label}: supports_json is False but to_json did not raise NotImplementedError")
    doc: Any = a.to_json()
    assert json.dumps(doc) == json.dumps(b.to_json()), f"{label}: same data and seed, different JSON"
    doc = json.loads(json.dumps(doc, allow_nan=False))
    assert set(doc) == {"classifier", "params", "model"}, f"{label}: to_json keys {sorted(doc)}"
    back = classifier_from_json(doc)
    assert np.array_equal(back.predict(Xq), a.predict(Xq)), f"{label}: JSON round trip changed predictions"
    assert np.allclose(back.predict_proba(Xq), a.predict_proba(Xq)), f"{label}: JSON round trip changed probabilities"


def _check_blame(
    label: str, fit: Callable[..., TransitionClassifier], X: np.ndarray, y: np.ndarray, h: int, seed: int,
    kinds: list[str], periods: list[float | None], local: bool,
) -> None:
    """``blame`` on a wrong decision made by planted wrong labels, on a right one, and on a constant classifier."""
    rng = np.random.default_rng(seed + 11)
    query = np.array([8.0, 0.0, 1.0, 0.0])  # far from x0 < 3 and at cos(angle) > 0: the task says 0 here
    planted = np.column_stack([8.0 + rng.uniform(-0.15, 0.15, 8), rng.uniform(-0.05, 0.05, 8),
                               np.ones(8), np.zeros(8)])
    if h:
        planted = np.hstack([planted, *[planted + rng.normal(0, 0.02, planted.shape) * np.array([1.0, 1.0, 0.0, 0.0])
                                        for _ in range(h)]])
        query = np.concatenate([query] * (1 + h))
    Xp = np.vstack([X, planted])
    yp = np.append(y, np.ones(8, dtype=np.int64))
    mine = np.arange(X.shape[0], Xp.shape[0])
    clf = fit(Xp, yp)
    wrong = int(clf.predict(query[None])[0])
    if local:
        assert wrong == 1, f"{label}: eight planted rows of label 1 around the query should decide it; got {wrong}"
    wanted = 0 if wrong != 0 else 2
    names = [f"f{j}" for j in range(Xp.shape[1])]
    b = clf.blame(Xp, yp, query, wanted, kinds=kinds, periods=periods, seed=seed, feature_names=names,
                  class_names=["forward", "turn", "stop"])
    where = f"{label}: blame ({getattr(b, 'method', '?')})"
    assert isinstance(b, Blame) and isinstance(b.method, str) and b.method, f"{label}: blame must return a Blame"
    assert b.predicted == wrong and b.wanted == wanted, f"{where}: predicted {b.predicted}, wanted {b.wanted}"
    idx = [s.index for s in b.suspects]
    assert len(set(idx)) == len(idx), f"{where}: expected distinct suspects, got {idx}"
    assert all(0 <= i < yp.size and yp[i] != wanted and s.label == yp[i]
               for i, s in zip(idx, b.suspects, strict=True)), (
        f"{where}: suspects must be rows whose label is not the wanted one, with that label")
    assert all(yp[i] == wanted for i in b.supporters), f"{where}: supporters must say the wanted label"
    dist = distances(Xp, query, kinds=kinds, periods=periods)
    assert np.allclose([s.distance for s in b.suspects], dist[idx]), f"{where}: distances from the query"
    assert all(a.distance <= c.distance + 1e-12 for a, c in zip(b.suspects, b.suspects[1:], strict=False)), (
        f"{where}: suspects must come nearest first")
    assert all(s.why and s.weight > 0 for s in b.suspects), f"{where}: each suspect needs a reason and a weight"
    assert b.size > 0 and isinstance(b.region, str), f"{where}: the region and its size"
    json.dumps(b.to_json(), allow_nan=False)
    if local:
        assert set(idx) & set(mine.tolist()), f"{where}: none of the planted rows is a suspect ({idx})"
        keep = np.setdiff1d(np.arange(yp.size), idx)
        after = fit(Xp[keep], yp[keep])
        p_after = float(after.predict_proba(query[None])[0, list(after.classes_).index(1)]) if 1 in after.classes_ else 0.0
        p_before = float(clf.predict_proba(query[None])[0, list(clf.classes_).index(1)])
        assert p_after < p_before, (
            f"{where}: refitted without its suspects the wrong state is not less likely ({p_after:.3f} vs {p_before:.3f})")
    # Rows that may not be blamed are not; a decision that is already right blames nobody.
    off = np.zeros(yp.size, dtype=bool)
    off[mine] = True
    b2 = clf.blame(Xp, yp, query, wanted, kinds=kinds, periods=periods, seed=seed, eligible=~off)
    assert not {s.index for s in b2.suspects} & set(mine.tolist()), f"{label}: blame named rows marked not eligible"
    right = clf.blame(Xp, yp, query, wrong, kinds=kinds, periods=periods, seed=seed)
    assert right.method == "agrees" and not right.suspects, f"{label}: blame of a right decision must name nobody"
    one = fit(X[:6], np.full(6, 2, dtype=np.int64))
    c = one.blame(X[:6], np.full(6, 2, dtype=np.int64), query, 0, kinds=kinds, periods=periods, seed=seed)
    assert c.method == "constant" and sorted(s.index for s in c.suspects) == list(range(6)), (
        f"{label}: a classifier that saw one class: every example is behind its decisions, got {c.method}")

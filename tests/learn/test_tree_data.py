"""A transition classifier hands over its tree as data: C4.5's arrays, run by plain code, answer as the tree does."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hitab.learn.c45 import NODE_KINDS, TreeData
from hitab.learn.classifiers import make_classifier


def _run(t: TreeData, row: np.ndarray) -> np.ndarray:
    """The tree's class probabilities for one row, walked by the rules TreeData's docstring states."""
    x = row.copy()
    for j, p in enumerate(t.periods):
        if p is not None and not math.isnan(x[j]):
            x[j] = (x[j] + p / 2) % p - p / 2
    out = np.zeros(len(t.classes))

    def walk(q: int, w: float) -> None:
        kind = NODE_KINDS[int(t.kind[q])]
        if kind == "leaf":
            out[:] += w * t.proba[q]
            return
        v, first, n = x[int(t.feature[q])], int(t.first_child[q]), int(t.n_children[q])
        if not math.isnan(v):
            if kind == "numeric":
                walk(first if v - t.threshold[q] < 1e-6 or v <= t.threshold[q] else first + 1, w)
                return
            if kind == "arc":
                walk(first if (v - t.lo[q]) % t.period[q] < t.width[q] else first + 1, w)
                return
            cats = t.categories[int(t.feature[q])]
            assert cats is not None
            hit = np.flatnonzero(cats == v)
            if hit.size:
                walk(first + int(hit[0]), w)
                return
        for b in range(n):  # unknown: every branch, by its share of the training cases
            if w * t.frac[first + b] > 0:
                walk(first + b, w * t.frac[first + b])

    walk(0, 1.0)
    return out


def test_the_c45_tree_handed_over_answers_as_the_classifier_does() -> None:
    rng = np.random.default_rng(4)
    n = 400
    angle = rng.uniform(-math.pi, math.pi, n)
    dist = rng.uniform(0, 5, n)
    seen = rng.integers(0, 2, n).astype(float)
    colour = rng.integers(0, 3, n).astype(float)
    y = np.where((np.abs(angle) < 0.6) & (dist < 3), 1, np.where(colour == 2, 2, 0)).astype(np.int64)
    X = np.stack([angle, dist, seen, colour], axis=1)
    X[rng.random(X.shape) < 0.05] = np.nan
    clf = make_classifier("c45").fit(X, y, kinds=["toroidal", "continuous", "boolean", "categorical"],
                                     periods=[2 * math.pi, None, None, None])
    t = clf.tree_data()
    assert t is not None and t.kind.size > 3 and {NODE_KINDS[int(k)] for k in t.kind} >= {"leaf", "arc", "numeric"}
    assert t.classes.tolist() == [0, 1, 2] and t.feature_kinds == ("toroidal", "continuous", "boolean", "categorical")
    probe = np.vstack([X[:60], [[np.nan, 1.0, 1.0, 7.0], [7.0, np.nan, np.nan, 2.0]]])
    mine = np.array([_run(t, r) for r in probe])
    np.testing.assert_allclose(mine, clf.predict_proba(probe), atol=1e-12)
    t.proba[:] = 0.0  # the arrays are copies: changing them leaves the classifier as it was
    again = clf.tree_data()
    assert again is not None
    np.testing.assert_allclose(np.array([_run(again, r) for r in probe]), mine)


@pytest.mark.parametrize("name", ["oc1", "cart", "knn"])
def test_classifiers_that_are_not_c45_trees_hand_over_none(name: str) -> None:
    X = np.array([[0.0], [1.0], [2.0], [3.0]])
    clf = make_classifier(name).fit(X, np.array([0, 0, 1, 1]), kinds=["continuous"], periods=[None])
    assert clf.tree_data() is None


def test_an_unfitted_c45_classifier_says_so() -> None:
    from hitab.errors import NotFittedError

    with pytest.raises(NotFittedError, match="not fitted"):
        make_classifier("c45").tree_data()

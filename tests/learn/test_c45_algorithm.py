"""C4.5's numbers on small hand-computed data: gain ratio, MDL, fractional cases, pruning, arcs."""

from __future__ import annotations

import math
from statistics import NormalDist

import numpy as np
import pytest

from hitab.learn._c45tree import add_errs
from hitab.learn.c45 import C45


def H(*counts: float) -> float:
    """Entropy in bits of a distribution given by counts."""
    n = sum(counts)
    return -sum(c / n * math.log2(c / n) for c in counts if c)


def E(n: float, e: float, cf: float = 0.25) -> float:
    """C4.5's pessimistic error count for a leaf of n cases with e errors, written out independently."""
    if e == 0:
        return n * (1 - cf ** (1 / n))
    if e < 1:
        return e + E(n, 0, cf) + e * (E(n, 1, cf) - 1 - E(n, 0, cf))
    if e + 0.5 >= n:
        return n
    z = NormalDist().inv_cdf(1 - cf)
    f = (e + 0.5) / n
    r = (f + z * z / (2 * n) + z * math.sqrt(f / n - f * f / n + z * z / (4 * n * n))) / (1 + z * z / n)
    return r * n


def scores(X: np.ndarray, y: list[object], **params: object) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    gain, ratio, _ok, mid = C45(**params)._builder(X, y).score_root()  # type: ignore[arg-type]
    return gain, ratio, mid


# Quinlan's 14 "play golf" cases: outlook (sunny 0, overcast 1, rain 2), temperature, humidity, windy.
WEATHER = np.array(
    [
        [0, 85, 85, 0], [0, 80, 90, 1], [1, 83, 78, 0], [2, 70, 96, 0], [2, 68, 80, 0],
        [2, 65, 70, 1], [1, 64, 65, 1], [0, 72, 95, 0], [0, 69, 70, 0], [2, 75, 80, 0],
        [0, 75, 70, 1], [1, 72, 90, 1], [1, 81, 75, 0], [2, 71, 80, 1],
    ],
    dtype=float,
)
PLAY = ["no", "no", "yes", "yes", "yes", "no", "yes", "no", "yes", "yes", "yes", "yes", "yes", "no"]
WEATHER_KINDS = ["categorical", "continuous", "continuous", "boolean"]


def test_gain_and_gain_ratio_of_categorical_tests():
    gain, ratio, _ = scores(WEATHER, PLAY, feature_kinds=WEATHER_KINDS)
    g_outlook = H(9, 5) - (5 / 14 * H(2, 3) + 4 / 14 * H(4) + 5 / 14 * H(3, 2))
    assert gain[0] == pytest.approx(g_outlook, abs=1e-12)
    assert g_outlook == pytest.approx(0.2467, abs=1e-4)  # Quinlan's 0.247 bits
    assert ratio[0] == pytest.approx(g_outlook / H(5, 4, 5), abs=1e-12)  # 0.156
    g_windy = H(9, 5) - (8 / 14 * H(6, 2) + 6 / 14 * H(3, 3))
    assert gain[3] == pytest.approx(g_windy, abs=1e-12)
    assert ratio[3] == pytest.approx(g_windy / H(8, 6), abs=1e-12)


def test_weather_tree_is_quinlans():
    tree = C45(feature_kinds=WEATHER_KINDS).fit(WEATHER, PLAY)
    assert tree.to_text(["outlook", "temperature", "humidity", "windy"]) == (
        "\noutlook = 0\n|   humidity <= 75: yes (2.0)\n|   humidity > 75: no (3.0)"
        "\noutlook = 1: yes (4.0)"
        "\noutlook = 2\n|   windy = false: yes (3.0)\n|   windy = true: no (2.0)"
    )
    assert (tree.node_count_, tree.get_n_leaves(), tree.get_depth()) == (8, 5, 2)


def test_threshold_gain_carries_the_mdl_correction_and_lands_on_a_training_value():
    X = np.array([[1.0], [2.0], [3.0], [4.0], [5.0], [6.0]])
    y = ["a", "a", "a", "b", "b", "b"]
    gain, ratio, mid = scores(X, y)
    # Cut points with two or more cases a side: after 2, 3 and 4, so log2(3) bits over 6 cases.
    assert gain[0] == pytest.approx(1 - math.log2(3) / 6, abs=1e-12)
    assert ratio[0] == pytest.approx(gain[0] / H(3, 3), abs=1e-12)
    assert mid[0] == 3.5
    assert C45().fit(X, y).to_text() == "\nx0 <= 3: a (3.0)\nx0 > 3: b (3.0)"


def test_mdl_penalty_can_forbid_a_split():
    # Best cut (after 2 of 8) gains H(4,4) - 6/8 H(2,4) = 0.311 bits; log2(5)/8 = 0.290 would still allow
    # it, but with min_leaf=1 there are 7 cut points and log2(7)/8 = 0.351 > 0.311.
    X = np.arange(1.0, 9.0)[:, None]
    y = ["a", "a", "b", "a", "b", "b", "a", "b"]
    gain, _, _ = scores(X, y, min_leaf=1)
    assert not gain[0] > 0
    assert C45(min_leaf=1).fit(X, y).node_count_ == 1


def test_missing_values_give_fractional_cases():
    X = np.array([[1.0], [2.0], [3.0], [4.0], [5.0], [6.0], [np.nan]])
    y = ["a", "a", "a", "b", "b", "b", "a"]
    gain, ratio, _ = scores(X, y)
    # Gain on the 6 known cases, scaled by 6/7; split information counts the unknown as a third branch.
    g = 6 / 7 * 1.0 - math.log2(3) / 7
    assert gain[0] == pytest.approx(g, abs=1e-12)
    assert ratio[0] == pytest.approx(g / H(3, 3, 1), abs=1e-12)
    tree = C45(prune=False).fit(X, y)
    # The unknown case goes down both branches with weight 3/6.
    assert tree.to_text() == "\nx0 <= 3: a (3.5)\nx0 > 3: b (3.5/0.5)"
    p = tree.predict_proba(np.array([[np.nan], [2.0], [5.0]]))
    np.testing.assert_allclose(p[0], 0.5 * np.array([1, 0]) + 0.5 * np.array([0.5, 3]) / 3.5)
    np.testing.assert_allclose(p[1], [1, 0])
    np.testing.assert_allclose(p[2], [0.5 / 3.5, 3 / 3.5])


def test_pessimistic_error_matches_the_formula():
    for n, e in [(6, 0), (10, 4), (5, 2), (9, 4), (2, 0), (3, 0.5), (7, 6.8), (100, 13)]:
        assert add_errs(n, e, 0.25) + e == pytest.approx(E(n, e), rel=1e-9)


def test_pruning_replaces_a_subtree_by_a_leaf():
    X = np.array([8, 1, 4, 3, 3, 7, 1, 5, 1, 2], dtype=float)[:, None]
    y = [1, 0, 0, 1, 0, 1, 1, 1, 0, 1]
    assert C45(prune=False).fit(X, y).to_text() == "\nx0 <= 4: 0 (7.0/3.0)\nx0 > 4: 1 (3.0)"
    # As a leaf: 10 cases, 4 wrong; as a tree: leaves (7, 3 wrong) and (3, none wrong).
    leaf, subtree = E(10, 4), E(7, 3) + E(3, 0)
    assert leaf <= subtree + 0.1
    assert C45().fit(X, y).to_text() == ": 1 (10.0/4.0)"


RAISE_X = np.array([[6, 4], [5, 8], [7, 2], [6, 8], [3, 5], [9, 0], [8, 7], [2, 2], [6, 9], [6, 4], [6, 1]], dtype=float)
RAISE_Y = [1, 2, 1, 1, 0, 0, 2, 0, 1, 0, 1]


def test_pruning_raises_the_largest_branch():
    unraised = "\nx1 <= 5\n|   x0 <= 3: 0 (2.0)\n|   x0 > 3: 1 (5.0/2.0)\nx1 > 5: 1 (4.0/2.0)"
    assert C45(subtree_raising=False).fit(RAISE_X, RAISE_Y).to_text() == unraised
    # The subtree under x1 <= 5 (7 cases) takes all 11: x0 <= 3 gets 2 (no errors), x0 > 3 gets 9 (4 wrong).
    tree, branch, leaf = E(2, 0) + E(5, 2) + E(4, 2), E(2, 0) + E(9, 4), E(11, 6)
    assert leaf > branch + 0.1  # not a leaf ...
    assert branch <= tree + 0.1  # ... but the raised branch
    raised = C45().fit(RAISE_X, RAISE_Y)
    assert raised.to_text() == "\nx0 <= 3: 0 (2.0)\nx0 > 3: 1 (9.0/4.0)"
    assert raised.node_count_ == 3


ANGLES = np.array([2.9, 3.0, 3.1, -3.1, -3.0, -2.9, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5])[:, None]
SIDES = ["behind"] * 6 + ["ahead"] * 6


def test_arc_split_wraps_around_pi():
    gain, ratio, _ = scores(ANGLES, SIDES, feature_kinds=["toroidal"])
    # 12 cut points on the circle; pairs leaving at least 2 cases a side: sum over arc sizes 2..10 of (12 - size).
    pairs = sum(12 - d for d in range(2, 11))
    assert pairs == 54
    assert gain[0] == pytest.approx(1 - math.log2(54) / 12, abs=1e-12)
    assert ratio[0] == pytest.approx(gain[0], abs=1e-12)
    tree = C45(feature_kinds=["toroidal"]).fit(ANGLES, SIDES)
    assert tree.to_text(["bearing"]) == "\nbearing in [2.9, -1): behind (6.0)\nbearing not in [2.9, -1): ahead (6.0)"
    probe = np.array([[math.pi], [-math.pi], [2.95], [-2.0], [3.3], [0.3], [2.8], [-7.0]])
    assert tree.predict(probe).tolist() == ["behind", "behind", "behind", "behind", "behind", "ahead", "ahead", "ahead"]


def test_arc_search_on_many_class_boundaries_finds_the_best_arc():
    # 600 bearings, "front" inside [-0.8, 0.8) with a quarter of the labels flipped: far more
    # class boundaries than the exhaustive pair search takes, so the grid-and-refine search runs.
    rng = np.random.default_rng(7)
    x = rng.uniform(-math.pi, math.pi, 600)
    inside = (x >= -0.8) & (x < 0.8)
    y = np.where(inside ^ (rng.random(600) < 0.25), "front", "other")
    gain, _ratio, _ = scores(x[:, None], list(y), feature_kinds=["toroidal"])
    # Brute force over every pair of cuts between sorted values, both arcs at least minSplit = 25.
    order = np.argsort(x)
    front = (y[order] == "front").astype(float)
    n = x.size
    changes = int((front[1:] != front[:-1]).sum())
    assert changes > 128
    cum = np.concatenate([[0.0], np.cumsum(front)])  # front cases among the first i sorted cases
    i, j = np.triu_indices(n, 1)  # cuts before sorted cases i < j (cut 0 is the one across ±π)
    a = (j - i).astype(float)
    ok = (a >= 25) & (n - a >= 25)
    i, j, a = i[ok], j[ok], a[ok]
    fin = cum[j] - cum[i]
    fout = cum[n] - fin

    def h(p: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            return -np.nan_to_num(p * np.log2(p)) - np.nan_to_num((1 - p) * np.log2(1 - p))

    before = h(np.array([cum[n] / n]))[0]
    after = (a * h(fin / a) + (n - a) * h(fout / (n - a))) / n
    best = float((before - after).max())
    assert gain[0] == pytest.approx(best - math.log2(ok.sum()) / n, abs=1e-9)
    tree = C45(feature_kinds=["toroidal"]).fit(x[:, None], y)
    root = tree.tree_
    assert root.kind == 3 and abs(root.lo + 0.8) < 0.1 and abs(root.hi - 0.8) < 0.1


def test_arc_split_with_a_period_in_degrees():
    X = np.array([350, 355, 0, 5, 10, 90, 120, 150, 180, 200], dtype=float)[:, None]
    y = ["north"] * 5 + ["other"] * 5
    tree = C45(feature_kinds=["toroidal"], periods=[360.0]).fit(X, y)
    assert tree.to_text(["heading"]) == "\nheading in [-10, 90): north (5.0)\nheading not in [-10, 90): other (5.0)"
    assert tree.predict(np.array([[359.0], [725.0], [-20.0], [100.0]])).tolist() == ["north", "north", "other", "other"]


def test_a_linear_threshold_cannot_separate_what_an_arc_can():
    continuous = C45().fit(ANGLES, SIDES)
    toroidal = C45(feature_kinds=["toroidal"]).fit(ANGLES, SIDES)
    assert continuous.node_count_ > toroidal.node_count_ == 3


def test_unseen_category_is_treated_as_missing():
    X = np.array([[0], [0], [0], [1], [1], [1], [2], [2]], dtype=float)
    y = ["a", "a", "a", "b", "b", "b", "c", "c"]
    tree = C45(feature_kinds=["categorical"]).fit(X, y)
    assert tree.to_text() == "\nx0 = 0: a (3.0)\nx0 = 1: b (3.0)\nx0 = 2: c (2.0)"
    p = tree.predict_proba(np.array([[7.0], [np.nan]]))
    np.testing.assert_allclose(p, [[3 / 8, 3 / 8, 2 / 8]] * 2)
    assert tree.predict(np.array([[7.0]])).tolist() == ["a"]  # a tie goes to the first class


def test_empty_branch_answers_like_its_parent():
    # At the node for x0 > 1, category 2 of x1 never occurs: its leaf is empty and predicts the node's majority.
    X = np.array([[0, 2], [0, 2], [0, 1], [5, 0], [5, 0], [5, 0], [6, 1], [6, 1], [7, 1]], dtype=float)
    y = ["a", "a", "a", "b", "b", "b", "c", "c", "c"]
    tree = C45(feature_kinds=["continuous", "categorical"], prune=False, min_leaf=1).fit(X, y)
    text = tree.to_text()
    assert "x1 = 2: b (0.0)" in text or "x1 = 2: c (0.0)" in text, text
    leaf_class = "b" if "x1 = 2: b (0.0)" in text else "c"
    assert tree.predict(np.array([[6.0, 2.0]])).tolist() == [leaf_class]

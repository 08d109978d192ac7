"""Compiled inner loops of OC1: the search for one node's oblique hyperplane, and prediction.

``find_split`` is the node-level procedure of Murthy, Kasif & Salzberg (JAIR
1994, section 2): start from the best axis-parallel split; perturb one
coefficient at a time, each time moving it to its best value by the 1-D
threshold trick (every example j has the value U_j of the coefficient at which
it changes sides, so the best value is the best univariate split of the U_j);
when a whole cycle over the coefficients brings no improvement, try random
jumps (moving the hyperplane along a random direction by the best amount,
found by the same trick); then restart from random hyperplanes and keep the
best. A move that leaves the impurity unchanged is taken with probability
``exp(-k)`` after k such moves in a row (the paper's stagnation rule), which
lets the search walk along plateaux without cycling for ever.

Randomness is a xorshift generator whose state the caller seeds, so a node's
search is a pure function of its data and its seed. Loops only; nothing
recursive (Numba's on-disk cache does not survive recursive functions).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

TWOING, GINI, ENTROPY, MAX_MINORITY, SUM_MINORITY, SUM_VARIANCE = 0, 1, 2, 3, 4, 5
EPS = 1e-12  # an impurity must drop by more than this to count as an improvement


@njit(cache=True)
def _next(state: np.ndarray) -> float:
    """A uniform number in [0, 1) from the xorshift64* generator held in ``state[0]``."""
    x = state[0]
    x ^= x >> np.uint64(12)
    x ^= x << np.uint64(25)
    x ^= x >> np.uint64(27)
    state[0] = x
    r = x * np.uint64(2685821657736338717)
    return float(r >> np.uint64(11)) / 9007199254740992.0


@njit(cache=True)
def impurity(left: np.ndarray, right: np.ndarray, measure: int) -> float:
    """Impurity of a two-way partition from its per-class counts (lower is better for every measure)."""
    C = left.size
    nl = 0.0
    nr = 0.0
    for c in range(C):
        nl += left[c]
        nr += right[c]
    n = nl + nr
    if measure == TWOING:
        if nl == 0.0 or nr == 0.0:
            return 0.0
        s = 0.0
        for c in range(C):
            s += abs(left[c] / nl - right[c] / nr)
        return -(nl / n) * (nr / n) / 4.0 * s * s
    if measure in (MAX_MINORITY, SUM_MINORITY):
        ml = 0.0
        mr = 0.0
        for c in range(C):
            ml = max(ml, left[c])
            mr = max(mr, right[c])
        a = nl - ml
        b = nr - mr
        return max(a, b) if measure == MAX_MINORITY else a + b
    # Gini, entropy and the sum of variances: what each non-empty side adds.
    out = 0.0
    for side in range(2):
        m = nl if side == 0 else nr
        if m != 0.0:
            out += _side_impurity(left if side == 0 else right, m, n, measure)
    return out


@njit(cache=True)
def _side_impurity(cnt: np.ndarray, m: float, n: float, measure: int) -> float:
    """One side's term (``m`` of the ``n`` cases, class counts ``cnt``) of Gini, entropy or the sum of variances."""
    C = cnt.size
    if measure == GINI:
        h = 1.0
        for c in range(C):
            p = cnt[c] / m
            h -= p * p
        return m / n * h
    if measure == ENTROPY:
        h = 0.0
        for c in range(C):
            if cnt[c] > 0.0:
                p = cnt[c] / m
                h -= p * math.log2(p)
        return m / n * h
    # SUM_VARIANCE: the class codes taken as numbers, the variance of the side.
    s1 = 0.0
    s2 = 0.0
    for c in range(C):
        s1 += c * cnt[c]
        s2 += c * c * cnt[c]
    mu = s1 / m
    return s2 / m - mu * mu


@njit(cache=True)
def _partition_impurity(V: np.ndarray, y: np.ndarray, C: int, measure: int) -> tuple[float, bool]:
    """Impurity of the split {V <= 0} / {V > 0}, and whether both sides are non-empty."""
    left = np.zeros(C)
    right = np.zeros(C)
    for j in range(V.size):
        if V[j] > 0.0:
            right[y[j]] += 1.0
        else:
            left[y[j]] += 1.0
    ok = left.sum() > 0.0 and right.sum() > 0.0
    return impurity(left, right, measure), ok


@njit(cache=True)
def best_shift(V: np.ndarray, s: np.ndarray, y: np.ndarray, C: int, measure: int) -> tuple[float, float, bool]:
    """The 1-D threshold trick: the t minimising the impurity of the split by ``V + t·s > 0``.

    Example j changes sides at t = U_j = -V_j / s_j; between consecutive U
    values the partition is constant, so the candidates are their midpoints.
    Returns (t, impurity, found); found is False when no t splits the examples
    into two non-empty sides.
    """
    n = V.size
    left = np.zeros(C)
    right = np.zeros(C)
    u = np.empty(n)
    k = 0
    idx = np.empty(n, dtype=np.int64)
    # t = -inf: above (right) are the examples with s < 0, and those with s = 0 and V > 0.
    for j in range(n):
        if s[j] < 0.0 or (s[j] == 0.0 and V[j] > 0.0):
            right[y[j]] += 1.0
        else:
            left[y[j]] += 1.0
        if s[j] != 0.0:
            u[k] = -V[j] / s[j]
            idx[k] = j
            k += 1
    if k == 0:
        return 0.0, 0.0, False
    u = u[:k]
    idx = idx[:k]
    order = np.argsort(u, kind="mergesort")
    best_imp = np.inf
    best_t = 0.0
    found = False
    i = 0
    while i < k:
        # Pass every example whose U equals this one: each changes sides.
        u0 = u[order[i]]
        while i < k and u[order[i]] == u0:
            j = idx[order[i]]
            if s[j] > 0.0:
                left[y[j]] -= 1.0
                right[y[j]] += 1.0
            else:
                right[y[j]] -= 1.0
                left[y[j]] += 1.0
            i += 1
        if left.sum() <= 0.0 or right.sum() <= 0.0:
            continue
        if i == k:
            # Beyond the last crossing: any larger t will do; keep it close.
            t = u0 + max(1e-6, abs(u0) * 1e-6)
        else:
            t = 0.5 * (u0 + u[order[i]])
        imp = impurity(left, right, measure)
        if imp < best_imp - EPS:
            best_imp = imp
            best_t = t
            found = True
    return best_t, best_imp, found


@njit(cache=True)
def best_axis_split(X: np.ndarray, y: np.ndarray, C: int, measure: int) -> tuple[int, float, float, bool]:
    """The best axis-parallel split x_f <= threshold: (feature, threshold, impurity, found)."""
    n, d = X.shape
    best_f = -1
    best_thr = 0.0
    best_imp = np.inf
    for f in range(d):
        col = X[:, f]
        order = np.argsort(col, kind="mergesort")
        left = np.zeros(C)
        right = np.zeros(C)
        for j in range(n):
            right[y[j]] += 1.0
        i = 0
        while i < n - 1:
            v0 = col[order[i]]
            while i < n and col[order[i]] == v0:
                j = order[i]
                left[y[j]] += 1.0
                right[y[j]] -= 1.0
                i += 1
            if i >= n:
                break
            imp = impurity(left, right, measure)
            if imp < best_imp - EPS:
                best_imp = imp
                best_f = f
                best_thr = 0.5 * (v0 + col[order[i]])
    return best_f, best_thr, best_imp, best_f >= 0


@njit(cache=True)
def _perturb_and_jump(
    Xa: np.ndarray, y: np.ndarray, C: int, measure: int, a: np.ndarray, jumps: int, max_cycles: int,
    state: np.ndarray,
) -> float:
    """Hill-climb the hyperplane ``a`` (changed in place) from its start; returns its impurity."""
    n, d1 = Xa.shape
    V = Xa @ a
    cur, ok = _partition_impurity(V, y, C, measure)
    if not ok:
        cur = np.inf
    R = np.empty(d1)
    s = np.empty(n)
    stagnant = 0
    cycles = 0
    while True:
        # Deterministic perturbation: cycle over the coefficients (the bias last) until a
        # whole cycle brings no improvement.
        improved = True
        while improved and cycles < max_cycles:
            improved = False
            cycles += 1
            for m in range(d1):
                t, imp, found = best_shift(V, Xa[:, m], y, C, measure)
                if not found or t == 0.0:
                    continue
                if imp < cur - EPS:
                    cur = imp
                    stagnant = 0
                    improved = True
                elif imp <= cur + EPS and _next(state) < math.exp(-stagnant):
                    stagnant += 1
                else:
                    continue
                a[m] += t
                for j in range(n):
                    V[j] += t * Xa[j, m]
        # A local minimum: random jumps along random directions.
        jumped = False
        for _ in range(jumps):
            for m in range(d1):
                R[m] = 2.0 * _next(state) - 1.0
            for j in range(n):
                acc = 0.0
                for m in range(d1):
                    acc += Xa[j, m] * R[m]
                s[j] = acc
            t, imp, found = best_shift(V, s, y, C, measure)
            if found and imp < cur - EPS:
                cur = imp
                stagnant = 0
                for m in range(d1):
                    a[m] += t * R[m]
                for j in range(n):
                    V[j] += t * s[j]
                jumped = True
                break
        if not jumped or cycles >= max_cycles:
            return cur


@njit(cache=True)
def find_split(
    X: np.ndarray, y: np.ndarray, C: int, measure: int, restarts: int, jumps: int, max_cycles: int, seed: int,
    oblique: bool,
) -> tuple[np.ndarray, float, bool]:
    """OC1's hyperplane for one node: coefficients (d weights then the bias) with x·w + b > 0 going right.

    Returns (a, impurity, found). With ``oblique`` False this is the best
    axis-parallel split alone (OC1's axis-parallel mode).
    """
    n, d = X.shape
    a_best = np.zeros(d + 1)
    f, thr, imp_axis, found = best_axis_split(X, y, C, measure)
    if not found:
        return a_best, np.inf, False
    a_best[f] = 1.0
    a_best[d] = -thr
    best = imp_axis
    if not oblique or d == 1:
        return a_best, best, True
    Xa = np.empty((n, d + 1))
    Xa[:, :d] = X
    Xa[:, d] = 1.0
    state = np.empty(1, dtype=np.uint64)
    state[0] = np.uint64(seed) * np.uint64(0x9E3779B97F4A7C15) + np.uint64(0x632BE59BD9B4E5)
    if state[0] == np.uint64(0):
        state[0] = np.uint64(1)
    a = np.empty(d + 1)
    for r in range(restarts + 1):
        if r == 0:
            a[:] = a_best  # the first start: the best axis-parallel split
        else:
            for m in range(d):
                a[m] = 2.0 * _next(state) - 1.0
            a[d] = 0.0  # the bias is then perturbed first along with the others
        imp = _perturb_and_jump(Xa, y, C, measure, a, jumps, max_cycles, state)
        if imp < best - EPS:
            best = imp
            a_best[:] = a
    return a_best, best, True


@njit(cache=True)
def predict_tree(
    X: np.ndarray, coef: np.ndarray, left: np.ndarray, right: np.ndarray, dist: np.ndarray
) -> np.ndarray:
    """Class probabilities of each row: walk from the root (node 0) while the node has children."""
    n, d = X.shape
    C = dist.shape[1]
    out = np.zeros((n, C))
    for i in range(n):
        k = 0
        while left[k] >= 0:
            v = coef[k, d]
            for m in range(d):
                v += coef[k, m] * X[i, m]
            k = right[k] if v > 0.0 else left[k]
        tot = 0.0
        for c in range(C):
            tot += dist[k, c]
        for c in range(C):
            out[i, c] = dist[k, c] / tot if tot > 0.0 else 1.0 / C
    return out


@njit(cache=True)
def route(X: np.ndarray, coef: np.ndarray, left: np.ndarray, right: np.ndarray) -> np.ndarray:
    """The node each row's path visits at each depth (-1 after its leaf): (n, depth + 1)."""
    n, d = X.shape
    depth = 0
    # Depth of the tree, by walking parent links implied by the child arrays.
    k_depth = np.zeros(left.size, dtype=np.int64)
    for k in range(left.size):
        if left[k] >= 0:
            k_depth[left[k]] = k_depth[k] + 1
            k_depth[right[k]] = k_depth[k] + 1
            depth = max(depth, k_depth[k] + 1)
    out = np.full((n, depth + 1), -1, dtype=np.int64)
    for i in range(n):
        k = 0
        t = 0
        out[i, 0] = 0
        while left[k] >= 0:
            v = coef[k, d]
            for m in range(d):
                v += coef[k, m] * X[i, m]
            k = right[k] if v > 0.0 else left[k]
            t += 1
            out[i, t] = k
    return out

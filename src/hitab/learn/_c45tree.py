"""The C4.5 release 8 tree builder, pruner and compiled predictor behind :class:`hitab.learn.C45`.

It works on already-validated arrays: ``X`` (float64, NaN = missing, toroidal
columns reduced to ``[-P/2, P/2)``), integer class codes ``y`` and per-column
kinds. The numbers follow Quinlan's C4.5 release 8 as Weka's J48 implements it
with its defaults, including J48's tolerances (``1e-6`` comparisons, ``1e-5``
between distinct values, ``1e-3`` for the average-gain rule and collapsing),
so that trees, thresholds and printed counts come out the same.

Toroidal columns are hitab's extension: the test is an arc ``[lo, hi)`` and its
complement, two cut points on the circle chosen by the same gain/gain-ratio
criterion. Cut points are restricted to class boundaries (Fayyad & Irani: the
entropy-optimal cuts lie on them, and moving a cut inside a one-class run
cannot beat its ends), and the MDL penalty counts every admissible pair of cuts,
since the receiver of the tree does not know where the class boundaries are.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.special import ndtri

__all__ = ["ARC", "CAT", "CATS", "CONT", "LEAF", "NUM", "TOR", "Builder", "Compiled", "Node", "compile_tree"]

ARC_EXACT_CUTS = 128  # arcs are searched over every pair of cuts up to this many class boundaries
ARC_GRID = 64  # beyond that: the best pair on a grid of this many cuts, then each cut refined
SMALL = 1e-6  # Weka's Utils.SMALL: every "greater"/"equal" between weights goes through it
_LN2 = math.log(2.0)

CONT, CAT, TOR = 0, 1, 2  # column kinds (booleans are two-valued categories)
LEAF, NUM, CATS, ARC = 0, 1, 2, 3  # node kinds


def _lnf(x: np.ndarray) -> np.ndarray:
    """x·ln(x), 0 below 1e-6, elementwise (C4.5's entropy building block)."""
    safe = np.where(x < 1e-6, 1.0, x)
    return np.where(x < 1e-6, 0.0, safe * np.log(safe))


def _lnf1(x: float) -> float:
    return 0.0 if x < 1e-6 else x * math.log(x)


def add_errs(n: float, e: float, cf: float) -> float:
    """Extra errors predicted at confidence ``cf`` for a leaf with ``n`` cases, ``e`` wrong.

    The upper limit of the binomial confidence interval (normal approximation
    with continuity correction), with C4.5's special cases below one error and
    near ``n``.
    """
    if e < 1:
        base = n * (1 - math.pow(cf, 1 / n))
        if e == 0:
            return base
        return base + e * (add_errs(n, 1, cf) - base)
    if e + 0.5 >= n:
        return max(n - e, 0.0)
    z = float(ndtri(1 - cf))
    f = (e + 0.5) / n
    r = (f + (z * z) / (2 * n) + z * math.sqrt((f / n) - (f * f / n) + (z * z / (4 * n * n)))) / (
        1 + (z * z) / n
    )
    return r * n - e


def max_class(counts: np.ndarray) -> int:
    """First class whose count beats every earlier one by more than 1e-6 (J48's maxClass)."""
    best, idx = 0.0, 0
    for i, c in enumerate(counts.tolist()):
        if c - best > SMALL:
            best, idx = c, i
    return idx


def _max_class_rows(counts: np.ndarray) -> np.ndarray:
    """max_class for each row of a (rows, classes) array."""
    best = np.zeros(counts.shape[0])
    idx = np.zeros(counts.shape[0], dtype=np.int64)
    for c in range(counts.shape[1]):
        up = counts[:, c] - best > SMALL
        best = np.where(up, counts[:, c], best)
        idx[up] = c
    return idx


def _num_incorrect(counts: np.ndarray) -> float:
    return float(counts.sum() - counts[max_class(counts)])


def _first_record(g: np.ndarray) -> int:
    """Index a sequential scan ``if g[i] > best + 1e-6: best = g[i]`` (best starting at 0) ends on.

    -1 if no entry beats 0 by 1e-6. Vectorised for the usual case; falls back
    to the scan itself only when near-ties (within 1e-6) make the shortcut
    unsafe.
    """
    if g.size == 0:
        return -1
    m = float(g.max())
    if not m > SMALL:
        return -1
    f0 = int(np.argmax(g >= m - SMALL))
    if f0 == 0 or float(g[:f0].max()) + SMALL < float(g[f0]):
        return f0
    best, idx = 0.0, -1
    for i, v in enumerate(g.tolist()):
        if v > best + SMALL:
            best, idx = v, i
    return idx


@dataclass(slots=True)
class Node:
    """One node of a C4.5 tree while it is built and pruned (and after loading from JSON).

    ``dist`` is the class distribution per branch, unknown-valued cases
    included (shape ``(n_branches, n_classes)``), for a split; the class
    distribution of the leaf's cases (shape ``(1, n_classes)``) for a leaf.
    """

    kind: int
    dist: np.ndarray
    feature: int = -1
    threshold: float = 0.0
    lo: float = 0.0
    hi: float = 0.0
    period: float = 0.0
    children: list[Node] = field(default_factory=list)
    empty: bool = False
    idx: np.ndarray | None = None
    w: np.ndarray | None = None

    @property
    def n_branches(self) -> int:
        return len(self.children)

    def class_counts(self) -> np.ndarray:
        return self.dist.sum(axis=0)


@dataclass(slots=True)
class _Candidate:
    feature: int
    kind: int
    gain: float
    ratio: float
    threshold: float = 0.0  # NUM: midpoint, later the largest training value below it
    cuts: tuple[int, int] = (0, 0)  # ARC: gap indices
    mids: tuple[float, float] = (0.0, 0.0)


class Builder:
    """Grows, collapses and prunes one C4.5 tree on validated arrays."""

    def __init__(
        self,
        X: np.ndarray,
        y: np.ndarray,
        n_classes: int,
        kinds: Sequence[int],
        periods: Sequence[float],
        codes: np.ndarray,
        n_values: Sequence[int],
        *,
        min_leaf: int,
        confidence: float,
        prune: bool,
        subtree_raising: bool,
    ) -> None:
        self.X = X
        self.y = y
        self.C = n_classes
        self.kinds = list(kinds)
        self.periods = list(periods)
        self.codes = codes  # (n, m) int64 category index per categorical column, -1 missing
        self.n_values = list(n_values)
        self.min_leaf = float(min_leaf)
        # Weka keeps the confidence factor as a Java float.
        self.cf = float(np.float32(confidence))
        self.prune_tree = prune
        self.subtree_raising = subtree_raising
        n, m = X.shape
        self.cont = [j for j in range(m) if self.kinds[j] == CONT]
        self.cat = [j for j in range(m) if self.kinds[j] == CAT]
        self.tor = [j for j in range(m) if self.kinds[j] == TOR]
        # J48 leaves many-valued nominal attributes out of the average gain,
        # unless every attribute is such a nominal one.
        many = [self.n_values[j] >= 0.3 * n for j in self.cat]
        all_many = bool(self.cat) and not self.cont and not self.tor and all(many)
        in_average = [True] * m
        for j, is_many in zip(self.cat, many, strict=True):
            in_average[j] = all_many or not is_many
        self.sorted_all = {}
        for j in self.cont + self.tor:
            col = X[:, j]
            self.sorted_all[j] = np.sort(col[~np.isnan(col)])
        self.xlnx = _lnf(np.arange(n + 2, dtype=float))  # x·ln(x) of whole case counts
        self.dxlnx = np.concatenate([[0.0], np.diff(self.xlnx)])  # k·ln(k) - (k-1)·ln(k-1)
        self.in_average = np.array(in_average, dtype=bool)
        if self.cont:
            self.Xc = np.ascontiguousarray(X[:, self.cont])
            # Rank of each case in each continuous column (missing last), for one
            # sort per level that orders every node's block by value.
            o = np.argsort(self.Xc, axis=0, kind="stable")
            self.ranks = np.empty_like(o)
            np.put_along_axis(self.ranks, o, np.arange(n)[:, None], axis=0)
        self.cat_eval = [j for j in self.cat if self.n_values[j] > 0]
        self.cat_k = np.array([self.n_values[j] for j in self.cat_eval], dtype=np.int64)
        self.cat_off = np.concatenate([[0], np.cumsum(self.cat_k)[:-1]]).astype(np.int64)

    # ------------------------------------------------------------------ growing
    def build(self) -> Node:
        root = self._grow_levels()
        self._collapse(root)
        if self.prune_tree:
            self._prune(root)
        self._drop_data(root)
        return root

    def _counts(self, idx: np.ndarray, w: np.ndarray) -> np.ndarray:
        return np.bincount(self.y[idx], weights=w, minlength=self.C).astype(float)

    def _grow_levels(self) -> Node:
        """Grow the tree breadth first, evaluating every open node of a level in one pass.

        A level is a list of nodes and the cases reaching each, stored as
        contiguous blocks of (case, weight) entries; a case with an unknown
        tested value appears in every branch below with a fractional weight.
        Doing a level at once keeps the number of NumPy calls proportional to
        the depth of the tree rather than to its number of nodes.
        """
        n = self.X.shape[0]
        root = Node(LEAF, np.zeros((1, self.C)))
        nodes = [root]
        e_idx = np.arange(n)
        e_w = np.ones(n)
        e_q = np.zeros(n, dtype=np.int64)
        while nodes:
            nodes, e_idx, e_w, e_q = self._grow_level(nodes, e_idx, e_w, e_q)
        return root

    def _grow_level(
        self, nodes: list[Node], e_idx: np.ndarray, e_w: np.ndarray, e_q: np.ndarray
    ) -> tuple[list[Node], np.ndarray, np.ndarray, np.ndarray]:
        C = self.C
        Q = len(nodes)
        bounds = np.searchsorted(e_q, np.arange(Q + 1))
        for q, nd in enumerate(nodes):
            nd.idx, nd.w = e_idx[bounds[q] : bounds[q + 1]], e_w[bounds[q] : bounds[q + 1]]
        ey = self.y[e_idx]
        counts = np.bincount(e_q * C + ey, weights=e_w, minlength=Q * C).reshape(Q, C)
        totals = counts.sum(axis=1)
        top = _max_class_rows(counts)
        open_ = ~((totals - 2 * self.min_leaf < -SMALL) | (np.abs(totals - counts[np.arange(Q), top]) < SMALL))
        for q, nd in enumerate(nodes):
            nd.dist = counts[q][None, :].copy()
            nd.empty = abs(float(totals[q])) < SMALL
        if not open_.any():
            return [], e_idx[:0], e_w[:0], e_q[:0]
        # Entries of the open nodes only, renumbered 0..A-1.
        act = np.nonzero(open_)[0]
        renum = np.full(Q, -1, dtype=np.int64)
        renum[act] = np.arange(act.size)
        keep = open_[e_q]
        a_idx, a_w, a_q = e_idx[keep], e_w[keep], renum[e_q[keep]]
        a_tot = totals[act]
        A = act.size
        m = self.X.shape[1]
        G, R, OK, thr, arcs = self._evaluate(a_idx, a_w, a_q, A, a_tot)
        counted = OK & self.in_average[None, :]
        n_counted = counted.sum(axis=1)
        with np.errstate(invalid="ignore"):
            avg = np.where(counted, G, 0.0).sum(axis=1) / np.maximum(n_counted, 1)
        best_f = np.full(A, -1, dtype=np.int64)
        best_r = np.zeros(A)
        for j in range(m):
            up = OK[:, j] & (G[:, j] >= avg - 1e-3) & (R[:, j] - best_r > SMALL)
            best_f[up] = j
            best_r[up] = R[up, j]
        splits = (n_counted > 0) & (best_f >= 0) & ~(np.abs(best_r) < SMALL)
        # Make the split nodes and route their entries to the children.
        split_q = np.nonzero(splits)[0]
        if split_q.size == 0:
            return [], e_idx[:0], e_w[:0], e_q[:0]
        children: list[Node] = []
        child_start = np.zeros(A, dtype=np.int64)
        n_branch = np.zeros(A, dtype=np.int64)
        kind_q = np.zeros(A, dtype=np.int64)
        feat_q = np.zeros(A, dtype=np.int64)
        par = np.zeros((A, 3))  # threshold | lo, width, period
        period_q = np.ones(A)
        for q in split_q.tolist():
            j = int(best_f[q])
            nd = nodes[int(act[q])]
            kind = self.kinds[j]
            if kind == CONT:
                cand = _Candidate(j, NUM, 0.0, 0.0, threshold=self._actual_value(j, float(thr[q, j])))
            elif kind == CAT:
                cand = _Candidate(j, CATS, 0.0, 0.0)
            else:
                cand = arcs[(q, j)]
            split = self._make_split(cand)
            nd.kind, nd.feature, nd.threshold = split.kind, split.feature, split.threshold
            nd.lo, nd.hi, nd.period = split.lo, split.hi, split.period
            nd.empty = False
            nb = split.dist.shape[0]
            child_start[q], n_branch[q] = len(children), nb
            kind_q[q], feat_q[q] = split.kind, j
            if split.kind == NUM:
                par[q, 0] = split.threshold
            elif split.kind == ARC:
                par[q, 0], par[q, 1] = split.lo, (split.hi - split.lo) % split.period
                period_q[q] = split.period
            nd.children = [Node(LEAF, np.zeros((1, C))) for _ in range(nb)]
            children.extend(nd.children)
        sel = splits[a_q]
        s_idx, s_w, s_q = a_idx[sel], a_w[sel], a_q[sel]
        b = np.full(s_idx.size, -1, dtype=np.int64)
        kq = kind_q[s_q]
        fq = feat_q[s_q]
        for kd in (NUM, CATS, ARC):
            t = kq == kd
            if not t.any():
                continue
            if kd == CATS:
                b[t] = self.codes[s_idx[t], fq[t]]
                continue
            x = self.X[s_idx[t], fq[t]]
            pq = par[s_q[t]]
            if kd == NUM:
                right = ~((x - pq[:, 0] < SMALL) | (x <= pq[:, 0]))
            else:
                right = ~(np.mod(x - pq[:, 0], period_q[s_q[t]]) < pq[:, 1])
            bb = right.astype(np.int64)
            bb[np.isnan(x)] = -1
            b[t] = bb
        n_child = len(children)
        known = b >= 0
        ch = child_start[s_q] + np.where(known, b, 0)
        sy = self.y[s_idx]
        kdist = np.bincount(ch[known] * C + sy[known], weights=s_w[known], minlength=n_child * C)
        kdist = kdist.reshape(n_child, C).astype(float)
        per_bag = kdist.sum(axis=1)
        ktot = np.zeros(A)
        np.add.at(ktot, np.repeat(np.arange(A), n_branch), per_bag)
        child_parent = np.repeat(np.arange(A), n_branch)
        kt_c = ktot[child_parent]
        with np.errstate(invalid="ignore", divide="ignore"):
            probs = np.where(np.abs(kt_c) >= SMALL, per_bag / kt_c, 1.0 / n_branch[child_parent])
        dist: np.ndarray = kdist
        nxt_idx, nxt_w, nxt_c = s_idx[known], s_w[known], ch[known]
        if not known.all():
            mq, mi, mw = s_q[~known], s_idx[~known], s_w[~known]
            mcounts = np.bincount(mq * C + self.y[mi], weights=mw, minlength=A * C).reshape(A, C)
            dist = kdist + probs[:, None] * mcounts[child_parent]
            reps = n_branch[mq]
            ri = np.repeat(mi, reps)
            rw = np.repeat(mw, reps)
            rc = np.repeat(child_start[mq], reps) + (np.arange(reps.sum()) - np.repeat(np.cumsum(reps) - reps, reps))
            rw = rw * probs[rc]
            live = probs[rc] > SMALL
            nxt_idx = np.concatenate([nxt_idx, ri[live]])
            nxt_w = np.concatenate([nxt_w, rw[live]])
            nxt_c = np.concatenate([nxt_c, rc[live]])
        for q in split_q.tolist():
            s = int(child_start[q])
            nodes[int(act[q])].dist = dist[s : s + int(n_branch[q])].copy()
        order = np.argsort(nxt_c, kind="stable")
        nxt_idx, nxt_w, nxt_c = nxt_idx[order], nxt_w[order], nxt_c[order]
        # Children that receive no case are empty leaves now; the rest form the next level.
        has = np.bincount(nxt_c, minlength=n_child) > 0
        for c_i in np.nonzero(~has)[0].tolist():
            ch_node = children[c_i]
            ch_node.empty = True
            ch_node.idx, ch_node.w = e_idx[:0], e_w[:0]
        live_children = np.nonzero(has)[0]
        remap = np.full(n_child, -1, dtype=np.int64)
        remap[live_children] = np.arange(live_children.size)
        return [children[c] for c in live_children.tolist()], nxt_idx, nxt_w, remap[nxt_c]

    def _evaluate(
        self, a_idx: np.ndarray, a_w: np.ndarray, a_q: np.ndarray, A: int, a_tot: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[tuple[int, int], _Candidate]]:
        """Gain, gain ratio, admissibility and cut of every column's best test at every node."""
        m = self.X.shape[1]
        G = np.full((A, m), -np.inf)
        R = np.zeros((A, m))
        OK = np.zeros((A, m), dtype=bool)
        thr = np.zeros((A, m))
        arcs: dict[tuple[int, int], _Candidate] = {}
        if self.cont:
            self._level_continuous(a_idx, a_w, a_q, A, a_tot, G, R, OK, thr)
        if self.cat_eval:
            self._level_categorical(a_idx, a_w, a_q, A, a_tot, G, R, OK)
        if self.tor:
            a_bounds = np.searchsorted(a_q, np.arange(A + 1))
            for q in range(A):
                s, t = a_bounds[q], a_bounds[q + 1]
                ii, ww = a_idx[s:t], a_w[s:t]
                for j in self.tor:
                    c = self._eval_toroidal(j, ii, ww, self.y[ii], float(a_tot[q]))
                    if c is not None:
                        G[q, j], R[q, j], OK[q, j] = c.gain, c.ratio, True
                        arcs[(q, j)] = c
        return G, R, OK, thr, arcs

    def score_root(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(gain, gain ratio, admissible, midpoint cut) of each column's best test on all cases."""
        n = self.X.shape[0]
        G, R, OK, thr, _ = self._evaluate(np.arange(n), np.ones(n), np.zeros(n, dtype=np.int64), 1, np.array([float(n)]))
        return G[0], R[0], OK[0], thr[0]

    def _actual_value(self, j: int, mid: float) -> float:
        """J48 moves a threshold to the largest training value not above it."""
        z = self.sorted_all[j]
        k = int(np.searchsorted(z, mid + SMALL, "left")) - 1
        return float(z[k]) if k >= 0 else mid

    def _split_ratio(self, gain: float, bags: np.ndarray, total: float) -> float:
        known = float(bags.sum())
        if not known > SMALL:
            return 0.0
        ent = _lnf1(total) - sum(_lnf1(float(v)) for v in bags) - _lnf1(total - known)
        ent /= _LN2
        if abs(ent) < SMALL:
            return 0.0
        return gain / (ent / total)

    def _level_continuous(
        self,
        e_idx: np.ndarray,
        e_w: np.ndarray,
        e_q: np.ndarray,
        Q: int,
        totals: np.ndarray,
        G: np.ndarray,
        R: np.ndarray,
        OK: np.ndarray,
        THR: np.ndarray,
    ) -> None:
        """Best threshold of every continuous column at every open node of a level."""
        F = np.asarray(self.cont)
        C = self.C
        f = F.size
        e = e_idx.size
        N1 = self.X.shape[0] + 1
        starts = np.searchsorted(e_q, np.arange(Q))
        ends = np.append(starts[1:], e)
        # Sorting by (node, rank of value) lays every node out as the same block of rows in every column.
        key = e_q[:, None] * N1 + self.ranks[e_idx]
        order = np.argsort(key, axis=0)
        rows_case = e_idx[order]
        V = self.Xc[rows_case, np.arange(f)[None, :]]
        known = ~np.isnan(V)
        Ys = self.y[rows_case]
        unit = bool(np.all(e_w == 1.0))
        Ws = known.astype(float) if unit else np.where(known, e_w[order], 0.0)
        rq = e_q  # block layout: row r belongs to node e_q[r] in every column
        onehot = (Ys[:, :, None] == np.arange(C)) & known[:, :, None]
        if unit:  # whole counts: integer sums are exact and faster
            cum = np.cumsum(onehot, axis=0, dtype=np.int32)
        else:
            cum = np.cumsum(onehot * Ws[:, :, None], axis=0)
        base = np.zeros((Q, f, C), dtype=cum.dtype)
        base[1:] = cum[starts[1:] - 1]
        Tk = cum[ends - 1] - base  # (Q, f, C) known class weights per node and column
        kt = Tk.sum(axis=2).astype(float)  # (Q, f)
        ar = np.arange(f)[None, :]
        rq2 = rq[:, None]
        own = cum[np.arange(e)[:, None], ar, Ys] - base[rq2, ar, Ys]
        own_total = Tk[rq2, ar, Ys]
        cw = np.cumsum(Ws, axis=0)
        base_w = np.zeros((Q, f))
        base_w[1:] = cw[starts[1:] - 1]
        Lt = cw - base_w[rq]
        ktr = kt[rq]
        if unit:
            dlt = self.dxlnx
            ki = known.astype(np.int64)
            ri = own_total - own
            dL = np.where(known, dlt[own], 0.0)
            dR = np.where(known, -dlt[ri + ki], 0.0)
            lt = self.xlnx
            lnLt = lt[Lt.astype(np.int64)]
            lnRt = lt[(ktr - Lt).astype(np.int64)]
            Tk = Tk.astype(float)
        else:
            dL = _lnf(own) - _lnf(own - Ws)
            dR = _lnf(own_total - own) - _lnf(own_total - own + Ws)
            lnLt = _lnf(Lt)
            lnRt = _lnf(ktr - Lt)
        sum_total = _lnf(Tk).sum(axis=2)  # (Q, f)
        cL = np.cumsum(dL, axis=0)
        cR = np.cumsum(dR, axis=0)
        bL = np.zeros((Q, f))
        bR = np.zeros((Q, f))
        bL[1:] = cL[starts[1:] - 1]
        bR[1:] = cR[starts[1:] - 1]
        SL = cL - bL[rq]
        SR = sum_total[rq] + cR - bR[rq]
        Rt = ktr - Lt
        ms = 0.1 * kt / C
        ms = np.where(ms - self.min_leaf < SMALL, self.min_leaf, np.where(ms - 25 > SMALL, 25.0, ms))
        nk = np.add.reduceat(known, starts, axis=0) if e else np.zeros((Q, f))
        enough = ~(2 * ms - nk > SMALL)
        same_next = np.zeros(e, dtype=bool)
        same_next[:-1] = rq[:-1] == rq[1:]
        distinct = np.zeros((e, f), dtype=bool)
        with np.errstate(invalid="ignore"):
            distinct[:-1] = V[:-1] + 1e-5 < V[1:]
        msr = ms[rq]
        valid = distinct & same_next[:, None] & (Lt > msr - SMALL) & (Rt > msr - SMALL) & enough[rq]
        n_index = np.add.reduceat(valid, starts, axis=0)
        new_ent = -(SL - lnLt + SR - lnRt) / _LN2
        old_ent = (_lnf(kt) - sum_total) / _LN2
        tot_r = totals[rq][:, None]
        num = (ktr / tot_r) * (old_ent[rq] - new_ent)
        with np.errstate(invalid="ignore", divide="ignore"):
            gain = np.where(np.abs(num) < SMALL, 0.0, num / ktr)
        g = np.where(valid, gain, -1.0)
        segmax = np.maximum.reduceat(g, starts, axis=0)
        has = segmax > SMALL
        if not has.any():
            return
        rowi = np.arange(e)[:, None]
        cand = g >= segmax[rq] - SMALL
        first = np.minimum.reduceat(np.where(cand, rowi, e), starts, axis=0)  # (Q, f)
        # The first near-maximal row is where J48's sequential scan ends unless an
        # earlier row lies within 1e-6 below it; check that with a per-node running max.
        off = 100.0
        pm = np.maximum.accumulate(g + rq[:, None] * off, axis=0)
        qq, ff = np.nonzero(has)
        fi = first[qq, ff]
        gf = g[fi, ff]
        at_start = fi == starts[qq]
        before = pm[np.maximum(fi - 1, 0), ff] - qq * off
        unsafe = ~at_start & ~(before + SMALL < gf)
        for k in np.nonzero(unsafe)[0].tolist():
            q, c = int(qq[k]), int(ff[k])
            fi[k] = starts[q] + _first_record(g[starts[q] : ends[q], c])
        gf = g[fi, ff]
        tq = totals[qq]
        gc = gf - np.log2(np.maximum(n_index[qq, ff], 1)) / tq
        good = ~(gc < SMALL)
        qq, ff, fi, gc, tq = qq[good], ff[good], fi[good], gc[good], tq[good]
        lo_v, hi_v = V[fi, ff], V[fi + 1, ff]
        mid = (lo_v + hi_v) / 2
        mid = np.where(mid == hi_v, lo_v, mid)
        L, Rr = Lt[fi, ff], Rt[fi, ff]
        kk = L + Rr
        ent = (_lnf(tq) - _lnf(L) - _lnf(Rr) - _lnf(tq - kk)) / _LN2
        with np.errstate(invalid="ignore", divide="ignore"):
            ratio = np.where((kk > SMALL) & ~(np.abs(ent) < SMALL), gc / (ent / tq), 0.0)
        cols = F[ff]
        G[qq, cols] = gc
        R[qq, cols] = ratio
        OK[qq, cols] = True
        THR[qq, cols] = mid

    def _level_categorical(
        self,
        e_idx: np.ndarray,
        e_w: np.ndarray,
        e_q: np.ndarray,
        Q: int,
        totals: np.ndarray,
        G: np.ndarray,
        R: np.ndarray,
        OK: np.ndarray,
    ) -> None:
        """Gain and gain ratio of every categorical column at every open node of a level."""
        F = np.asarray(self.cat_eval)
        C = self.C
        K = self.cat_k
        offs = self.cat_off  # start of each column's values among all categorical values
        Kt = int(K.sum())
        codes = self.codes[e_idx][:, F]  # (e, fc)
        known = codes >= 0
        ey = self.y[e_idx]
        flat = ((e_q[:, None] * Kt + offs[None, :] + codes) * C + ey[:, None])[known]
        wts = np.broadcast_to(e_w[:, None], codes.shape)[known]
        counts = np.bincount(flat, weights=wts, minlength=Q * Kt * C).reshape(Q, Kt, C)
        per_bag = counts.sum(axis=2)  # (Q, Kt)
        kt = np.add.reduceat(per_bag, offs, axis=1)  # (Q, fc)
        n_ok = np.add.reduceat((per_bag - self.min_leaf > -SMALL).astype(np.int64), offs, axis=1)
        ok = n_ok > 1
        cls_tot = np.add.reduceat(counts, offs, axis=1)  # (Q, fc, C)
        old_ent = (_lnf(kt) - _lnf(cls_tot).sum(axis=2)) / _LN2
        inner = _lnf(counts).sum(axis=2) - _lnf(per_bag)
        new_ent = -np.add.reduceat(inner, offs, axis=1) / _LN2
        tq = totals[:, None]
        num = (kt / tq) * (old_ent - new_ent)
        with np.errstate(invalid="ignore", divide="ignore"):
            gain = np.where(np.abs(num) < SMALL, 0.0, num / kt)
            split_ent = (_lnf(tq) - np.add.reduceat(_lnf(per_bag), offs, axis=1) - _lnf(tq - kt)) / _LN2
            ratio = np.where((kt > SMALL) & ~(np.abs(split_ent) < SMALL), gain / (split_ent / tq), 0.0)
        G[:, F] = np.where(ok, gain, G[:, F])
        R[:, F] = np.where(ok, ratio, R[:, F])
        OK[:, F] = ok

    def _make_split(self, cand: _Candidate) -> Node:
        j = cand.feature
        if cand.kind == NUM:
            return Node(NUM, np.zeros((2, self.C)), feature=j, threshold=cand.threshold)
        if cand.kind == CATS:
            return Node(CATS, np.zeros((self.n_values[j], self.C)), feature=j)
        period = self.periods[j]
        z = self.sorted_all[j]
        # Each bound is the first training value after its cut, so that
        # [lo, hi) holds exactly the cases between the two cuts.
        lo_, hi_ = (float(z[np.searchsorted(z, mid, "right") % z.size]) for mid in cand.mids)
        width = (hi_ - lo_) % period
        if width > period - width:  # branch 0 is the shorter arc
            lo_, hi_ = hi_, lo_
        return Node(ARC, np.zeros((2, self.C)), feature=j, lo=lo_, hi=hi_, period=period)

    def _branch_of(self, node: Node, idx: np.ndarray) -> np.ndarray:
        """Branch of each case at ``node``, -1 where the tested value is missing."""
        j = node.feature
        if node.kind == CATS:
            return self.codes[idx, j]
        x = self.X[idx, j]
        miss = np.isnan(x)
        if node.kind == NUM:
            right = ~((x - node.threshold < SMALL) | (x <= node.threshold))
        else:
            right = ~(np.mod(x - node.lo, node.period) < np.mod(node.hi - node.lo, node.period))
        b = right.astype(np.int64)
        b[miss] = -1
        return b

    def _route(
        self, node: Node, idx: np.ndarray, w: np.ndarray
    ) -> tuple[list[tuple[np.ndarray, np.ndarray]], np.ndarray]:
        """Cases of each branch (unknowns in every branch, weighted) and the branch distribution."""
        nb = node.dist.shape[0]
        b = self._branch_of(node, idx)
        known = b >= 0
        yk = self.y[idx[known]]
        dist = np.bincount(b[known] * self.C + yk, weights=w[known], minlength=nb * self.C)
        dist = dist.reshape(nb, self.C).astype(float)
        per_bag = dist.sum(axis=1)
        ktotal = float(per_bag.sum())
        probs = per_bag / ktotal if abs(ktotal) >= SMALL else np.full(nb, 1.0 / nb)
        miss = ~known
        any_missing = bool(miss.any())
        if any_missing:
            mcounts = np.bincount(self.y[idx[miss]], weights=w[miss], minlength=self.C)
            dist = dist + probs[:, None] * mcounts[None, :]
        parts = []
        for k in range(nb):
            sel = b == k
            if any_missing and probs[k] > SMALL:
                parts.append(
                    (np.concatenate([idx[sel], idx[miss]]), np.concatenate([w[sel], w[miss] * probs[k]]))
                )
            else:
                parts.append((idx[sel], w[sel]))
        return parts, dist

    # -------------------------------------------------------------- selection
    def _eval_toroidal(self, j: int, idx: np.ndarray, w: np.ndarray, yn: np.ndarray, total: float) -> _Candidate | None:
        x = self.X[idx, j]
        k_mask = ~np.isnan(x)
        nk = int(k_mask.sum())
        if nk < 2:
            return None
        order = np.argsort(x[k_mask], kind="stable")
        v = x[k_mask][order]
        ww = w[k_mask][order]
        yy = yn[k_mask][order]
        C = self.C
        P = self.periods[j]
        # Groups of values closer than 1e-5 (J48's "distinct value" tolerance).
        starts = np.concatenate([[True], v[:-1] + 1e-5 < v[1:]])
        gid = np.cumsum(starts) - 1
        k = int(gid[-1]) + 1
        wrap_ok = v[0] + P > v[-1] + 1e-5
        if k < 2 or (k == 2 and not wrap_ok):
            return None
        G = np.bincount(gid * C + yy, weights=ww, minlength=k * C).reshape(k, C)
        kt_vec = G.sum(axis=0)
        kt = float(kt_vec.sum())
        ms = 0.1 * kt / C
        ms = self.min_leaf if ms - self.min_leaf < SMALL else (25.0 if ms - 25 > SMALL else ms)
        if 2 * ms - nk > SMALL:
            return None
        cum = np.cumsum(G, axis=0)  # class weights of groups 0..g, i.e. before gap g's cut
        S = cum.sum(axis=1)
        n_gaps = k if wrap_ok else k - 1  # gap g lies after group g; gap k-1 is the wrap-around
        Sg = S[:n_gaps]
        lo_b = np.searchsorted(Sg, Sg + ms - SMALL, "right")
        hi_b = np.searchsorted(Sg, Sg + kt - ms + SMALL, "left")
        lo_b = np.maximum(lo_b, np.arange(n_gaps) + 1)
        n_index = int(np.maximum(hi_b - lo_b, 0).sum())
        if n_index == 0:
            return None
        # Class boundaries: a gap between two groups that are both pure in the same class is not one.
        nz = G > 0
        pure = nz.sum(axis=1) == 1
        cls = np.argmax(nz, axis=1)
        nxt = (np.arange(n_gaps) + 1) % k
        gaps = np.arange(n_gaps)
        boundary = ~(pure[gaps] & pure[nxt] & (cls[gaps] == cls[nxt]))
        bg = np.nonzero(boundary)[0]
        if bg.size < 2:
            return None
        Cb = cum[bg]
        Sb = S[bg]
        old_ent = (_lnf1(kt) - float(_lnf(kt_vec).sum())) / _LN2
        known_frac = kt / total

        def pair_gain(ii: np.ndarray, jj: np.ndarray) -> np.ndarray:
            """Gain of the arcs between boundary cuts ii < jj; -inf where a side is too small."""
            A = Sb[jj] - Sb[ii]
            ok = (ms - SMALL < A) & (kt - A > ms - SMALL)
            gain = np.full(ii.size, -np.inf)
            sel = np.nonzero(ok)[0]
            step = max(1, 400_000 // max(C, 1))
            for s in range(0, sel.size, step):
                part = sel[s : s + step]
                Ain = Cb[jj[part]] - Cb[ii[part]]
                Aout = kt_vec[None, :] - Ain
                at, ot = A[part], kt - A[part]
                new_ent = -(_lnf(Ain).sum(axis=1) - _lnf(at) + _lnf(Aout).sum(axis=1) - _lnf(ot)) / _LN2
                num = known_frac * (old_ent - new_ent)
                gain[part] = np.where(np.abs(num) < SMALL, 0.0, num / kt)
            return gain

        B = bg.size
        if B <= ARC_EXACT_CUTS:
            ii, jj = np.triu_indices(B, 1)
            gain = pair_gain(ii, jj)
            p = _first_record(gain)
            if p < 0:
                return None
            bi, bj, best = int(ii[p]), int(jj[p]), float(gain[p])
        else:
            # Too many boundaries for every pair: the best pair on a grid of
            # cuts, then each cut moved to its best place with the other held.
            grid = np.unique(np.linspace(0, B - 1, ARC_GRID).round().astype(np.int64))
            gi_, gj_ = np.triu_indices(grid.size, 1)
            gain = pair_gain(grid[gi_], grid[gj_])
            p = _first_record(gain)
            if p < 0:
                return None
            bi, bj, best = int(grid[gi_[p]]), int(grid[gj_[p]]), float(gain[p])
            everyone = np.arange(B)
            for _ in range(20):
                moved = False
                for side in (0, 1):
                    fixed = bj if side == 0 else bi
                    other = everyone[everyone != fixed]
                    lo_, hi_ = np.minimum(other, fixed), np.maximum(other, fixed)
                    g2 = pair_gain(lo_, hi_)
                    k = _first_record(g2)
                    if k >= 0 and float(g2[k]) > best + SMALL:
                        bi, bj, best, moved = int(lo_[k]), int(hi_[k]), float(g2[k]), True
                if not moved:
                    break
        g = best - math.log2(n_index) / total
        if g < SMALL:
            return None
        A_best = float(Sb[bj] - Sb[bi])
        ii, jj, p = np.array([bi]), np.array([bj]), 0
        A = np.array([A_best])
        gi, gj = int(bg[ii[p]]), int(bg[jj[p]])
        ends = np.nonzero(np.concatenate([starts[1:], [True]]))[0]  # last element of each group
        firsts = np.nonzero(starts)[0]

        def mid(gap: int) -> float:
            a = float(v[ends[gap]])
            b = float(v[firsts[(gap + 1) % k]]) + (P if gap == k - 1 else 0.0)
            m_ = (a + b) / 2
            return m_ - P if m_ >= P / 2 else m_

        bags = np.array([float(A[p]), kt - float(A[p])])
        ratio = self._split_ratio(g, bags, total)
        return _Candidate(j, ARC, g, ratio, cuts=(gi, gj), mids=(mid(gi), mid(gj)))

    # ---------------------------------------------------- collapsing, pruning
    def _leaf_from(self, node: Node) -> None:
        node.dist = node.class_counts()[None, :]
        node.kind = LEAF
        node.children = []
        node.empty = False

    def _collapse(self, node: Node) -> None:
        """Turn into leaves the subtrees that make no fewer training errors than a leaf would."""
        # A node is judged before anything below it changes, so the subtree
        # errors of the grown tree serve every node.
        errs: dict[int, float] = {}

        def training_errors(nd: Node) -> float:
            e = _num_incorrect(nd.dist[0]) if nd.kind == LEAF else sum(training_errors(c) for c in nd.children)
            errs[id(nd)] = e
            return e

        training_errors(node)
        stack = [node]
        while stack:
            nd = stack.pop()
            if nd.kind == LEAF:
                continue
            if errs[id(nd)] >= _num_incorrect(nd.class_counts()) - 1e-3:
                self._leaf_from(nd)
            else:
                stack.extend(reversed(nd.children))

    def _errors_for(self, counts: np.ndarray) -> float:
        total = float(counts.sum())
        if abs(total) < SMALL:
            return 0.0
        e = _num_incorrect(counts)
        return e + add_errs(total, e, self.cf)

    def _errors_for_branch(self, node: Node, idx: np.ndarray, w: np.ndarray) -> float:
        """Estimated errors of the subtree at ``node`` if the cases ``idx`` (weights ``w``) went through it."""
        if idx.size == 0:
            return 0.0
        if node.kind == LEAF:
            return self._errors_for(self._counts(idx, w))
        b = self._branch_of(node, idx)
        if bool(np.all(b >= 0)):
            return sum(
                self._errors_for_branch(c, idx[sel], w[sel])
                for c, sel in ((c, b == k) for k, c in enumerate(node.children))
            )
        parts, _ = self._route(node, idx, w)
        return sum(self._errors_for_branch(c, i, ww) for c, (i, ww) in zip(node.children, parts, strict=True))

    def _new_distribution(self, node: Node, idx: np.ndarray, w: np.ndarray) -> None:
        node.idx, node.w = idx, w
        if node.kind == LEAF:
            node.dist = self._counts(idx, w)[None, :]
            if abs(float(w.sum())) >= SMALL:
                node.empty = False
            return
        parts, node.dist = self._route(node, idx, w)
        for c, (i, ww) in zip(node.children, parts, strict=True):
            self._new_distribution(c, i, ww)

    def _prune(self, node: Node) -> float:
        """Error-based pruning with subtree raising; returns the subtree's estimated errors."""
        if node.kind == LEAF:
            return self._errors_for(node.dist[0])
        err_tree = 0.0
        for c in node.children:
            err_tree += self._prune(c)
        per_bag = node.dist.sum(axis=1)
        largest, top = -1, 0.0
        for i, v in enumerate(per_bag.tolist()):
            if v - top > -SMALL:
                largest, top = i, v
        assert node.idx is not None and node.w is not None
        if self.subtree_raising:
            err_branch = self._errors_for_branch(node.children[largest], node.idx, node.w)
        else:
            err_branch = math.inf
        err_leaf = self._errors_for(node.class_counts())
        if err_leaf - (err_tree + 0.1) < SMALL and err_leaf - (err_branch + 0.1) < SMALL:
            self._leaf_from(node)
            return err_leaf
        if err_branch - (err_tree + 0.1) < SMALL:
            big = node.children[largest]
            node.kind, node.feature, node.threshold = big.kind, big.feature, big.threshold
            node.lo, node.hi, node.period = big.lo, big.hi, big.period
            node.children, node.dist, node.empty = big.children, big.dist, False
            self._new_distribution(node, node.idx, node.w)
            return self._prune(node)
        return err_tree

    def _drop_data(self, node: Node) -> None:
        node.idx = node.w = None
        for c in node.children:
            self._drop_data(c)


# ------------------------------------------------------------------ predicting
@dataclass(slots=True)
class Compiled:
    """A tree as flat arrays, children of a node stored contiguously (breadth first)."""

    kind: np.ndarray
    feature: np.ndarray
    threshold: np.ndarray
    lo: np.ndarray
    width: np.ndarray
    period: np.ndarray
    first_child: np.ndarray
    n_children: np.ndarray
    frac: np.ndarray  # share of the parent's cases in this branch (for unknown values)
    proba: np.ndarray  # (n_nodes, n_classes), meaningful at leaves
    depth: int
    n_leaves: int

    def predict_proba(self, X: np.ndarray, cat_index: dict[int, np.ndarray]) -> np.ndarray:
        """Class probabilities for each row of ``X`` (toroidal columns reduced).

        ``cat_index[j]`` holds each row's branch index for categorical column
        ``j`` (-1 for missing or unseen). Rows move down the tree level by
        level; a row whose tested value is unknown continues down every branch
        with the branch's share of the training cases as its weight.
        """
        k = X.shape[0]
        C = self.proba.shape[1]
        out = np.zeros((k, C))
        rows = np.arange(k)
        nodes = np.zeros(k, dtype=np.int64)
        wts = np.ones(k)
        while rows.size:
            kind = self.kind[nodes]
            at_leaf = kind == LEAF
            if at_leaf.any():
                r, nd, ww = rows[at_leaf], nodes[at_leaf], wts[at_leaf]
                contrib = self.proba[nd] * ww[:, None]
                if r.size == np.unique(r).size:
                    out[r] += contrib
                else:
                    np.add.at(out, r, contrib)
                keep = ~at_leaf
                rows, nodes, wts, kind = rows[keep], nodes[keep], wts[keep], kind[keep]
                if not rows.size:
                    break
            b = np.full(rows.size, -1, dtype=np.int64)
            feat = self.feature[nodes]
            for kd in (NUM, CATS, ARC):
                s = kind == kd
                if not s.any():
                    continue
                rr, ff, nn = rows[s], feat[s], nodes[s]
                if kd == CATS:
                    bb = np.full(rr.size, -1, dtype=np.int64)
                    for j in np.unique(ff).tolist():
                        t = ff == j
                        bb[t] = cat_index[j][rr[t]]
                    b[s] = bb
                    continue
                x = X[rr, ff]
                if kd == NUM:
                    thr = self.threshold[nn]
                    right = ~((x - thr < SMALL) | (x <= thr))
                else:
                    right = ~(np.mod(x - self.lo[nn], self.period[nn]) < self.width[nn])
                bb = right.astype(np.int64)
                bb[np.isnan(x)] = -1
                b[s] = bb
            known = b >= 0
            new_nodes = self.first_child[nodes[known]] + b[known]
            new_rows, new_w = rows[known], wts[known]
            if not known.all():
                mr, mn, mw = rows[~known], nodes[~known], wts[~known]
                reps = self.n_children[mn]
                er = np.repeat(mr, reps)
                ew = np.repeat(mw, reps)
                starts = np.repeat(self.first_child[mn], reps)
                offs = np.arange(reps.sum()) - np.repeat(np.cumsum(reps) - reps, reps)
                en = starts + offs
                ew = ew * self.frac[en]
                live = ew > 0
                new_rows = np.concatenate([new_rows, er[live]])
                new_nodes = np.concatenate([new_nodes, en[live]])
                new_w = np.concatenate([new_w, ew[live]])
            rows, nodes, wts = new_rows, new_nodes, new_w
        return out


def compile_tree(root: Node, n_classes: int) -> Compiled:
    """Flatten a tree for vectorised prediction."""
    order: list[Node] = [root]
    parents: list[int] = [-1]
    first = [0]
    depth_of = [0]
    i = 0
    while i < len(order):
        nd = order[i]
        first[i] = len(order)
        for c in nd.children:
            order.append(c)
            parents.append(i)
            first.append(0)
            depth_of.append(depth_of[i] + 1)
        i += 1
    n = len(order)
    kind = np.array([nd.kind for nd in order], dtype=np.int64)
    feature = np.array([max(nd.feature, 0) for nd in order], dtype=np.int64)
    threshold = np.array([nd.threshold for nd in order])
    lo = np.array([nd.lo for nd in order])
    period = np.array([nd.period if nd.kind == ARC else 1.0 for nd in order])
    width = np.array([((nd.hi - nd.lo) % nd.period) if nd.kind == ARC else 0.0 for nd in order])
    n_children = np.array([len(nd.children) for nd in order], dtype=np.int64)
    first_child = np.array(first, dtype=np.int64)
    frac = np.zeros(n)
    proba = np.zeros((n, n_classes))
    for p, nd in enumerate(order):
        if nd.kind != LEAF:
            per_bag = nd.dist.sum(axis=1)
            tot = float(per_bag.sum())
            for k, _c in enumerate(nd.children):
                frac[first[p] + k] = per_bag[k] / tot if tot > 0 else 0.0
    for p, nd in enumerate(order):
        if nd.kind == LEAF:
            proba[p] = leaf_proba(nd, order[parents[p]] if parents[p] >= 0 else None)
    return Compiled(
        kind, feature, threshold, lo, width, period, first_child, n_children, frac, proba,
        depth=int(max(depth_of)), n_leaves=int((kind == LEAF).sum()),
    )


def leaf_proba(leaf: Node, parent: Node | None) -> np.ndarray:
    """A leaf's class probabilities; a leaf without cases answers as its parent would."""
    counts = leaf.dist[0]
    total = float(counts.sum())
    if abs(total) >= SMALL:
        return counts / total
    if parent is not None:
        pc = parent.class_counts()
        pt = float(pc.sum())
        if pt > 0:
            return pc / pt
    return np.zeros_like(counts)


def node_to_dict(node: Node) -> dict[str, Any]:
    """A node as plain JSON data (children referenced by the caller)."""
    d: dict[str, Any] = {"kind": ["leaf", "numeric", "categorical", "arc"][node.kind]}
    if node.kind != LEAF:
        d["feature"] = node.feature
    if node.kind == NUM:
        d["threshold"] = node.threshold
    if node.kind == ARC:
        d["lo"], d["hi"], d["period"] = node.lo, node.hi, node.period
    d["counts"] = node.dist.tolist()
    if node.kind == LEAF and node.empty:
        d["empty"] = True
    return d

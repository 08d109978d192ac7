"""Unlearning: which training examples made a classifier decide wrongly, and are they mistakes?

A demonstrator's correction says: at features ``x`` the state should have gone
to ``wanted``, but its learned function chose ``predicted``. Two pure
functions answer what to do about it, on one state's examples ``X``, ``y``
(the same arrays the classifier was fitted on):

:func:`blame` — the examples responsible for the decision, ranked, each with
why. The method depends on the classifier:

``"c45-leaf"`` (:class:`~hitab.learn.classifiers.C45Classifier`)
    The features ``x`` go down the tree exactly as prediction sends them
    (an unknown value continues down every branch, weighted by the branch's
    share of the training cases). The training examples are routed the same
    way, with the same fractional weights for their own missing values, so
    each one's weight at each leaf is known. An example's share of the
    decision is ``sum over leaves L of w_x(L) * w_i(L) / n(L)``: the part
    of the leaf's class distribution it supplies, weighted by how much of
    the query reached that leaf. A leaf without cases answers as its parent
    does, so its parent's cases are the ones responsible.
``"knn-neighbours"`` (:class:`~hitab.learn.classifiers.KNNClassifier`)
    The neighbours that voted (found by the fitted model itself, in its own
    scaled feature space); each carries its share of the vote (``1/k``, or
    its inverse-distance share with ``weights="distance"``).
``"refit-flip"`` (every other classifier: SVM, CART, forests, plug-ins)
    Model-agnostic, by refitting on the small per-state data sets of
    demonstration: the nearest examples that disagree with the correction
    (up to ``candidates`` of them) are each left out in turn and the model
    refitted; an example's weight is how much leaving it out lowers the
    probability of the wrong state at ``x``. Then the most influential are
    left out together, one more at a time, until the decision flips: those
    are the ones marked as the flip set.
``"constant"`` (a classifier that saw one class answers it everywhere)
    Every example is of that class; the nearest ones are ranked first.

Distances (reported with every suspect, and used to rank ties) are Euclidean
in a standardised encoding of the features: continuous columns scaled to unit
spread, an angle as its sine and cosine, a category one-hot.

:func:`judge` — noise or under-sampling. Each suspect that disagrees with the
correction is a mistake (noise) only if all of these hold, and the reasons are
recorded either way:

1. *near*: the correction lies among the suspect's ``k`` nearest neighbours (no more
   than a third of the rows, at least 3)
   (the suspect sits where the correction says another state is right; when
   the correction is farther away, the region between them was simply never
   demonstrated: under-sampling, and only the correction is added);
2. *outvoted*: among those neighbours (other examples and the corrections,
   a correction counting ``trust`` times), at most ``backing`` (a third) of the
   weight shares the suspect's label and most of it says what the correction
   says (taking it out leaves the rest better explained: little nearby backs
   it, and its surroundings agree with the demonstrator);
3. *not the only evidence*: it is not the only example of its label (the one
   witness of a rare transition), unless at least ``lone_evidence``
   corrections among its neighbours contradict it;
4. *refit*: when a classifier factory is given, refitting without the
   suspects found to be noise (and with the correction) explains the remaining
   examples at least as well as refitting with them; otherwise none is removed.

Corrections (rows marked ``trusted``) are never suspects: the demonstrator's
word at testing time is the evidence, not what is judged.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from enum import Enum
from typing import TYPE_CHECKING, Any

import numpy as np

from hitab.learn._c45tree import ARC, LEAF, NUM, SMALL, Node
from hitab.learn._encode import Encoder

if TYPE_CHECKING:
    from hitab.learn.classifiers import TransitionClassifier

__all__ = ["Blame", "Decision", "Finding", "Suspect", "Verdict", "blame", "distances", "judge", "unlearn"]


class Verdict(str, Enum):
    """What a correction says about the examples behind the wrong decision."""

    NOISE = "noise"
    """Some examples are mistakes: take them out (and add the correction)."""
    UNDER_SAMPLED = "under-sampled"
    """The region was never demonstrated well: only the correction is added."""
    AGREES = "agrees"
    """The examples already lead where the correction says: nothing to blame."""


@dataclass(frozen=True)
class Suspect:
    """One training example responsible for a decision."""

    index: int
    """Row of ``X`` (the caller maps it back to an example)."""
    label: int
    weight: float
    """Its share of the decision (``refit-flip``: the drop in the wrong state's probability without it)."""
    distance: float
    """From the corrected features, in the standardised encoding."""
    why: str

    def to_json(self) -> dict[str, Any]:
        return {"index": self.index, "label": self.label, "weight": round(self.weight, 6),
                "distance": round(self.distance, 6), "why": self.why}


@dataclass(frozen=True)
class Blame:
    """The examples responsible for one decision, ranked, and how they were found."""

    method: str
    predicted: int
    wanted: int
    suspects: tuple[Suspect, ...]
    """Responsible examples whose label is not the wanted one, most responsible first."""
    supporters: tuple[int, ...] = ()
    """Responsible examples that already say ``wanted`` (outvoted at this decision)."""
    region: str = ""
    """Where the decision was made: the leaf's tests, the neighbourhood's size..."""
    flip: tuple[int, ...] = ()
    """``refit-flip`` only: the fewest suspects whose removal together flips the decision."""

    def to_json(self) -> dict[str, Any]:
        return {"method": self.method, "predicted": self.predicted, "wanted": self.wanted,
                "region": self.region, "suspects": [s.to_json() for s in self.suspects],
                "supporters": list(self.supporters), "flip": list(self.flip)}


@dataclass(frozen=True)
class Finding:
    """The verdict on one suspect, with its reasons."""

    index: int
    noise: bool
    reasons: tuple[str, ...]

    def to_json(self) -> dict[str, Any]:
        return {"index": self.index, "noise": self.noise, "reasons": list(self.reasons)}


@dataclass(frozen=True)
class Decision:
    """Noise or under-sampling: which rows to take out, and why."""

    verdict: Verdict
    remove: tuple[int, ...]
    findings: tuple[Finding, ...] = ()
    reasons: tuple[str, ...] = ()
    blame: Blame | None = field(default=None, compare=False)

    def to_json(self) -> dict[str, Any]:
        return {"verdict": self.verdict.value, "remove": list(self.remove),
                "reasons": list(self.reasons), "findings": [f.to_json() for f in self.findings]}


# ---------------------------------------------------------------------- encoding
def _encoder(X: np.ndarray, kinds: Sequence[str], periods: Sequence[float | None]) -> Encoder:
    return Encoder(kinds, periods, scale=True).fit(X)


def distances(X: np.ndarray, x: np.ndarray, *, kinds: Sequence[str], periods: Sequence[float | None]) -> np.ndarray:
    """Distance of each row of ``X`` from ``x`` in the standardised encoding (fitted on both)."""
    X = np.asarray(X, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64).reshape(1, -1)
    enc = _encoder(np.vstack([X, x]), kinds, periods)
    E = enc.transform(X)
    return np.sqrt(((E - enc.transform(x)) ** 2).sum(axis=1))


def _names(n: int, names: Sequence[str] | None, prefix: str) -> list[str]:
    return [str(s) for s in names] if names is not None and len(names) >= n else [f"{prefix}{i}" for i in range(n)]


def _cname(label: int, class_names: Sequence[str] | None) -> str:
    if class_names is not None and 0 <= label < len(class_names):
        return str(class_names[label])
    return str(label)


# ---------------------------------------------------------------------- C4.5
def _nodes(root: Node) -> tuple[list[Node], list[int], list[int]]:
    """The tree's nodes breadth first (as the compiled tree orders them), each one's parent and branch."""
    order, parent, branch = [root], [-1], [-1]
    i = 0
    while i < len(order):
        for b, c in enumerate(order[i].children):
            order.append(c)
            parent.append(i)
            branch.append(b)
        i += 1
    return order, parent, branch


def _route(est: Any, X: np.ndarray, order: list[Node]) -> np.ndarray:
    """(rows, nodes) weight with which each row reaches each node, as C45 prediction routes it."""
    from hitab.learn.c45 import _reduce

    X = np.array(X, dtype=np.float64, copy=True)
    for j, k in enumerate(est.feature_kinds_):
        if k == "toroidal":
            X[:, j] = _reduce(X[:, j], est.periods_[j])
    W = np.zeros((X.shape[0], len(order)))
    W[:, 0] = 1.0
    first = 1
    starts: list[int] = []
    for nd in order:
        starts.append(first)
        first += len(nd.children)
    for q, nd in enumerate(order):
        if nd.kind == LEAF:
            continue
        w = W[:, q]
        col = X[:, nd.feature]
        if nd.kind == NUM:
            b = np.where(col - nd.threshold < SMALL, 0, 1)
        elif nd.kind == ARC:
            width = (nd.hi - nd.lo) % nd.period
            b = np.where((col - nd.lo) % nd.period < width, 0, 1)
        else:
            cats = est.categories_[nd.feature]
            b = np.full(col.shape, -1)
            for t, v in enumerate(cats):
                b[col == v] = t
        b = np.where(np.isnan(col), -1, b)
        per_bag = nd.dist.sum(axis=1)
        tot = float(per_bag.sum())
        for t in range(len(nd.children)):
            share = per_bag[t] / tot if tot > 0 else 0.0
            W[:, starts[q] + t] = w * ((b == t) + (b == -1) * share)
    return W


def _test_text(est: Any, nd: Node, b: int, fnames: Sequence[str]) -> str:
    from hitab.learn.c45 import weka_number

    name = fnames[nd.feature]
    if nd.kind == NUM:
        return f"{name} {'<=' if b == 0 else '>'} {weka_number(nd.threshold)}"
    if nd.kind == ARC:
        return f"{name} {'in' if b == 0 else 'not in'} [{weka_number(nd.lo)}, {weka_number(nd.hi)})"
    cats = est.categories_[nd.feature]
    if est.feature_kinds_[nd.feature] == "boolean":
        return f"{name} = {'true' if cats[b] else 'false'}"
    return f"{name} = {int(cats[b])}"


def _path(est: Any, q: int, order: list[Node], parent: list[int], branch: list[int], fnames: Sequence[str]) -> str:
    tests = []
    while parent[q] >= 0:
        tests.append(_test_text(est, order[parent[q]], branch[q], fnames))
        q = parent[q]
    return " and ".join(reversed(tests)) or "the root (a tree of one leaf)"


def _blame_c45(clf: Any, X: np.ndarray, y: np.ndarray, x: np.ndarray, wanted: int, predicted: int,
               dist: np.ndarray, fnames: Sequence[str], cnames: Sequence[str] | None) -> Blame:
    est = clf.estimator_
    order, parent, branch = _nodes(est.tree_)
    wq = _route(est, x.reshape(1, -1), order)[0]
    W = _route(est, X, order)
    share = np.zeros(X.shape[0])
    where: list[str] = []
    for q, nd in enumerate(order):
        if nd.kind != LEAF or wq[q] <= 0:
            continue
        home = q
        n = float(nd.dist.sum())
        if n < SMALL and parent[q] >= 0:  # an empty leaf answers as its parent
            home = parent[q]
            n = float(W[:, home].sum())
        if n < SMALL:
            continue
        share += wq[q] * W[:, home] / n
        txt = _path(est, home, order, parent, branch, fnames)
        where.append(txt if wq[q] > 1 - 1e-9 else f"{txt} (weight {wq[q]:.2f})")
    region = "; ".join(where)
    suspects, supporters = [], []
    for i in np.flatnonzero(share > 1e-12):
        lab = int(y[i])
        if lab == wanted:
            supporters.append(int(i))
            continue
        why = (f"in the leaf {region or 'reached'}, it says {_cname(lab, cnames)} and supplies "
               f"{share[i]:.0%} of the decision for {_cname(predicted, cnames)}")
        suspects.append(Suspect(int(i), lab, float(share[i]), float(dist[i]), why))
    suspects.sort(key=lambda s: (-s.weight, s.distance, s.index))
    return Blame("c45-leaf", predicted, wanted, tuple(suspects), tuple(supporters), region)


# ---------------------------------------------------------------------- k-NN
def _blame_knn(clf: Any, X: np.ndarray, y: np.ndarray, x: np.ndarray, wanted: int, predicted: int,
               dist: np.ndarray, cnames: Sequence[str] | None) -> Blame:
    knn = clf.estimator_
    xe = clf.encoder_.transform(x.reshape(1, -1))
    d, idx = knn.kneighbors(xe, n_neighbors=knn.n_neighbors)
    d, idx = d[0], idx[0]
    if knn.weights == "distance":
        inv = np.where(d > 0, 1.0 / np.maximum(d, 1e-300), np.inf)
        w = np.where(np.isinf(inv).any(), np.isinf(inv).astype(float), inv)
        w = w / w.sum()
    else:
        w = np.full(idx.size, 1.0 / idx.size)
    suspects, supporters = [], []
    for rank, (i, wi, di) in enumerate(zip(idx.tolist(), w.tolist(), d.tolist(), strict=True), start=1):
        lab = int(y[i])
        if lab == wanted:
            supporters.append(int(i))
            continue
        why = (f"neighbour {rank} of {idx.size} (distance {di:.3g} in the model's scaled features) "
               f"votes {_cname(lab, cnames)} with {wi:.0%} of the vote")
        suspects.append(Suspect(int(i), lab, float(wi), float(dist[i]), why))
    suspects.sort(key=lambda s: (-s.weight, s.distance, s.index))
    return Blame("knn-neighbours", predicted, wanted, tuple(suspects), tuple(supporters),
                 f"the {idx.size} nearest neighbours")


# ---------------------------------------------------------------------- any classifier
def _proba_of(clf: Any, x: np.ndarray, label: int) -> float:
    cls = np.asarray(clf.classes_)
    hit = np.flatnonzero(cls == label)
    if hit.size == 0:
        return 0.0
    return float(clf.predict_proba(x.reshape(1, -1))[0, hit[0]])


def _blame_refit(clf: Any, X: np.ndarray, y: np.ndarray, x: np.ndarray, wanted: int, predicted: int,
                 dist: np.ndarray, make: Callable[[], TransitionClassifier], kinds: Sequence[str],
                 periods: Sequence[float | None], seed: int, candidates: int,
                 cnames: Sequence[str] | None, protect: np.ndarray) -> Blame:
    against = np.flatnonzero((y != wanted) & ~protect)
    cand = against[np.argsort(dist[against], kind="stable")][:candidates]
    base = _proba_of(clf, x, predicted)

    def fit_without(drop: Sequence[int]) -> Any:
        keep = np.ones(X.shape[0], dtype=bool)
        keep[list(drop)] = False
        if not keep.any():
            return None
        return make().fit(X[keep], y[keep], kinds=kinds, periods=periods, seed=seed)

    drops: dict[int, float] = {}
    for i in cand.tolist():
        m = fit_without([i])
        drops[i] = base - (_proba_of(m, x, predicted) if m is not None else 0.0)
    ranked = sorted(drops, key=lambda i: (-drops[i], dist[i], i))
    flip: tuple[int, ...] = ()
    gone: list[int] = []
    for i in ranked:
        if drops[i] <= 0 and gone:
            break
        gone.append(i)
        m = fit_without(gone)
        if m is None or int(m.predict(x.reshape(1, -1))[0]) != predicted:
            flip = tuple(gone)
            break
    suspects = []
    for i in ranked:
        if drops[i] <= 1e-12 and i not in flip:
            continue
        lab = int(y[i])
        why = (f"leaving it out and refitting lowers the probability of {_cname(predicted, cnames)} "
               f"here by {drops[i]:.3f}" + ("; part of the fewest removals that flip the decision" if i in flip else ""))
        suspects.append(Suspect(int(i), lab, float(drops[i]), float(dist[i]), why))
    return Blame("refit-flip", predicted, wanted, tuple(suspects), (),
                 f"the {len(cand)} nearest examples that disagree with the correction", flip)


def _inputs(who: str, X: Any, y: Any, x: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The examples ``X`` (n, m), their labels ``y`` (n,) and the corrected point ``x`` (m,) as arrays, shapes checked."""
    X = np.asarray(X, dtype=np.float64)
    y = np.asarray(y, dtype=np.int64)
    x = np.asarray(x, dtype=np.float64).reshape(-1)
    if X.ndim != 2 or y.shape != (X.shape[0],) or x.shape != (X.shape[1],):
        raise ValueError(f"{who} needs X (n, m), y (n,) and x (m,); got {X.shape}, {y.shape}, {x.shape}")
    return X, y, x


def blame(
    clf: TransitionClassifier,
    X: np.ndarray,
    y: np.ndarray,
    x: np.ndarray,
    wanted: int,
    *,
    kinds: Sequence[str],
    periods: Sequence[float | None],
    make: Callable[[], TransitionClassifier] | None = None,
    seed: int = 0,
    trusted: np.ndarray | None = None,
    candidates: int = 12,
    feature_names: Sequence[str] | None = None,
    class_names: Sequence[str] | None = None,
) -> Blame:
    """The training examples (rows of ``X``) responsible for ``clf``'s decision at ``x``, ranked.

    ``clf`` must be fitted on ``X``, ``y``; ``wanted`` is the label the
    correction gives (it may be a label ``clf`` never saw). ``make`` builds a
    fresh classifier for the model-agnostic method (needed for classifiers
    other than C4.5 and k-NN). Rows marked ``trusted`` (earlier corrections)
    are never suspects. See the module's docstring for each method.
    """
    from hitab.learn.classifiers import C45Classifier, KNNClassifier, SklearnClassifier

    X, y, x = _inputs("blame", X, y, x)
    protect = np.zeros(X.shape[0], dtype=bool) if trusted is None else np.asarray(trusted, dtype=bool)
    predicted = int(clf.predict(x.reshape(1, -1))[0])
    dist = distances(X, x, kinds=kinds, periods=periods)
    fnames = _names(X.shape[1], feature_names, "x")
    if predicted == wanted:
        return Blame("agrees", predicted, wanted, (), tuple(np.flatnonzero(y == wanted).tolist()),
                     "the classifier already chooses the corrected state here")
    out: Blame
    if np.unique(y).size == 1 or (isinstance(clf, SklearnClassifier) and clf.estimator_ is None):
        order = np.argsort(dist, kind="stable")
        sus = [Suspect(int(i), int(y[i]), 1.0 / X.shape[0], float(dist[i]),
                       f"every example of this state says {_cname(int(y[i]), class_names)}; "
                       f"this one lies at distance {dist[i]:.3g}")
               for i in order if y[i] != wanted]
        out = Blame("constant", predicted, wanted, tuple(sus), (), "all examples (they have one class)")
    elif isinstance(clf, C45Classifier):
        out = _blame_c45(clf, X, y, x, wanted, predicted, dist, fnames, class_names)
    elif isinstance(clf, KNNClassifier):
        out = _blame_knn(clf, X, y, x, wanted, predicted, dist, class_names)
    else:
        if make is None:
            raise ValueError(f"blame for a {clf.name!r} classifier refits it: pass make=, a factory of fresh ones")
        out = _blame_refit(clf, X, y, x, wanted, predicted, dist, make, kinds, periods, seed, candidates,
                           class_names, protect)
    if protect.any():
        keep = tuple(s for s in out.suspects if not protect[s.index])
        out = Blame(out.method, out.predicted, out.wanted, keep, out.supporters, out.region, out.flip)
    return out


# ---------------------------------------------------------------------- noise or under-sampling
def _train_accuracy(clf: Any, X: np.ndarray, y: np.ndarray) -> float:
    return float((clf.predict(X) == y).mean()) if X.shape[0] else 1.0


def judge(
    found: Blame,
    X: np.ndarray,
    y: np.ndarray,
    x: np.ndarray,
    wanted: int,
    *,
    kinds: Sequence[str],
    periods: Sequence[float | None],
    trusted: np.ndarray | None = None,
    make: Callable[[], TransitionClassifier] | None = None,
    seed: int = 0,
    k: int = 7,
    trust: float = 2.0,
    lone_evidence: int = 2,
    backing: float = 1 / 3,
    class_names: Sequence[str] | None = None,
) -> Decision:
    """Noise or under-sampling for the suspects of ``found``; which rows of ``X`` to take out.

    ``X``, ``y`` are the examples the wrong decision was learned from, without
    the new correction ``x`` → ``wanted``; ``trusted`` marks earlier
    corrections among them. The tests and their order are in the module's
    docstring; every suspect gets a :class:`Finding` with its reasons.
    """
    X, y, x = _inputs("judge", X, y, x)
    n = X.shape[0]
    tr = np.zeros(n, dtype=bool) if trusted is None else np.asarray(trusted, dtype=bool)
    if found.method == "agrees":
        return Decision(Verdict.AGREES, (), (), ("the learned function already chooses the corrected state here",), found)
    if not found.suspects:
        return Decision(Verdict.UNDER_SAMPLED, (), (), ("no example disagrees with the correction where the decision was made",), found)
    # The data with the correction appended (row n), in one standardised encoding.
    XA = np.vstack([X, x.reshape(1, -1)])
    yA = np.append(y, wanted)
    trA = np.append(tr, True)
    enc = _encoder(XA, kinds, periods)
    E = enc.transform(XA)
    counts = {int(c): int((y == c).sum()) for c in np.unique(y)}
    # Neighbours among the n other rows (n-1 examples and the correction); in a small set no more than a
    # third of it, so that "near" and "outvoted" still tell one place from another.
    kk = max(1, min(k, n, max(3, n // 3)))
    findings: list[Finding] = []
    noisy: list[int] = []
    for s in found.suspects:
        i = s.index
        if tr[i]:
            continue
        lab = int(y[i])
        d = np.sqrt(((E - E[i]) ** 2).sum(axis=1))
        d[i] = np.inf
        nb = np.argsort(d, kind="stable")[:kk]
        radius = float(d[nb[-1]])
        reasons: list[str] = []
        near = bool(n in nb.tolist()) or d[n] <= radius + 1e-12
        w = np.where(trA[nb], trust, 1.0)
        agree = float(w[yA[nb] == lab].sum())
        disagree = float(w[yA[nb] != lab].sum())
        contra = int(((yA[nb] != lab) & trA[nb]).sum())
        name = _cname(lab, class_names)
        if near:
            reasons.append(f"the correction is among its {kk} nearest neighbours (distance {d[n]:.3g}, "
                           f"the {kk}th is at {radius:.3g})")
        else:
            reasons.append(f"the correction is farther ({d[n]:.3g}) than its {kk} nearest neighbours "
                           f"(within {radius:.3g}): the region between was not demonstrated")
        for_wanted = float(w[yA[nb] == wanted].sum())
        outvoted = agree <= backing * (agree + disagree) + 1e-9 and for_wanted > 0.5 * (agree + disagree)
        reasons.append(f"its neighbours {'outvote' if outvoted else 'back'} it: {agree:g} for {name}, "
                       f"{for_wanted:g} for {_cname(wanted, class_names)}, {disagree - for_wanted:g} for others "
                       f"(a correction counts {trust:g}; noise needs at most {backing:.0%} for its label and a "
                       f"majority for the correction's)")
        lone = counts.get(lab, 0) <= 1
        if lone:
            if contra >= lone_evidence:
                reasons.append(f"it is the only example of {name}, but {contra} corrections nearby contradict it")
                lone = False
            else:
                reasons.append(f"it is the only example of {name} here (the one witness of that transition); "
                               f"{contra} of the {lone_evidence} contradicting corrections needed to take it out")
        is_noise = near and outvoted and not lone
        findings.append(Finding(i, bool(is_noise), tuple(reasons)))
        if is_noise:
            noisy.append(i)
    overall: list[str] = []
    if noisy and make is not None:
        keep = np.ones(n + 1, dtype=bool)
        keep[noisy] = False
        with_all = make().fit(XA, yA, kinds=kinds, periods=periods, seed=seed)
        without = make().fit(XA[keep], yA[keep], kinds=kinds, periods=periods, seed=seed)
        before = _train_accuracy(with_all, XA[keep], yA[keep])
        after = _train_accuracy(without, XA[keep], yA[keep])
        if after + 1e-12 < before:
            overall.append(f"refitting without them explains the other examples worse ({after:.0%} against "
                           f"{before:.0%}): nothing is taken out")
            findings = [Finding(f.index, False, (*f.reasons, "kept: the refit test failed")) if f.noise else f
                        for f in findings]
            noisy = []
        else:
            overall.append(f"refitting without them explains the other examples as well or better "
                           f"({after:.0%}, with them {before:.0%})")
    if noisy:
        overall.insert(0, f"{len(noisy)} of {len(found.suspects)} suspects sit among examples that say otherwise, "
                          "near the correction: mistakes")
        return Decision(Verdict.NOISE, tuple(noisy), tuple(findings), tuple(overall), found)
    overall.insert(0, "no suspect is both near the correction and outvoted by its neighbours: "
                      "the region was under-sampled, only the correction is added")
    return Decision(Verdict.UNDER_SAMPLED, (), tuple(findings), tuple(overall), found)


def unlearn(
    clf: TransitionClassifier,
    X: np.ndarray,
    y: np.ndarray,
    x: np.ndarray,
    wanted: int,
    *,
    kinds: Sequence[str],
    periods: Sequence[float | None],
    make: Callable[[], TransitionClassifier] | None = None,
    seed: int = 0,
    trusted: np.ndarray | None = None,
    feature_names: Sequence[str] | None = None,
    class_names: Sequence[str] | None = None,
    **judge_options: Any,
) -> Decision:
    """:func:`blame` then :func:`judge`: the decision on one correction, its blame attached."""
    found = blame(clf, X, y, x, wanted, kinds=kinds, periods=periods, make=make, seed=seed, trusted=trusted,
                  feature_names=feature_names, class_names=class_names)
    return judge(found, X, y, x, wanted, kinds=kinds, periods=periods, trusted=trusted, make=make, seed=seed,
                 class_names=class_names, **judge_options)

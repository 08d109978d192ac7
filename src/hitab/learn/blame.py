"""Blame for one decision: which training examples made a classifier choose what it chose at one point.

Every :class:`~hitab.learn.classifiers.TransitionClassifier` answers
``clf.blame(X, y, query, wanted, kinds=..., periods=...)`` about itself, on
the examples it was fitted on. This module holds what every answer is made
of (:class:`Blame`, :class:`Suspect`, the distances reported with each
suspect) and the model-agnostic method that is the default:

``"refit-flip"``
    On the small per-state data sets of a demonstration, refitting is cheap.
    The nearest examples that disagree with the correction (up to
    ``candidates`` of them) are each left out in turn and the model refitted;
    an example's weight is how much leaving it out lowers the probability of
    the wrong state at the query. Then the most influential (the nearest,
    where none matters alone, as when several say the same) are left out
    together, one more at a time, until the decision flips: those are the
    fewest removals found that flip it (``Blame.flip``).

The classifiers that can say more override it: C4.5 and OC1 answer with the
examples of the leaf the query reaches (``"c45-leaf"``, ``"oc1-leaf"``),
k-NN with the neighbours that voted (``"knn-neighbours"``). A classifier that
saw one class answers ``"constant"``: every example says that class.

Distances (reported with every suspect, and used to rank them) are Euclidean
in a standardised encoding of the features: continuous columns scaled to unit
spread, an angle as its sine and cosine, a category one-hot.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from hitab.learn._encode import Encoder

if TYPE_CHECKING:
    from hitab.learn.classifiers import TransitionClassifier

__all__ = ["Blame", "BlameQuery", "Suspect", "class_name", "distances", "refit_flip"]


@dataclass(frozen=True)
class Suspect:
    """One training example responsible for a decision, whose label is not the wanted one."""

    index: int
    """Row of ``X`` (the caller maps it back to an example)."""
    label: int
    weight: float
    """Its share of the decision (``refit-flip``: the drop in the wrong state's probability without it)."""
    distance: float
    """From the query, in the standardised encoding."""
    why: str

    def to_json(self) -> dict[str, Any]:
        return {"index": self.index, "label": self.label, "weight": round(self.weight, 6),
                "distance": round(self.distance, 6), "why": self.why}


@dataclass(frozen=True)
class Blame:
    """The examples responsible for one decision, and how they were found."""

    method: str
    """``"agrees"``, ``"constant"``, ``"c45-leaf"``, ``"oc1-leaf"``, ``"knn-neighbours"``, ``"refit-flip"``..."""
    predicted: int
    wanted: int
    suspects: tuple[Suspect, ...]
    """Responsible examples whose label is not the wanted one, nearest the query first."""
    supporters: tuple[int, ...] = ()
    """Responsible examples that already say ``wanted`` (outvoted at this decision)."""
    region: str = ""
    """Where the decision was made: the leaf's tests, the neighbourhood..."""
    size: float = 0.0
    """How many examples (weighted) made the decision: the leaf's cases, the voters, the candidates refitted."""
    flip: tuple[int, ...] = ()
    """``refit-flip`` only: the fewest suspects found whose removal together flips the decision."""

    def to_json(self) -> dict[str, Any]:
        return {"method": self.method, "predicted": self.predicted, "wanted": self.wanted,
                "region": self.region, "size": round(self.size, 6),
                "suspects": [s.to_json() for s in self.suspects], "supporters": list(self.supporters),
                "flip": list(self.flip)}


@dataclass(frozen=True)
class BlameQuery:
    """One ``blame`` question, its inputs checked, with what every method needs."""

    X: np.ndarray
    y: np.ndarray
    x: np.ndarray
    wanted: int
    predicted: int
    kinds: list[str]
    periods: list[float | None]
    seed: int
    eligible: np.ndarray
    """Rows that may be suspects (the others are still counted as evidence)."""
    distance: np.ndarray
    """Each row's distance from the query (standardised encoding)."""
    candidates: int
    feature_names: list[str]
    class_names: Sequence[str] | None = field(default=None)

    def name(self, label: int) -> str:
        return class_name(label, self.class_names)

    def ranked(self, weight: np.ndarray, why: Any, method: str, region: str, size: float,
               flip: tuple[int, ...] = ()) -> Blame:
        """The Blame of the rows with positive ``weight``: suspects (eligible, not ``wanted``) nearest first."""
        suspects, supporters = [], []
        for i in np.flatnonzero(weight > 1e-12).tolist():
            lab = int(self.y[i])
            if lab == self.wanted:
                supporters.append(int(i))
            elif self.eligible[i]:
                suspects.append(Suspect(int(i), lab, float(weight[i]), float(self.distance[i]), why(i)))
        suspects.sort(key=lambda s: (s.distance, -s.weight, s.index))
        return Blame(method, self.predicted, self.wanted, tuple(suspects), tuple(supporters), region, size, flip)


def class_name(label: int, class_names: Sequence[str] | None) -> str:
    """The name of a label, or the label itself."""
    if class_names is not None and 0 <= label < len(class_names):
        return str(class_names[label])
    return str(label)


def distances(X: np.ndarray, x: np.ndarray, *, kinds: Sequence[str], periods: Sequence[float | None]) -> np.ndarray:
    """Distance of each row of ``X`` from ``x`` in the standardised encoding (fitted on both)."""
    X = np.asarray(X, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64).reshape(1, -1)
    enc = Encoder(kinds, periods, scale=True).fit(np.vstack([X, x]))
    E = enc.transform(X)
    return np.sqrt(((E - enc.transform(x)) ** 2).sum(axis=1))


def _proba_of(clf: TransitionClassifier, x: np.ndarray, label: int) -> float:
    hit = np.flatnonzero(np.asarray(clf.classes_) == label)
    if hit.size == 0:
        return 0.0
    return float(clf.predict_proba(x.reshape(1, -1))[0, hit[0]])


def refit_flip(clf: TransitionClassifier, q: BlameQuery) -> Blame:
    """The model-agnostic method (the module's docstring): leave-one-out refits, then the fewest that flip."""
    against = np.flatnonzero((q.y != q.wanted) & q.eligible)
    cand = against[np.argsort(q.distance[against], kind="stable")][: q.candidates]
    base = _proba_of(clf, q.x, q.predicted)
    n = q.X.shape[0]

    def without(drop: Sequence[int]) -> TransitionClassifier | None:
        keep = np.ones(n, dtype=bool)
        keep[list(drop)] = False
        if not keep.any():
            return None
        return clf.refit(q.X[keep], q.y[keep], kinds=q.kinds, periods=q.periods, seed=q.seed)

    drops = np.zeros(n)
    for i in cand.tolist():
        m = without([i])
        drops[i] = base - (_proba_of(m, q.x, q.predicted) if m is not None else 0.0)
    ranked = sorted(cand.tolist(), key=lambda i: (-drops[i], q.distance[i], i))
    flip: tuple[int, ...] = ()
    gone: list[int] = []
    for i in ranked:  # the most influential first; where none matters alone (redundant rows), the nearest
        gone.append(i)
        m = without(gone)
        if m is None or int(m.predict(q.x.reshape(1, -1))[0]) != q.predicted:
            flip = tuple(gone)
            break
    weight = np.zeros(n)
    for i in cand.tolist():
        weight[i] = max(drops[i], 0.0)
    for i in flip:
        weight[i] = max(weight[i], 1e-9)

    def why(i: int) -> str:
        return (f"leaving it out and refitting lowers the probability of {q.name(q.predicted)} here by "
                f"{drops[i]:.3f}" + ("; one of the fewest removals that flip the decision" if i in flip else ""))

    return q.ranked(weight, why, "refit-flip", f"the {len(cand)} nearest examples that disagree with the correction",
                    float(len(cand)), flip)

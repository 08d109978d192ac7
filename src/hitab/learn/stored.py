"""Transition classifiers stored as what they were trained on (the scikit-learn adapters, the HMM).

Such a classifier saves its training rows, labels, column kinds and periods
and its seed (``as_training_data``), and loading fits it again on them
(``refit_from`` makes the classifier from the document's parameters,
``training_data`` reads the rows back, every field checked), which gives the
same model on the same library versions::

    {"classifier": NAME, "params": {...},
     "model": {"X": [[x, null, ...], ...], "y": [...], "kinds": [...], "periods": [...], "seed": s, ...}}
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np

from hitab.errors import LibraryFormatError
from hitab.learn.c45 import FEATURE_KINDS

if TYPE_CHECKING:
    from hitab.learn.classifiers import TransitionClassifier

__all__ = ["as_training_data", "refit_from", "training_data"]

_C = TypeVar("_C", bound="TransitionClassifier")


def as_training_data(
    clf: TransitionClassifier, params: dict[str, Any], X: np.ndarray, y: np.ndarray, kinds: Sequence[str],
    periods: Sequence[float | None], seed: int, **more: Any,
) -> dict[str, Any]:
    """The saved form of a classifier stored as what it was trained on (NaN as null), read back by
    ``training_data``; ``more`` adds fields of the model's own."""
    rows = [[None if math.isnan(v) else v for v in row] for row in X.tolist()]
    model = {"X": rows, "y": y.tolist(), "kinds": list(kinds), "periods": list(periods), "seed": seed, **more}
    return {"classifier": clf.name, "params": dict(params), "model": model}


def refit_from(cls: type[_C], doc: dict[str, Any], what: str) -> tuple[_C, dict[str, Any]]:
    """For a classifier stored as what it was trained on: a new one with ``doc``'s parameters, and ``doc``'s model
    object (holding ``what``), both checked."""
    params = doc.get("params", {})
    if not isinstance(params, dict):
        raise LibraryFormatError("expected an object of parameters", path="$.params")
    try:
        out = cls(**params)
    except (TypeError, ValueError) as exc:
        raise LibraryFormatError(f"parameters not accepted by {cls.name}: {exc}", path="$.params") from None
    model = doc.get("model")
    if not isinstance(model, dict):
        raise LibraryFormatError(f"expected an object holding the {what}", path="$.model")
    return out, model


def training_data(model: dict[str, Any]) -> tuple[np.ndarray, np.ndarray, list[str], list[float | None], int]:
    """The checked training rows, labels, kinds, periods and seed of a model stored as its data."""
    for key in ("X", "y", "kinds", "periods", "seed"):
        if key not in model:
            raise LibraryFormatError("is missing", path=f"$.model.{key}")
    rows = model["X"]
    if not isinstance(rows, list) or not rows:
        raise LibraryFormatError("expected a non-empty list of rows", path="$.model.X")
    kinds = model["kinds"]
    if not isinstance(kinds, list) or any(k not in FEATURE_KINDS for k in kinds):
        raise LibraryFormatError(f"expected a list of kinds from {list(FEATURE_KINDS)}", path="$.model.kinds")
    m = len(kinds)
    data = np.empty((len(rows), m))
    for i, row in enumerate(rows):
        if not isinstance(row, list) or len(row) != m:
            raise LibraryFormatError(f"expected a list of {m} numbers or nulls", path=f"$.model.X[{i}]")
        for jj, v in enumerate(row):
            if v is None:
                data[i, jj] = math.nan
            elif isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v):
                data[i, jj] = v
            else:
                raise LibraryFormatError(f"expected a finite number or null, got {v!r}", path=f"$.model.X[{i}][{jj}]")
    ys = model["y"]
    if not isinstance(ys, list) or len(ys) != len(rows):
        raise LibraryFormatError(f"expected a list of {len(rows)} state indices", path="$.model.y")
    for i, v in enumerate(ys):
        if not isinstance(v, int) or isinstance(v, bool) or v < 0:
            raise LibraryFormatError(f"expected a state index, got {v!r}", path=f"$.model.y[{i}]")
    periods = model["periods"]
    if not isinstance(periods, list) or len(periods) != m:
        raise LibraryFormatError(f"expected a list of {m} periods or nulls", path="$.model.periods")
    for i, p in enumerate(periods):
        if p is not None and (isinstance(p, bool) or not isinstance(p, int | float) or not p > 0 or not math.isfinite(p)):
            raise LibraryFormatError(f"expected a positive period or null, got {p!r}", path=f"$.model.periods[{i}]")
    seed = model["seed"]
    if not isinstance(seed, int) or isinstance(seed, bool):
        raise LibraryFormatError(f"expected an integer seed, got {seed!r}", path="$.model.seed")
    return data, np.asarray(ys, dtype=np.int64), kinds, periods, seed

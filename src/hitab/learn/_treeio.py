"""What hitab's own trees (C45, OC1) share around the tree itself: the estimator's face, the names they print
with, and the JSON envelope.

A model document is ``{"format", "version", "params", "classes",
"n_features", "feature_kinds", "periods", <the tree's own fields>,
"feature_names"?}``; each tree adds its own fields and reads them back
itself. Loading checks every field and raises LibraryFormatError naming it.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any, ClassVar, Self

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.exceptions import NotFittedError as _SkNotFittedError
from sklearn.utils.validation import validate_data

from hitab.errors import LibraryFormatError
from hitab.errors import NotFittedError as _HitabNotFittedError

__all__ = ["C45NotFittedError", "OwnTree", "check_header", "check_params", "envelope", "fail", "plain", "sorted_classes", "text_names"]


class C45NotFittedError(_HitabNotFittedError, _SkNotFittedError):
    """One of hitab's trees (C45, OC1) used before ``fit``: both hitab's and scikit-learn's "not fitted" error."""


class OwnTree(ClassifierMixin, BaseEstimator):
    """The scikit-learn face C45 and OC1 share: NaN (a missing value) allowed in X, one wording for a bad
    parameter, the not-fitted check and the way rows reach the tree's own ``_proba``."""

    _fitted_by: ClassVar[str]
    """The attribute ``fit`` sets last: present once fitted."""

    def __sklearn_tags__(self) -> Any:
        tags = super().__sklearn_tags__()
        tags.input_tags.allow_nan = True
        return tags

    def _bad(self, name: str, expected: str, got: Any) -> ValueError:
        return ValueError(f"The {name!r} parameter of {type(self).__name__} must be {expected}. Got {got!r} instead.")

    def _check_fitted(self) -> None:
        if not hasattr(self, self._fitted_by):
            raise C45NotFittedError(
                f"This {type(self).__name__} instance is not fitted yet. Call 'fit' with appropriate arguments "
                "before using this estimator."
            )

    def predict_proba(self, X: Any) -> np.ndarray:
        """Class probabilities, columns in the order of ``classes_``."""
        self._check_fitted()
        X = validate_data(self, X, dtype=np.float64, ensure_all_finite="allow-nan", reset=False, ensure_min_samples=0)
        return self._proba(np.asarray(X, dtype=np.float64))

    # The array face hitab's transition classifiers use (hitab.learn.classifiers): no scikit-learn validation
    # on the way in, which is most of the cost of a small fit or a one-row prediction.

    def fit_arrays(self, X: np.ndarray, y: np.ndarray) -> Self:
        """``fit`` for callers that hand over a float64 matrix (NaN for missing) and integer labels already
        checked (hitab's trainer relearns a state after every correction); the tree's own checks are kept."""
        raise NotImplementedError

    def predict_arrays(self, X: np.ndarray) -> np.ndarray:
        """``predict`` for a float64 matrix of the fitted width (hitab's runtime, every tick)."""
        raise NotImplementedError

    def labels_function(self) -> Callable[[np.ndarray], np.ndarray]:
        """A function giving ``predict_arrays``'s labels for the tree as fitted now (a tree may make it cheaper)."""
        self._check_fitted()
        return self.predict_arrays

    def saved_params(self) -> dict[str, Any]:
        """The parameters as the model's JSON document holds them (its ``"params"``)."""
        raise NotImplementedError

    def proba_arrays(self, X: np.ndarray) -> np.ndarray:
        """``predict_proba`` for callers that hand over a float64 matrix (hitab's runtime, every tick)."""
        self._check_fitted()
        if X.ndim != 2 or X.shape[1] != self.n_features_in_:
            raise ValueError(f"X has shape {X.shape}; this {type(self).__name__} was fitted on "
                             f"{self.n_features_in_} columns")
        return self._proba(X)

    def _proba(self, X: np.ndarray) -> np.ndarray:
        """The tree's class probabilities for a checked float64 matrix."""
        raise NotImplementedError


def text_names(
    est: Any, feature_names: Sequence[str] | None, class_names: Sequence[str] | None
) -> tuple[Sequence[str], Sequence[str]]:
    """The names a fitted tree prints its columns and classes with: the given ones, checked, or its own."""
    m = est.n_features_in_
    if feature_names is None:
        names_in = getattr(est, "feature_names_in_", None)
        feature_names = [str(s) for s in names_in] if names_in is not None else [f"x{j}" for j in range(m)]
    if len(feature_names) != m:
        raise ValueError(f"feature_names must name the {m} columns of X; got {len(feature_names)} names.")
    if class_names is None:
        class_names = [str(c) for c in est.classes_]
    if len(class_names) != len(est.classes_):
        raise ValueError(f"class_names must name the {len(est.classes_)} classes; got {len(class_names)} names.")
    return feature_names, class_names


def fail(path: str, msg: str) -> LibraryFormatError:
    return LibraryFormatError(msg, path=path)


def plain(v: Any) -> Any:
    """A NumPy scalar as the Python value JSON writes."""
    return v.item() if isinstance(v, np.generic) else v


def envelope(est: Any, fmt: str, version: int, own: Mapping[str, Any]) -> dict[str, Any]:
    """The document of the fitted tree ``est``: the shared fields, then the tree's ``own``, then the feature names."""
    doc: dict[str, Any] = {
        "format": fmt,
        "version": version,
        "params": est.saved_params(),
        "classes": [plain(c) for c in est.classes_],
        "n_features": int(est.n_features_in_),
        "feature_kinds": list(est.feature_kinds_),
        "periods": list(est.periods_),
        **own,
    }
    names_in = getattr(est, "feature_names_in_", None)
    if names_in is not None:
        doc["feature_names"] = [str(s) for s in names_in]
    return doc


def check_header(doc: Any, path: str, fmt: str, version: int, what: str) -> dict[str, Any]:
    """``doc`` checked to be an object of format ``fmt`` at ``version`` (``what``: "a C45 model")."""
    if not isinstance(doc, dict):
        raise fail(path, f"expected an object ({what}), got {type(doc).__name__}")
    if doc.get("format") != fmt:
        raise fail(f"{path}.format", f"expected {fmt!r}, got {doc.get('format')!r}")
    if doc.get("version") != version:
        raise fail(f"{path}.version", f"expected {version}, got {doc.get('version')!r}")
    return doc


def check_params(params: Any, known: Iterable[str], path: str) -> dict[str, Any]:
    """``params`` checked to be an object naming only ``known`` parameters."""
    if not isinstance(params, dict):
        raise fail(f"{path}.params", "expected an object")
    names = set(known)
    for k in params:
        if k not in names:
            raise fail(f"{path}.params.{k}", f"unknown parameter; expected one of {sorted(names)}")
    return params


def sorted_classes(classes: list[Any], path: str) -> np.ndarray:
    """The classes (already strings or numbers) as an array, checked to be of one type, distinct and sorted."""
    kinds_of = {type(c) for c in classes}
    if len(kinds_of) > 1 and not kinds_of <= {int, float}:
        raise fail(f"{path}.classes", "expected classes all of one type (all strings or all numbers)")
    classes_arr = np.asarray(classes)
    if len(np.unique(classes_arr)) != len(classes) or np.any(np.sort(classes_arr) != classes_arr):
        raise fail(f"{path}.classes", "expected distinct classes in sorted order")
    return classes_arr

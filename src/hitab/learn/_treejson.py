"""The JSON envelope hitab's own trees (C45, OC1) share: what is written around a tree, and its checks on reading.

A model document is ``{"format", "version", "params", "classes",
"n_features", "feature_kinds", "periods", <the tree's own fields>,
"feature_names"?}``; each tree adds its own fields and reads them back
itself. Loading checks every field and raises LibraryFormatError naming it.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

from hitab.errors import LibraryFormatError

__all__ = ["check_header", "check_params", "envelope", "fail", "plain", "sorted_classes"]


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
        "params": est._json_params(),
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

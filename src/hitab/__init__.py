"""hitab: train agents, swarms and teams by demonstration (Hierarchical Training of Agent Behavior).

The handful of names most users need; everything else lives in its module
(``hitab.model``, ``hitab.learn``, ``hitab.store``, ``hitab.world``,
``hitab.team``, ``hitab.scenarios``, ``hitab.teach``). The names from
``hitab.model`` load when first used, so that ``import hitab.cli`` (the
``hitab`` command) or ``import hitab.errors`` does not load NumPy and the model.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from hitab import _moved
from hitab.errors import DefinitionError, HitabError, LibraryFormatError, NotFittedError, StoreError

if TYPE_CHECKING:
    from hitab.model import (
        HFA,
        Behaviour,
        Feature,
        FeatureKind,
        FeatureUse,
        Flag,
        Library,
        Param,
        Rules,
        Runtime,
        State,
        Target,
        World,
        load_library,
        save_library,
    )

__version__ = "0.1.0"

_moved.install()  # the old paths of names that moved answer for one release

_FROM_MODEL = frozenset({
    "HFA", "Behaviour", "Feature", "FeatureKind", "FeatureUse", "Flag", "Library", "Param", "Rules", "Runtime",
    "State", "Target", "World", "load_library", "save_library",
})

__all__ = [
    "HFA",
    "Behaviour",
    "DefinitionError",
    "Feature",
    "FeatureKind",
    "FeatureUse",
    "Flag",
    "HitabError",
    "Library",
    "LibraryFormatError",
    "NotFittedError",
    "Param",
    "Rules",
    "Runtime",
    "State",
    "StoreError",
    "Target",
    "World",
    "__version__",
    "load_library",
    "save_library",
]


def __getattr__(name: str) -> Any:
    if name in _FROM_MODEL:
        from hitab import model

        value = getattr(model, name)
        globals()[name] = value  # looked up once
        return value
    raise AttributeError(f"module 'hitab' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | _FROM_MODEL)

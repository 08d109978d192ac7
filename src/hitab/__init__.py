"""hitab: train agents, swarms and teams by demonstration (Hierarchical Training of Agent Behavior).

The handful of names most users need; everything else lives in its module
(``hitab.model``, ``hitab.learn``, ``hitab.store``, ``hitab.world``,
``hitab.team``, ``hitab.scenarios``, ``hitab.teach``).
"""

from hitab import _moved
from hitab.errors import DefinitionError, HitabError, LibraryFormatError, NotFittedError, StoreError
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

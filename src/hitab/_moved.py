"""Names that moved, answered at their old places for one release.

Scenarios have their own package now: ``hitab.world.scenarios`` (and every
module in it) is ``hitab.scenarios``, ``hitab.adapters.scenarios`` is
``hitab.scenarios.envs`` and ``hitab.adapters.envs`` is
``hitab.scenarios.as_envs``; the names ``hitab.adapters`` exported from
those two are found there too. Importing an old path gives the module at the
new one (the very same module object, so classes and registries are shared)
with a ``DeprecationWarning``; the old paths go in the next release.

The table is data, read by an import hook that ``hitab/__init__.py``
installs, so no module at an old place imports upward to stay compatible.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
import warnings
from collections.abc import Sequence
from types import ModuleType
from typing import Any

__all__ = ["MODULES", "NAMES", "install"]

_SCENARIO_MODULES = (
    "atomic", "base", "flat", "forage", "harvest", "patrol", "patrol_swarm", "servo", "swarm_baseline",
    "swarm_forage", "swarm_logic", "swarm_task",
)

MODULES: dict[str, str] = {
    "hitab.world.scenarios": "hitab.scenarios",
    **{f"hitab.world.scenarios.{m}": f"hitab.scenarios.{m}" for m in _SCENARIO_MODULES},
    "hitab.adapters.scenarios": "hitab.scenarios.envs",
    "hitab.adapters.envs": "hitab.scenarios.as_envs",
}
"""Old module path → the module that answers it now."""

NAMES: dict[str, dict[str, str]] = {
    "hitab.adapters": {
        **dict.fromkeys(
            ("ATOMIC", "ScenarioEnv", "ScenarioParallelEnv", "default_actions", "default_features", "gymnasium_id",
             "register_gymnasium"),
            "hitab.scenarios.as_envs",
        ),
        **dict.fromkeys(
            ("COVER", "EnvScenario", "SpreadScenario", "env_scenario", "mountain_car", "spread_world"),
            "hitab.scenarios.envs",
        ),
    },
}
"""Package → {name it no longer defines: the module that defines it now}."""


def _warn(old: str, new: str) -> None:
    # Past this function and the loader's; the import machinery's own frames are skipped, so the warning
    # names the line that imported the old name.
    warnings.warn(f"{old} moved to {new}; the old name goes in the next release", DeprecationWarning, stacklevel=3)


class _Alias(importlib.abc.Loader):
    """Loads an old module path as the module at its new one."""

    def __init__(self, new: str) -> None:
        self.new = new

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType | None:
        return None

    def exec_module(self, module: ModuleType) -> None:
        _warn(module.__name__, self.new)
        # The import system returns what sys.modules holds under the name once this returns.
        sys.modules[module.__name__] = importlib.import_module(self.new)


class _MovedNames(importlib.abc.Loader):
    """Loads a package as usual, then answers the names that moved out of it."""

    def __init__(self, inner: importlib.abc.Loader, moved: dict[str, str]) -> None:
        self.inner = inner
        self.moved = moved

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType | None:
        return self.inner.create_module(spec)

    def exec_module(self, module: ModuleType) -> None:
        self.inner.exec_module(module)
        package, moved = module.__name__, self.moved

        def __getattr__(name: str) -> Any:
            new = moved.get(name)
            if new is None:
                raise AttributeError(f"module {package!r} has no attribute {name!r}")
            _warn(f"{package}.{name}", f"{new}.{name}")
            value = getattr(importlib.import_module(new), name)
            setattr(module, name, value)  # found once: warned once
            return value

        module.__getattr__ = __getattr__  # type: ignore[method-assign]

    def __getattr__(self, name: str) -> Any:
        # Everything else a loader is asked (get_source, get_filename, …) is the package's own loader's.
        return getattr(self.inner, name)


class _Finder(importlib.abc.MetaPathFinder):
    def find_spec(
        self, fullname: str, path: Sequence[str] | None, target: ModuleType | None = None
    ) -> importlib.machinery.ModuleSpec | None:
        if fullname in MODULES:
            return importlib.machinery.ModuleSpec(fullname, _Alias(MODULES[fullname]))
        if fullname in NAMES:
            spec = importlib.machinery.PathFinder.find_spec(fullname, path, target)
            if spec is not None and spec.loader is not None:
                spec.loader = _MovedNames(spec.loader, NAMES[fullname])
            return spec
        return None


def install() -> None:
    """Answer the old paths from now on (once per process; ``hitab/__init__.py`` calls it)."""
    if not any(isinstance(f, _Finder) for f in sys.meta_path):
        sys.meta_path.insert(0, _Finder())

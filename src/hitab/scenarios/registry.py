"""The scenarios registry: ``scenario(name)`` builds one, ``scenario_names()`` lists them, plugins add theirs.

hitab's own scenarios and any installed distribution's are declared as
entry points of the group ``hitab.scenarios`` (``name = "module:Factory"``);
a family of names ``PREFIX:REST`` (``gymnasium:MountainCar-v0``) as an entry
point ``PREFIX`` of ``hitab.scenarios.prefixes``, whose object, called with
the whole name, gives the factory. ``register_scenario`` adds one at run time.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from hitab.errors import WorldError, unknown_name
from hitab.model.registry import Registry
from hitab.scenarios.base import Scenario

__all__ = ["register_scenario", "register_scenario_source", "scenario", "scenario_forms", "scenario_names",
           "scenario_options", "scenario_prefixes"]

_SCENARIOS: Registry[Callable[..., Scenario]] = Registry(
    "scenario", error=WorldError, group="hitab.scenarios", prefixes="hitab.scenarios.prefixes"
)


def register_scenario(name: str, factory: Callable[..., Scenario], *, replace: bool = False) -> None:
    """Make ``scenario(name)`` build a scenario with ``factory`` (given the options, if any).

    A name already registered with another factory is a WorldError unless ``replace``.
    """
    _SCENARIOS.register(name, factory, replace=replace)


def register_scenario_source(prefix: str, factory: Callable[[str], Scenario], *, replace: bool = False) -> None:
    """Make ``scenario("PREFIX:REST")`` build a scenario with ``factory("PREFIX:REST")``.

    A prefix already provided by another factory is a WorldError unless ``replace``.
    """

    def factory_of(name: str) -> Callable[[], Scenario]:
        return lambda: factory(name)

    _SCENARIOS.register_prefix(prefix, factory_of, replace=replace)


def scenario(name: str, curriculum: str = "basic", **options: Any) -> Scenario:
    """A fresh instance of the scenario called ``name``, taught by its ``curriculum`` (``basic`` or ``atomic``).

    ``gymnasium:ID`` and ``pettingzoo:MODULE`` name scenarios over those environments (``hitab.scenarios.envs``);
    ``options`` go to the scenario's factory (``scenario("swarm-forage", hierarchy="L4")``): the scenario
    declares which it takes (``Scenario.options``) and which curricula it has (``Scenario.curricula``).
    """
    factory = _factory(name)
    declared: type[Scenario] | Scenario | None = (
        factory if isinstance(factory, type) and issubclass(factory, Scenario) else None
    )
    if declared is None and (curriculum != "basic" or options):
        declared = factory()  # a factory that is not the class: the scenario it makes says what it takes
    if declared is not None:
        if curriculum not in declared.curricula:
            raise WorldError(f"scenario {name!r} has no curriculum {curriculum!r}; it has {list(declared.curricula)}")
        unknown = sorted(set(options) - set(declared.options))
        if unknown:
            takes = list(declared.options) or "none"
            raise WorldError(f"scenario {name!r} does not take the options {unknown}; it takes {takes}")
    if curriculum != "basic":
        options = {**options, "curriculum": curriculum}
    return factory(**options)


def _factory(name: str) -> Callable[..., Scenario]:
    factory = _SCENARIOS.get(name)
    if factory is None:
        raise WorldError(unknown_name("scenario", name, scenario_forms()))
    return factory


def scenario_options(name: str) -> tuple[str, ...]:
    """The keyword options the scenario called ``name`` takes (``("hierarchy",)`` for swarm-forage)."""
    factory: object = _factory(name)
    if isinstance(factory, type) and issubclass(factory, Scenario):
        return tuple(factory.options)
    return tuple(_factory(name)().options)  # a factory that is not the class: the scenario it makes says


def scenario_names() -> list[str]:
    """The scenarios known by name, sorted (the families such as ``gymnasium:ID`` are open: see ``scenario_prefixes``)."""
    return _SCENARIOS.names()


def scenario_prefixes() -> list[str]:
    """The prefixes of the scenario families: ``gymnasium`` and ``pettingzoo`` (``gymnasium:MountainCar-v0``)."""
    return _SCENARIOS.prefix_names()


# How each built-in family's names are written, for messages.
_FORMS = {"gymnasium": "gymnasium:ID", "pettingzoo": "pettingzoo:MODULE"}


def scenario_forms() -> list[str]:
    """Every name ``scenario()`` accepts, for messages: the scenarios, then each family's form (``gymnasium:ID`` …)."""
    return [*scenario_names(), *(_FORMS.get(p, f"{p}:NAME") for p in scenario_prefixes())]

"""The scenarios registry: ``scenario(name)`` builds one, ``scenario_names()`` lists them, plugins add theirs."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from hitab.errors import WorldError
from hitab.model.registry import Registry
from hitab.scenarios.base import Scenario

__all__ = ["register_scenario", "register_scenario_source", "scenario", "scenario_names"]

_SCENARIOS: Registry[Callable[..., Scenario]] = Registry("scenario", error=WorldError)
_SOURCES: Registry[Callable[[str], Scenario]] = Registry(
    "scenario source",
    error=WorldError,
    # Prefixes whose scenarios a module outside the world package provides, imported on first use.
    providers={"gymnasium": "hitab.scenarios.envs", "pettingzoo": "hitab.scenarios.envs"},
)


def register_scenario(name: str, factory: Callable[..., Scenario], *, replace: bool = False) -> None:
    """Make ``scenario(name)`` build a scenario with ``factory`` (given the options, if any).

    A name already registered with another factory is a WorldError unless ``replace``.
    """
    _SCENARIOS.register(name, factory, replace=replace)


def register_scenario_source(prefix: str, factory: Callable[[str], Scenario], *, replace: bool = False) -> None:
    """Make ``scenario("PREFIX:REST")`` build a scenario with ``factory("PREFIX:REST")``.

    A prefix already registered with another factory is a WorldError unless ``replace``.
    """
    _SOURCES.register(prefix, factory, replace=replace)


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
    if factory is not None:
        return factory
    prefix, sep, _ = name.partition(":")
    source = _SOURCES.get(prefix) if sep else None
    if source is None:
        raise WorldError(f"unknown scenario {name!r}; known scenarios are {scenario_names()}")
    return lambda: source(name)


def scenario_names() -> list[str]:
    return _SCENARIOS.names()


def _register_builtin() -> None:
    from hitab.scenarios.forage import ForageScenario
    from hitab.scenarios.harvest import HarvestScenario
    from hitab.scenarios.line import LineScenario
    from hitab.scenarios.patrol import PatrolScenario
    from hitab.scenarios.patrol_swarm import PatrolSwarmScenario
    from hitab.scenarios.servo import ServoScenario
    from hitab.scenarios.swarm_forage import SwarmForageScenario

    register_scenario("line", LineScenario)
    register_scenario("servo", ServoScenario)
    register_scenario("patrol", PatrolScenario)
    register_scenario("patrol-swarm", PatrolSwarmScenario)
    register_scenario("forage", ForageScenario)
    register_scenario("harvest", HarvestScenario)
    register_scenario("swarm-forage", SwarmForageScenario)


_register_builtin()

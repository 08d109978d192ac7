"""Scenarios to teach, by name: ``scenario("patrol")``; ``scenario_names()`` lists them.

A scenario is a task to teach: seeded worlds, a library, a curriculum of
lessons bottom-up, and success (``base``; the contract is checked by
``scenario_api_test``). ``line`` is the reference world's; ``servo``,
``patrol``, ``harvest`` one robot's in the arena; ``patrol-swarm``,
``forage`` and ``swarm-forage`` teams'; ``gymnasium:ID`` and
``pettingzoo:MODULE`` environments' (``envs``).
"""

from __future__ import annotations

from hitab.scenarios.base import (
    Evaluation,
    Lesson,
    Policy,
    PolicyTransition,
    PolicyView,
    RulePolicy,
    Scenario,
    Teachable,
    TeamLesson,
    evaluate,
    oracle_library,
)
from hitab.scenarios.conformance import scenario_api_test
from hitab.scenarios.registry import (
    register_scenario,
    register_scenario_source,
    scenario,
    scenario_names,
)

__all__ = [
    "Evaluation",
    "Lesson",
    "Policy",
    "PolicyTransition",
    "PolicyView",
    "RulePolicy",
    "Scenario",
    "Teachable",
    "TeamLesson",
    "evaluate",
    "oracle_library",
    "register_scenario",
    "register_scenario_source",
    "scenario",
    "scenario_api_test",
    "scenario_names",
]

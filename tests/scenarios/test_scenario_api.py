"""The Scenario contract: every registered scenario passes ``scenario_api_test``, and broken ones fail it."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from hitab.model.features import FeatureUse
from hitab.model.hfa import HFA, Rules, State
from hitab.scenarios import TeamLesson, scenario, scenario_api_test, scenario_names
from hitab.scenarios.base import Lesson, PolicyView, RulePolicy
from hitab.scenarios.line import BounceLine, LineScenario

ENVIRONMENTS = ["gymnasium:MountainCar-v0", "pettingzoo:mpe2.simple_spread_v3"]


def test_the_built_in_scenarios_are_registered() -> None:
    assert set(scenario_names()) >= {"line", "servo", "patrol", "harvest", "patrol-swarm", "forage", "swarm-forage"}


@pytest.mark.parametrize("name", [*scenario_names(), *ENVIRONMENTS])
def test_every_registered_scenario_honours_the_contract(name: str) -> None:
    scenario_api_test(name)


@pytest.mark.parametrize("name", [n for n in scenario_names() if "atomic" in scenario(n).curricula])
def test_every_atomic_curriculum_honours_the_contract(name: str) -> None:
    scenario_api_test(lambda: scenario(name, "atomic"))


# ----------------------------------------------------------------------------- the test of the test


def test_the_reference_scenario_passes_by_name_and_by_factory() -> None:
    scenario_api_test("line")
    scenario_api_test(LineScenario, seed=7, ticks=30)


class _SameStartEverySeed(LineScenario):
    def make_world(self, seed: int, *, copies: int = 1) -> BounceLine:
        return BounceLine(copies, seed=0)


class _GlobalRandom(LineScenario):
    def make_world(self, seed: int, *, copies: int = 1) -> BounceLine:
        w = BounceLine(copies, seed=seed)
        w.pos = np.random.default_rng().uniform(0, 10, copies)  # drawn from no seed at all
        return w


class _TopDown(LineScenario):
    """The task comes first, built on a lesson taught after it."""

    def __init__(self) -> None:
        super().__init__()
        walk = Lesson(HFA("walk", (State("go", "right"),), (FeatureUse("position"),)),
                      RulePolicy({"start": Rules([], otherwise="go")}), episode_ticks=10)
        top = Lesson(HFA("top", (State("w", "walk"),), ()), RulePolicy({"start": Rules([], otherwise="w")}),
                     episode_ticks=10)
        self.curriculum = (top, walk)
        self.monolithic = walk


class _Confused(LineScenario):
    """The demonstrator's policy answers a state the lesson does not have."""

    def __init__(self) -> None:
        super().__init__()
        (bounce,) = self.curriculum

        def policy(view: PolicyView) -> str:
            return "jump" if view.features["position"] > 5 else "right"

        self.curriculum = (dataclasses.replace(bounce, policy=policy),)
        self.monolithic = self.curriculum[0]


class _CoordinatorWithoutTeam(LineScenario):
    """A lesson for coordinators in a scenario that builds no team."""

    def __init__(self) -> None:
        super().__init__()
        (bounce,) = self.curriculum
        lead = TeamLesson(HFA("lead", (State("all", "bounce"),), ()), RulePolicy({"start": Rules([], otherwise="all")}),
                          episode_ticks=10)
        self.curriculum = (bounce, lead)
        self.no_monolithic = "a team's task"
        self.monolithic = lead


class _Misnamed(LineScenario):
    name = "bounce-line"


@pytest.mark.parametrize(("broken", "message"), [
    (_SameStartEverySeed, "scenario 'line': make_world gives one start for seeds 0..2"),
    (_GlobalRandom, r"scenario 'line': make_world\(0\) twice: two different starts"),
    (_TopDown, "scenario 'line': lesson 'top' must build only on the library and the lessons before it"),
    (_Confused, "scenario 'line': lesson 'bounce': the policy chose 'jump'"),
    (_CoordinatorWithoutTeam, "scenario 'line': lesson 'lead' trains level 1 of a team: team"),
])
def test_broken_scenarios_fail_it_naming_the_scenario_and_what_is_wrong(broken: type, message: str) -> None:
    with pytest.raises(AssertionError, match=message):
        scenario_api_test(broken)


def test_a_scenario_registered_under_another_name_fails_it(monkeypatch: pytest.MonkeyPatch) -> None:
    from hitab.scenarios import registry as scenarios

    monkeypatch.setattr(scenarios, "_SCENARIOS", scenarios._SCENARIOS.copy())
    scenarios.register_scenario("line2", _Misnamed)
    with pytest.raises(AssertionError, match="scenario 'line2': registered as 'line2', it calls itself 'bounce-line'"):
        scenario_api_test("line2")

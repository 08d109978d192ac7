"""hitab scenarios as Gymnasium and PettingZoo environments, checked by those libraries' own tests."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import parallel_api_test, parallel_seed_test
from pettingzoo.test.api_test import api_test
from pettingzoo.utils.conversions import parallel_to_aec

from hitab.errors import DefinitionError
from hitab.scenarios import scenario
from hitab.scenarios.as_envs import ScenarioEnv, ScenarioParallelEnv, default_actions


@pytest.mark.parametrize("name", ["servo", "patrol"])
def test_one_robot_scenario_passes_gymnasium_check_env(name: str) -> None:
    env = gymnasium.make(f"hitab/{name}-v{scenario(name).version}", render_mode="rgb_array").unwrapped
    assert isinstance(env, ScenarioEnv)
    check_env(env, skip_render_check=False)
    obs, _ = env.reset(seed=3)
    assert obs.shape == (len(env.feature_names),) and env.observation_space.contains(obs)
    frame = env.render()
    assert frame is not None and frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8


def test_registered_with_gymnasium_and_runs_the_task() -> None:
    env = gymnasium.make("hitab/servo-v1")
    assert env.unwrapped.action_names == ["turn_left", "goto(ball)", "stop"]
    assert env.unwrapped.feature_names == ["visible(ball)", "distance_to(ball)"]
    obs, _ = env.reset(seed=0)
    # A hand policy through the env: search, approach, stop when close: the scenario's success pays 1.
    total, ended = 0.0, False
    for _ in range(600):
        a = 2 if obs[1] <= 0.4 else 1 if obs[0] else 0
        obs, r, term, trunc, info = env.step(a)
        total += r
        if term or trunc:
            ended = term
            break
    assert ended and total == 1.0, (obs, total, info)


def test_same_seed_same_episode_and_actions_validated() -> None:
    def run(seed: int) -> list[np.ndarray]:
        env = ScenarioEnv("patrol")
        obs, _ = env.reset(seed=seed)
        out = [obs]
        rng = np.random.default_rng(0)
        for _ in range(30):
            obs, *_ = env.step(int(rng.integers(env.action_space.n)))
            out.append(obs)
        return out

    assert all(np.array_equal(a, b) for a, b in zip(run(5), run(5), strict=True))
    env = ScenarioEnv("servo")
    env.reset(seed=0)
    with pytest.raises(DefinitionError, match=r"integer in \[0, 3\)"):
        env.step(7)
    with pytest.raises(DefinitionError, match="ScenarioParallelEnv"):
        ScenarioEnv("patrol-swarm")


def test_actions_atomic_library_and_explicit() -> None:
    s = scenario("servo")
    assert [a.label for a in default_actions(s, s.library(), "atomic")] == [
        "forward", "backward", "turn_left", "turn_right", "stop"]
    env = ScenarioEnv("servo", actions="library")
    assert env.action_names == ["turn_left", "goto(ball)", "stop", "approach_ball", "servo"]
    env.reset(seed=1)
    # The trained (here: oracle) HFA as an option: choosing it again keeps it running to the ball.
    for _ in range(600):
        _, r, term, trunc, _ = env.step(4)
        if term or trunc:
            break
    assert term and r == 1.0
    env = ScenarioEnv("servo", actions=["turn_left", "goto(ball)"], features=["distance_to(ball)"])
    assert env.action_names == ["turn_left", "goto(ball)"] and env.feature_names == ["distance_to(ball)"]
    with pytest.raises(DefinitionError, match="takes 1 target"):
        ScenarioEnv("servo", actions=["goto"])
    with pytest.raises(Exception, match="unknown target"):
        ScenarioEnv("servo", features=["distance_to(moon)"])


@pytest.mark.parametrize("name", ["patrol-swarm", "servo"])
def test_scenario_passes_pettingzoo_parallel_and_seed_tests(name: str) -> None:
    env = ScenarioParallelEnv(name, max_ticks=40)
    assert env.possible_agents == [f"robot_{i}" for i in range(scenario(name).n_agents)]
    parallel_api_test(env, num_cycles=40)
    parallel_seed_test(lambda: ScenarioParallelEnv(name, max_ticks=40), num_cycles=20)


def test_aec_through_pettingzoos_own_conversion() -> None:
    aec = parallel_to_aec(ScenarioParallelEnv("patrol-swarm", max_ticks=30))
    api_test(aec, num_cycles=30)


def test_adapters_exports() -> None:
    import hitab.adapters
    import hitab.scenarios.as_envs
    import hitab.scenarios.envs

    for module in (hitab.adapters, hitab.scenarios.as_envs, hitab.scenarios.envs):
        for name in module.__all__:
            assert hasattr(module, name), f"{module.__name__}.{name}"
    assert {"GymWorld", "ParallelWorld", "Observed", "Action"} <= set(hitab.adapters.__all__)
    assert {"ScenarioEnv", "ScenarioParallelEnv", "register_gymnasium"} <= set(hitab.scenarios.as_envs.__all__)
    assert {"EnvScenario", "SpreadScenario", "env_scenario"} <= set(hitab.scenarios.envs.__all__)

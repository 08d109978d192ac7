"""An env world says how long its env lets an episode run, so a scenario need not ask which kind of world it is."""

from __future__ import annotations

import gymnasium
import numpy as np

from hitab.adapters.worlds import GymWorld


def test_a_gymnasium_world_gives_its_specs_step_limit_and_a_bare_env_none() -> None:
    assert GymWorld("MountainCar-v0").episode_limit == 200
    assert GymWorld("CartPole-v1", copies=2).episode_limit == 500

    class Bare(gymnasium.Env[np.ndarray, np.int64]):
        observation_space = gymnasium.spaces.Box(-1.0, 1.0, (1,))
        action_space = gymnasium.spaces.Discrete(2)

        def reset(self, *, seed: int | None = None, options: dict[str, object] | None = None) -> tuple[np.ndarray, dict[str, object]]:
            super().reset(seed=seed)
            return np.zeros(1, dtype=np.float32), {}

    assert GymWorld(Bare, name="bare").episode_limit is None

"""world_api_test accepts a correct world and catches broken ones; the reference world passes it."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pytest

import hitab.model as m


@pytest.mark.parametrize("n", [1, 3, 40])
def test_line_world_passes(n: int) -> None:
    lib = m.basics("line")
    m.world_api_test(m.LineWorld(n), behaviours=list(lib.basic_behaviours.values()))


def test_noisy_line_world_passes() -> None:
    m.world_api_test(m.LineWorld(5, noise=0.3))


class Unseeded(m.LineWorld):
    """Ignores the seed: two resets give different episodes."""

    def reset(self, seed: int | None = None) -> None:
        super().reset(None)


class WrongShape(m.LineWorld):
    def compute(self, feature: str, agents: np.ndarray, args: Mapping[str, str]) -> np.ndarray:
        return np.zeros(len(agents) + 1)


class NoTickCount(m.LineWorld):
    def apply(self, actions: np.ndarray) -> None:
        super().apply(actions)
        self.tick = 0


class SilentUnknown(m.LineWorld):
    def compute(self, feature: str, agents: np.ndarray, args: Mapping[str, str]) -> np.ndarray:
        if feature not in self.FEATURES:
            return np.zeros(len(agents))
        return super().compute(feature, agents, args)


class AcceptsAnyActions(m.LineWorld):
    def apply(self, actions: np.ndarray) -> None:
        self.tick += 1


@pytest.mark.parametrize(
    ("world", "message"),
    [
        (Unseeded(4), "same seed"),
        (WrongShape(4), "shape"),
        (NoTickCount(4), "tick must count"),
        (SilentUnknown(4), "unknown feature must raise"),
        (AcceptsAnyActions(4), "same seed and actions|wrong shape"),
    ],
)
def test_broken_worlds_are_caught(world: m.World, message: str) -> None:
    with pytest.raises(AssertionError, match=message):
        m.world_api_test(world)

"""world_api_test accepts a correct world and catches broken ones; the reference world passes it."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pytest

import hitab.model as m
from hitab.errors import WorldError
from hitab.model.scene import Marks, Picture, Poses, Scene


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


class SceneMovesWithin(m.LineWorld):
    """Puts what moves in its scene instead of its poses."""

    def scene(self) -> Scene:
        return Scene(self.length, 1.0, (Marks(self.n_agents, x=self.pos, y=np.zeros(self.n_agents)),))


class ShortPoses(m.LineWorld):
    def poses(self) -> Poses:
        return Poses(self.pos[:-1], self.pos[:-1])


class TooFewThings(m.LineWorld):
    def scene(self) -> Scene:
        return Scene(self.length, 1.0, (Marks(3, moving=0),))


class NotAScene(m.LineWorld):
    def scene(self) -> Scene:
        return {"width": 1}  # type: ignore[return-value]


class PictureOfNothing(m.LineWorld):
    def scene(self) -> Scene:
        return Scene(layers=(Picture(),))


@pytest.mark.parametrize(
    ("world", "message"),
    [
        (SceneMovesWithin(4), "scene changed within an episode"),
        (ShortPoses(4), r"poses\(\).x has shape \(3,\), expected \(4,\)"),
        (TooFewThings(4), "moves 3 marks but its poses carry 0 things"),
        (NotAScene(4), "must return a hitab.model.scene.Scene, got dict"),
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


def test_a_scene_with_a_picture_needs_the_picture() -> None:
    with pytest.raises(WorldError, match="PictureOfNothing draws no picture of itself"):
        m.world_api_test(PictureOfNothing(2))


def test_the_default_world_draws_nothing_but_passes() -> None:
    class Plain(m.LineWorld):
        scene = m.World.scene
        poses = m.World.poses

    w = Plain(3)
    m.world_api_test(w)
    assert w.scene().layers == () and w.poses().x.tolist() == [0.0, 0.0, 0.0]

"""``distracted``: the ``visit`` task with ``d`` irrelevant features beside the ones it needs.

The world is ``visit``'s field (``hitab.scenarios.visit``) with three kinds
of distractor, ``d / 4`` of each (``d`` a multiple of 4):

* decoys: objects ``decoy0``, ``decoy1``, ... of kind ``decoy``, placed at
  random like the waypoints; each gives two features, ``distance_to`` and
  ``bearing_to`` it (so decoys are half of the ``d`` features);
* noise: features ``noise0``, ``noise1``, ..., uniform in [0, 1), drawn anew
  every tick from the world's seed;
* lures: features ``lure0``, ``lure1``, ... that are correlated with the
  target during demonstrations and not afterwards. In a world whose seed is
  below ``HELD_OUT`` (every world teaching uses) ``lure{j}`` reads the
  distance to the robot's next waypoint plus Gaussian noise of standard
  deviation ``0.05 (j + 1)`` m; in a held-out world (seed ``HELD_OUT`` on) it
  reads a uniform draw over [0, the field's diagonal), independent of
  everything.

``DistractedVisit(k, d, variant)``: variant ``A`` gives every lesson's HFA
(``goto`` and the task's own) every distractor feature, and so the flat HFA
too, which is derived from them by ``FLAT_RULE``; variant ``B`` leaves each
lesson with the features its HFA declares, and gives the flat HFA (derived
from those, with the ``reached`` count, as ``flat_visit``) every distractor
feature as well.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any, ClassVar

import numpy as np

from hitab.errors import DefinitionError
from hitab.model.features import Feature, FeatureKind, FeatureUse
from hitab.model.hfa import HFA
from hitab.model.library import Library
from hitab.scenarios.base import Lesson
from hitab.scenarios.visit import ROBOT, VisitArena, VisitScenario, visit_basics
from hitab.world.arena import ObjectSpec

__all__ = ["DS", "HELD_OUT", "VARIANTS", "DistractedVisit", "DistractorArena", "distractor_features",
           "distractor_uses"]

DS = (0, 4, 16, 64)
"""The numbers of distractor features the experiment asks about."""
VARIANTS = ("A", "B")
HELD_OUT = 50_000_000
"""Worlds seeded from here on are held out: lures there carry no information (``measure.HELD_OUT``)."""


def _check(d: int) -> int:
    if isinstance(d, bool) or not isinstance(d, int) or d < 0 or d % 4 or d > 64:
        raise DefinitionError(f"the number of distractor features must be a multiple of 4 from 0 to 64. Got d={d!r}.")
    return d


class DistractorArena(VisitArena):
    """``visit``'s field with decoy objects and the ``noise{j}`` and ``lure{j}`` features (``n`` of each)."""

    def __init__(self, *args: Any, n: int, **kwargs: Any) -> None:
        self.n_distractors = int(n)
        self._extra = (*(f"noise{j}" for j in range(n)), *(f"lure{j}" for j in range(n)))
        super().__init__(*args, **kwargs)

    def feature_names(self) -> list[str]:
        return [*super().feature_names(), *self._extra]

    def feature_parameters(self, feature: str) -> tuple[str, ...]:
        return () if feature in self._extra else super().feature_parameters(feature)

    def compute(self, feature: str, agents: np.ndarray, args: Any) -> np.ndarray:
        agents = np.asarray(agents, dtype=np.int64)
        if feature not in self._extra:
            return super().compute(feature, agents, args)
        if feature.startswith("noise"):
            j = int(feature[5:])
            rng = np.random.default_rng([self._noise_key, int(self.tick), 1, j])
            return rng.uniform(0.0, 1.0, self.n_agents)[agents]
        j = int(feature[4:])  # a lure
        rng = np.random.default_rng([self._noise_key, int(self.tick), 2, j])
        if self.seed is not None and int(self.seed) >= HELD_OUT:
            return rng.uniform(0.0, self.far, self.n_agents)[agents]
        k = len(self.order)
        nxt = np.minimum(self.reached, k - 1)
        pos = self.obj_pos[self.copy_of, nxt]
        dist = np.hypot(pos[:, 0] - self.x, pos[:, 1] - self.y)
        return (dist + rng.normal(0.0, 0.05 * (j + 1), self.n_agents))[agents]


def distractor_features(d: int) -> tuple[Feature, ...]:
    """The library's definitions of the ``noise`` and ``lure`` features for ``d`` distractors."""
    n = _check(d) // 4
    return (*(Feature(f"noise{j}", FeatureKind.CONTINUOUS, doc="Uniform noise, drawn anew every tick.")
              for j in range(n)),
            *(Feature(f"lure{j}", FeatureKind.CONTINUOUS,
                      doc="Near the distance to the next waypoint while teaching; noise in held-out worlds.")
              for j in range(n)))


def distractor_uses(d: int) -> tuple[FeatureUse, ...]:
    """The ``d`` distractor features as an HFA reads them: decoys' distance and bearing, noise, lures."""
    n = _check(d) // 4
    decoys = [FeatureUse(f, {"T": f"decoy{j}"}) for j in range(n) for f in ("distance_to", "bearing_to")]
    return (*decoys, *(FeatureUse(f"noise{j}") for j in range(n)), *(FeatureUse(f"lure{j}") for j in range(n)))


def _with(les: Lesson, extra: tuple[FeatureUse, ...]) -> Lesson:
    h = les.hfa
    return replace(les, hfa=HFA(h.name, h.states, (*h.features, *extra), parameters=h.parameters, doc=h.doc))


class DistractedVisit(VisitScenario):
    """``visit`` with ``d`` distractor features, seen by every HFA (variant A) or by the flat HFA only (B)."""

    name = "distracted"
    description = "Visit k waypoints in order beside d irrelevant features: decoys, noise and lures."
    options: ClassVar[tuple[str, ...]] = ("k", "d", "variant")

    def __init__(self, curriculum: str = "atomic", k: int | str = 2, d: int | str = 0,
                 variant: str = "A") -> None:
        self.d = _check(int(d))
        if variant not in VARIANTS:
            raise DefinitionError(f"scenario 'distracted' has variants {list(VARIANTS)}. Got variant={variant!r}.")
        self.variant = variant
        super().__init__(curriculum, k=k)
        if variant == "A":
            self.curriculum = tuple(_with(les, distractor_uses(self.d)) for les in self.curriculum)
        self.monolithic = self.flat(settle=False)

    def library(self) -> Library:
        lib = visit_basics()
        for f in distractor_features(getattr(self, "d", 0)):
            lib.add_feature(f)
        lib.basics = "visit-atomic"
        return lib

    def make_world(self, seed: int, *, copies: int = 1) -> DistractorArena:
        n = self.d // 4
        order = tuple(f"wp{i}" for i in range(self.k))
        objects = [ObjectSpec(w, "waypoint", radius=0.15) for w in order]
        objects += [ObjectSpec(f"decoy{j}", "decoy", radius=0.15) for j in range(n)]
        return DistractorArena(copies, size=(8.0, 8.0), robots=ROBOT, objects=objects, copies=copies, seed=seed,
                               order=order, n=n)

    def flat(self, *, settle: bool = True) -> Lesson:
        """The flat lesson of this variant, with the demonstrator that settles the oracle's flags (``settle``)."""
        from hitab.scenarios.flat import flat_lesson

        les = flat_lesson(self, settle=settle)
        return _with(les, (FeatureUse("reached"),) if self.variant == "A" else (
            FeatureUse("reached"), *distractor_uses(self.d)))

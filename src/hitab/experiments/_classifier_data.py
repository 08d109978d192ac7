"""What the ``classifiers`` experiment feeds its learners: the grid's axes and its synthetic transition data.

``synthetic(task, n, rng)`` makes the made-up transition data whose structure
is known: ``axis`` (thresholds on a distance and an angle), ``oblique`` (a
hyperplane at an angle to every axis, 5% of labels flipped) and
``sequential`` (``corridor``: a right turn that depends on a light seen three
ticks earlier).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["CLASSIFIERS", "DEMO_SCENARIOS", "HISTORY", "LOOP_SCENARIOS", "SIZES", "TASKS", "TEST_ROWS",
           "WEKA_DATASETS", "corridor", "synthetic"]

CLASSIFIERS = ("c45", "oc1", "hmm", "svm", "knn", "cart", "forest")
HISTORY = 4  # the hmm's default: the current tick and four before it
WEKA_DATASETS = ("breast-cancer", "contact-lenses", "credit-g", "diabetes", "glass", "ionosphere", "iris", "labor",
                 "soybean", "vote")
TASKS = ("axis", "oblique", "sequential")
SIZES = (50, 100, 200, 400, 800, 1600, 3200)
DEMO_SCENARIOS = ("servo", "forage", "patrol", "harvest")
LOOP_SCENARIOS = ("servo", "harvest")
TEST_ROWS = 5000



def synthetic(task: str, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, list[str], list[Any], int | None]:
    """(X with any history blocks, y, kinds of the current block, periods, the stay label or None)."""
    if task == "axis":
        X = np.column_stack([rng.uniform(0, 10, n), rng.uniform(-math.pi, math.pi, n), rng.integers(0, 3, n),
                             rng.integers(0, 2, n)]).astype(float)
        y = np.where(X[:, 0] < 3, 2, np.where(np.cos(X[:, 1]) > 0, 0, 1)).astype(np.int64)
        X[rng.random(n) < 0.05, 0] = np.nan
        return X, y, ["continuous", "toroidal", "categorical", "boolean"], [None, 2 * math.pi, None, None], None
    if task == "oblique":
        X = rng.uniform(-1, 1, (n, 4))
        y = (X @ np.array([1.0, -0.8, 0.6, 0.0]) > 0.2).astype(np.int64)
        flip = rng.random(n) < 0.05
        y = np.where(flip, 1 - y, y)
        return X, y, ["continuous"] * 4, [None] * 4, None
    if task == "sequential":
        return corridor(n, rng)
    raise ValueError(f"unknown synthetic task {task!r}; expected one of {TASKS}")


def corridor(n: int, rng: np.random.Generator, *, every_tick: bool = False) -> tuple[np.ndarray, np.ndarray, list[str], list[Any], int]:
    """Windows (light, junction, a noise reading) of corridor walks: turn left after red, right after green.

    Training data is what a demonstration records: the turn at the junction with the window before
    it, and a "stay" default when the walk starts. With ``every_tick`` it is every decision an agent
    makes at run time (stay until the junction, then the turn): the test set.
    """
    rows: list[np.ndarray] = []
    ys: list[int] = []
    nan = np.full(3, np.nan)
    while len(rows) < n:
        light = int(rng.integers(1, 3))
        t0 = int(rng.integers(2, 5))
        T = t0 + 3
        F = np.zeros((T + 1, 3))
        F[:, 2] = rng.normal(0, 1, T + 1)
        F[t0, 0] = light
        F[T, 1] = 1
        ticks = range(T + 1) if every_tick else (0, T)
        for cur in ticks:
            past = [F[cur - k] if cur - k >= 0 else nan for k in range(1, HISTORY + 1)]
            if not every_tick and cur == 0:
                past = [nan] * HISTORY  # a default example: recorded on entering the state
            rows.append(np.concatenate([F[cur], *past]))
            ys.append((0 if light == 1 else 1) if cur == T else 2)
    return np.array(rows[:n]), np.array(ys[:n], dtype=np.int64), ["categorical", "boolean", "continuous"], [None] * 3, 2

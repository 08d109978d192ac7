"""``babyai-small``: ``babyai``'s question on the part of its grid a shared machine can run in twenty minutes.

The same runs, measure, report and verdict rule as ``babyai``
(``hitab.experiments.babyai``), on GoToRedBallGrey and GoToLocal (the first
level, and the one above it that the library question asks about), the
doubling budgets 8 to 64, bc on 1, 4, 16 and 64 bot episodes, seeds 0-2.
Each point is still judged on 1,000 held-out episodes.
"""

from __future__ import annotations

from typing import Any

from hitab.experiments import babyai
from hitab.experiments.registry import Experiment, Options, register

__all__ = ["BC_DEMOS", "BUDGETS", "EXPERIMENT", "LEVELS", "SEEDS", "configs"]

LEVELS = ("GoToRedBallGrey", "GoToLocal")
"""The levels, in the curriculum's order (GoToLocal's ``library`` run carries GoToRedBallGrey)."""
BUDGETS = (8, 16, 32, 64)
BC_DEMOS = (1, 4, 16, 64)
SEEDS = 3


def configs(options: Options) -> list[dict[str, Any]]:
    """Seed by seed, every level and method (``--quick``: ``babyai``'s quick grid)."""
    if options.quick:
        return babyai.configs(options)
    out = []
    for s in range(options.seeds_or(SEEDS)):
        for level in LEVELS:
            for method in ("scratch", "library", "bc"):
                if method == "library" and level == LEVELS[0]:
                    continue  # the first level has nothing below it: its library run is its scratch run
                out.append({"level": level, "method": method, "seed": s, "budgets": list(BUDGETS),
                            "bc_demos": list(BC_DEMOS), "episodes": 1000, "worlds": 10,
                            "below": list(LEVELS[:LEVELS.index(level)]) if method == "library" else []})
    return out


EXPERIMENT = register(Experiment(
    name="babyai-small",
    description="babyai on GoToRedBallGrey and GoToLocal, budgets 8-64, bc on 1-64 bot episodes, seeds 0-2: the "
                "examples and demonstrations hitab needs to stay at 99% on 1,000 held-out episodes, from scratch "
                "and with the library of the level below, against behaviour cloning over the same features.",
    configs=configs, run=babyai.run, report=babyai.report, rule=babyai.RULE))

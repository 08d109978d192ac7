"""``task-scaling-v2``: ``task-scaling``'s grid, measure and verdict rule, run again on the teaching as it now is.

``task-scaling``'s records (``docs/experiments/task-scaling/``) were made on
teaching code from before corrections were shown through, and its run
stopped at 20 of its 36 runs. This is the same experiment (``hitab.
experiments.task_scaling``, whose ``configs`` and ``run`` make every record
here) on the teaching protocol as it now is, under its own name so both
stay.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hitab.experiments import task_scaling as v1
from hitab.experiments.registry import Experiment, register

__all__ = ["EXPERIMENT", "RULE", "report"]

RULE = v1.RULE.replace(
    "the scripted `Demonstrator` with the teaching protocol's defaults;",
    "the scripted `Demonstrator` with the teaching protocol's defaults as they are now (corrections of the HFA\n"
    "  taught shown through);", 1)
"""``task-scaling``'s rules, but for the teaching they are read on."""


def report(records: list[dict[str, Any]], out: Path) -> dict[str, Any]:
    """``task-scaling``'s report and summary, headed and ruled as v2."""
    return v1.report(records, out, title="Task scaling v2", rule=RULE)


EXPERIMENT = register(Experiment(
    name="task-scaling-v2",
    description="task-scaling (visit k = 1, 2, 4, 8 waypoints from atoms; examples until success stays at 95% of "
                "the composed oracle's per k and method, the growth exponent with its bootstrap interval) run again "
                "on the teaching protocol as it now is.",
    configs=v1.configs, run=v1.run, report=report, rule=RULE))

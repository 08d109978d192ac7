"""``sample-efficiency-v4-patrol``: ``sample-efficiency-v4`` on patrol.

The same configs, runs, measure, report and verdict rule as
``sample-efficiency-v4`` (``hitab.experiments.sample_efficiency_v4``), on
patrol alone: a patrol seed teaches its hierarchy once for
``hierarchical`` and once per budget for ``share``, and its held-out
episodes run up to 3,000 ticks, so it has its own run and seeds.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

from hitab.experiments import sample_efficiency_v2 as v2
from hitab.experiments import sample_efficiency_v4 as v4
from hitab.experiments.registry import Experiment, Options, register
from hitab.scenarios.flat import FLAT_RULE

__all__ = ["EXPERIMENT", "SEEDS", "configs", "report"]

SEEDS = 3
"""Patrol seeds in the registered run (``--seeds N`` for more)."""


def configs(options: Options) -> list[dict[str, Any]]:
    """v4's patrol configs, seeds 0..SEEDS-1 (``--quick``: v4's quick grid, which is servo's)."""
    if options.quick:
        return v4.configs(options)
    # v2's ``--seeds N`` sets every scenario's seeds: here N is patrol's alone
    return v2.configs(replace(options, seeds=None), {"patrol": options.seeds_or(SEEDS)})


def report(records: list[dict[str, Any]], out: Path) -> dict[str, Any]:
    """v4's report and summary, headed as the patrol run."""
    return v4.report_as(records, out, "Sample efficiency v4, patrol")


EXPERIMENT = register(Experiment(
    name="sample-efficiency-v4-patrol",
    description="sample-efficiency-v4 on patrol: the same measure, methods and verdict rule, on the teaching "
                "protocol as it now is.",
    configs=configs, run=v2.run, report=report, rule=v4.RULE + "\n- " + FLAT_RULE))

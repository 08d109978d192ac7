"""``unlearning-v4``: ``unlearning-v3``'s measures on the judge that takes out only what made the decision.

The protocol is registered in ``docs/experiments/PROTOCOLS.md``. What is
measured, and how, is ``unlearning-v2``'s (:mod:`hitab.experiments.unlearning_v2`:
one run per decision or per teaching, the same records, the same report);
what changes is the judge (a removal must be what made the decision: without
it the other examples, before any correction, already choose the corrected
state) and the grid:

- **per decision**, seeds 5 to 14, which no diagnosis of the judge looked at
  (``unlearning-v3``'s records are seeds 3 and 4; the rules were revised on
  them and on reruns of seeds 0 and 1);
- **in the loop**, servo, harvest and patrol with wrong keys and the novice
  model, seeds 0 to 4, on the demonstrator's default teaching protocol as it
  is at the teaching freeze (corrections shown through), in seed order so
  that a run stopped for time leaves whole seeds (see ``RULE``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hitab.experiments import unlearning_v2 as v2
from hitab.experiments import unlearning_v3 as v3
from hitab.experiments.registry import Experiment, Options, register

__all__ = ["EXPERIMENT", "configs", "report", "run"]

DECISION_SEEDS = tuple(range(5, 15))  # consecutive: --seeds N runs 5, 6, ..., N + 4
"""Per decision: never looked at while the judge's rules were revised (seeds 0, 1, 3, 4 and 99 were)."""
LOOP_SEEDS = (0, 1, 2, 3, 4)
LOOP_SCENARIOS = v2.SCENARIOS
LOOP_ERRORS = v2.ERRORS
LOOP_EPISODES = 30

RULE = """\
Registered in docs/experiments/PROTOCOLS.md before any run. The measures, the baselines' rules and the report are
unlearning-v2's, on the judge as committed with this experiment's section: what is taken out must be what made
the decision (mistakes go only when a refit without them and without the new correction chooses the corrected
state; a legitimate exception goes on a second correction only when the demonstrations without it, no correction
among them, choose what the corrections say); every other rule is unlearning-v3's.
Grid: per decision iris, wine, breast cancer, diabetes, glass, ionosphere x training sets of 10% and 25% (OC1: 10%
only) x 0% and 10% of the labels flipped x C4.5, OC1, k-NN x seeds 5 to 14 (never looked at: the rules were
revised on seeds 0, 1, 3 and 4); in the loop servo, harvest, patrol x wrong-keys, novice x with and without
unlearning x seeds 0 to 4, on the demonstrator's default teaching protocol at the teaching freeze (corrections
shown through), success on 30 fresh episodes, run seed by seed after the per-decision part. Sized from the
processor time of one run of each kind measured before registration (a per-decision seed 12 s; loop runs 3-36 s)
to be committed within 35 minutes of one process under nice on the shared machine; a run not finished by then is
stopped and reported with the runs it has."""


def configs(options: Options) -> list[dict[str, Any]]:
    """``unlearning-v2``'s per-decision grid on fresh seeds; its loop on the default protocol, seed by seed."""
    return v3.grid(options, DECISION_SEEDS, LOOP_SEEDS, LOOP_SCENARIOS, LOOP_ERRORS, LOOP_EPISODES)


def run(config: dict[str, Any]) -> dict[str, Any]:
    """One run of either part: ``unlearning-v2``'s (a loop config says its protocol)."""
    return v2.run(config)


def report(records: list[dict[str, Any]], out: Path) -> dict[str, Any]:
    """``unlearning-v2``'s report of these records."""
    return v2.report_titled(records, out, "Unlearning v4: only what made the decision is taken out, per decision "
                                          "and in the loop on the default teaching protocol")


EXPERIMENT = register(Experiment(
    name="unlearning-v4",
    description=("Unlearning per decision (unlearning-v2's measure on fresh seeds) and in the loop on the default "
                 "teaching protocol (servo, harvest, patrol with wrong keys and the novice model, with and without "
                 "unlearning), on the judge that takes out only what made the decision."),
    configs=configs, run=run, report=report, rule=RULE,
), replace=True)

"""The runtime computes what it computed when the traces were recorded: every state of every agent, every tick.

Each run of ``traces.runs()`` (servo, patrol and forage: every lesson and the
task with the learned libraries, the oracle, a runtime driven as a teaching
session drives it; the learned L4 swarm under its coordinators) is traced and
its digest compared with ``data/traces/digests.json``. A change to the
runtime that is meant to be faster only must leave every digest as it is.
"""

from __future__ import annotations

import pytest
from traces import recorded, runs

_RUNS = dict(runs())


def test_every_run_is_recorded() -> None:
    assert sorted(recorded()) == sorted(_RUNS)


@pytest.mark.parametrize("name", sorted(_RUNS))
def test_trace_is_unchanged(name: str) -> None:
    assert _RUNS[name]() == recorded()[name], (
        f"the trace of {name} changed: the runtime no longer computes the same states, flags, actions or events"
    )

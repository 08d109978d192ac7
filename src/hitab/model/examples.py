"""Examples: what a demonstration leaves behind, one row per observed choice."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from enum import Enum

__all__ = ["Example", "ExampleKind", "ExampleStatus", "Mode", "history_columns"]


def history_columns(columns: Sequence[str], ticks: int) -> list[str]:
    """The names under which an example keeps past feature values: ``"col@-1"`` is ``col`` one tick before."""
    return [f"{c}@-{k}" for k in range(1, ticks + 1) for c in columns]


class ExampleKind(str, Enum):
    """Why an example exists."""

    DEMONSTRATION = "demonstration"
    """The demonstrator moved the trained agent from one state to another in training mode."""
    CORRECTION = "correction"
    """The demonstrator corrected the agent while it was testing."""
    DEFAULT = "default"
    """⟨S', f, S'⟩ recorded beside a transition ⟨S, f, S'⟩: keep doing the new thing here."""


class Mode(str, Enum):
    """Who drives the trained agent's top level (and so who chose each recorded tick's state)."""

    TRAINING = "training"
    """The demonstrator chooses its states; every choice is an example."""
    TESTING = "testing"
    """The learned HFA runs on its own."""


class ExampleStatus(str, Enum):
    """Whether an example takes part in learning. Nothing is ever destroyed."""

    ACTIVE = "active"
    UNDONE = "undone"
    DELETED = "deleted"
    UNLEARNED = "unlearned"


@dataclass(frozen=True, slots=True)
class Example:
    """⟨from-state, feature values, to-state⟩ with its provenance.

    ``features`` maps feature column names (as the HFA names them, e.g.
    ``"distance_to(ball)"``) to their values; a missing value is NaN. Keeping
    names with the values lets an HFA gain or lose a feature without
    invalidating the examples it already has.
    """

    hfa: str
    from_state: str
    to_state: str
    features: Mapping[str, float]
    kind: ExampleKind = ExampleKind.DEMONSTRATION
    agent: int = 0
    tick: int = 0
    episode: int = 0
    pair: int | None = None
    """Examples recorded together (a transition and its default) share a pair id."""
    created: float = 0.0
    """Unix time at which the example was made."""
    status: ExampleStatus = ExampleStatus.ACTIVE
    id: int | None = field(default=None, compare=False)
    lesson: str | None = None
    """The HFA under test when this example was recorded, when it is another one: a correction made in a
    sub-HFA at fault while its parent was tested (None: recorded while teaching ``hfa`` itself)."""

    @property
    def taught_in(self) -> str:
        """The lesson this example was recorded in: ``lesson``, or ``hfa`` itself."""
        return self.lesson or self.hfa

    def vector(self, names: Sequence[str]) -> list[float]:
        """The feature values in the order ``names``, NaN where this example lacks one."""
        return [float(self.features.get(n, math.nan)) for n in names]

    @property
    def is_default(self) -> bool:
        return self.kind is ExampleKind.DEFAULT

    def with_status(self, status: ExampleStatus) -> Example:
        return replace(self, status=status)

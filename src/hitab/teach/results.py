"""What teaching took: the scripted demonstrator's running totals, and each lesson's result."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Any

__all__ = ["LessonResult", "Stop", "Tally"]


@dataclass
class Tally:
    """The demonstrator's running totals over every lesson taught so far."""

    examples: int = 0
    """Demonstrations and corrections recorded (default examples not counted)."""
    ticks: int = 0
    """Ticks watched, training and testing (a person's time: 10 ticks a second)."""
    presses: int = 0
    """Keys pressed: state keys (wrong ones included) and the switches to testing."""


class Stop(str, Enum):
    """Why a lesson ended."""

    GOOD_ENOUGH = "good-enough"
    """Its stopping rule held: ``checks`` check episodes in a row succeeded (or, classic: needed no correction)."""
    OUT_OF_BUDGET = "out-of-budget"
    """It spent what it could spend; it is used as it is."""
    OUT_OF_ROUNDS = "out-of-rounds"
    """Its test-and-correct rounds ran out first; it is used as it is."""


@dataclass
class LessonResult:
    """What teaching one HFA took."""

    hfa: str
    demonstrations: int = 0
    corrections: int = 0
    defaults: int = 0
    rounds: int = 0
    episodes: int = 0
    learned: bool = False
    mistakes: int = 0
    missed: int = 0
    ticks: int = 0
    presses: int = 0
    seconds: float = 0.0
    stopped: Stop | None = None
    """Why its lesson ended."""
    checks_passed: int = 0
    """Check episodes that succeeded (its own lesson's and its checks again)."""
    corrections_in_context: int = 0
    """Corrections recorded in this HFA while a parent was tested (counted in ``corrections`` too)."""
    allowance: int = 0
    """The examples its lesson could spend (``budget``, or the share rule)."""
    spent: int = 0
    """The examples recorded while its lesson was taught, in any HFA (corrections at fault included)."""
    dropped: int = 0
    """Late corrections that landed where they changed nothing: in a sub-behaviour that had stopped, or asking
    for the state the agent was in and staying in."""
    rechecks: list[dict[str, Any]] = field(default_factory=list)
    """Each time it was checked again where a parent enters it: after which lesson, how it ended."""
    _start: int = field(default=0, repr=False)

    @property
    def examples(self) -> int:
        """Demonstrated transitions and corrections (default examples not counted)."""
        return self.demonstrations + self.corrections

    def as_dict(self) -> dict[str, Any]:
        return {
            "examples": self.examples, "demonstrations": self.demonstrations, "corrections": self.corrections,
            "default_examples": self.defaults, "rounds": self.rounds, "episodes": self.episodes,
            "learned": self.learned, "mistakes": self.mistakes, "missed": self.missed, "ticks": self.ticks,
            "presses": self.presses, "seconds": round(self.seconds, 3),
            "stopped": None if self.stopped is None else self.stopped.value, "checks_passed": self.checks_passed,
            "corrections_in_context": self.corrections_in_context, "allowance": self.allowance, "spent": self.spent,
            "dropped": self.dropped, "rechecks": [dict(r) for r in self.rechecks],
        }

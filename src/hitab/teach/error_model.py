"""How a scripted demonstrator errs as people do: late presses, wrong keys, mistakes let go.

Used by :class:`hitab.teach.demonstrator.Demonstrator` (its ``errors``), for
experiments on noise and unlearning. The default errs never;
``ErrorModel.named("novice")`` is the setting experiments use for a new user.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

__all__ = ["NOVICE", "ErrorModel"]


@dataclass(frozen=True)
class ErrorModel:
    """How a simulated demonstrator errs; the default errs never.

    ``delay``: each press comes ``d`` ticks after the moment it was needed,
    ``d`` drawn uniformly from ``delay[0]..delay[1]`` (inclusive) per press:
    the key meant then is pressed then, whatever the agent does by that time
    (a reaction under way is not taken back; a demonstration of the state the
    agent is already in changes nothing and is not recorded, and so, while
    testing, does a late correction asking for the state the agent is in and
    about to stay in, unless the ``Demonstrator``'s ``late_stays``, as in
    ``CLASSIC``), and nothing new is noticed while a press is on its way. ``wrong_key``: the
    probability that a press hits the key of another state (never ``start``,
    the current state or the right one). ``missed``: the probability that a
    mistake of the agent seen while testing is let go: it is not corrected
    until the agent or the wanted state changes.
    """

    delay: tuple[int, int] = (0, 0)
    wrong_key: float = 0.0
    missed: float = 0.0

    def __post_init__(self) -> None:
        lo, hi = self.delay
        if not (isinstance(lo, int) and isinstance(hi, int)) or lo < 0 or hi < lo:
            raise ValueError(f"an ErrorModel's delay must be two ticks 0 <= lo <= hi. Got {self.delay!r}.")
        for name in ("wrong_key", "missed"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"an ErrorModel's {name!r} must be a probability in [0, 1]. Got {v!r}.")

    @property
    def errs(self) -> bool:
        return self != ErrorModel()

    @classmethod
    def named(cls, name: str) -> ErrorModel:
        """``"none"`` or ``"novice"``."""
        known = {"none": cls(), "novice": NOVICE}
        if name not in known:
            raise ValueError(f"unknown error model {name!r}; known: {sorted(known)}")
        return known[name]

    def as_dict(self) -> dict[str, Any]:
        return {"delay": list(self.delay), "wrong_key": self.wrong_key, "missed": self.missed}


NOVICE = ErrorModel(delay=(2, 8), wrong_key=0.05, missed=0.1)
"""A new user: presses 0.2-0.8 s late at 10 ticks/s, one press in 20 on a wrong key, one mistake in 10 let go."""

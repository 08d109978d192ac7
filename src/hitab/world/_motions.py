"""The atomic motions every simulated robot of hitab has: ``forward``, ``turn_left``, ``turn_right``, ``stop``.

Each is a fixed share of the full speed (``v``) and of the full turn rate
(``w``, positive to the left). A world gives them its own action format:
it subclasses ``Motion`` with a ``tick`` and calls :func:`motions` on it.
"""

from __future__ import annotations

from typing import ClassVar, TypeVar

from hitab.model.behaviours import Behaviour

__all__ = ["Motion", "motions"]


class Motion(Behaviour):
    """A constant motion: ``v`` of the full speed, ``w`` of the full turn rate."""

    v: ClassVar[float] = 0.0
    w: ClassVar[float] = 0.0


_M = TypeVar("_M", bound=Motion)

_MOTIONS = (  # class, behaviour name, doc, v, w
    ("Forward", "forward", "Drive straight ahead at full speed.", 1.0, 0.0),
    ("TurnLeft", "turn_left", "Turn left on the spot.", 0.0, 1.0),
    ("TurnRight", "turn_right", "Turn right on the spot.", 0.0, -1.0),
    ("Stop", "stop", "Stand still.", 0.0, 0.0),
)


def motions(base: type[_M]) -> tuple[type[_M], type[_M], type[_M], type[_M]]:
    """``forward``, ``turn_left``, ``turn_right`` and ``stop`` as subclasses of a world's ``base``."""
    made = [
        type(cls, (base,), {"__module__": base.__module__, "__qualname__": cls, "__doc__": doc, "name": name,
                            "doc": doc, "v": v, "w": w})
        for cls, name, doc, v, w in _MOTIONS
    ]
    return made[0], made[1], made[2], made[3]

"""BabyAI's missions read as hitab bindings: the targets they name and the grammar of their steps.

A target is an object description as BabyAI's missions say it, written
``[colour_]type`` or ``location([colour_]type)`` (``red_ball``, ``ball``,
``left(blue_door)``); a mission is parsed into its steps (``parse_mission``),
each a verb with the targets its parameters take, so that ``mission(T)``
(``hitab.adapters.babyai.BabyAIWorld``) can name the object a step's
parameter names in this episode. A mission outside the grammar is refused
with its text.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass

from hitab.errors import WorldError

__all__ = ["COLOURS", "KINDS", "LOCATIONS", "MAX_STEPS", "MISSION_SELECTOR", "MISSION_TARGETS", "TARGETS", "Mission",
           "Step", "parse_mission", "parse_target", "target_name"]

COLOURS = ("red", "green", "blue", "purple", "yellow", "grey")
KINDS = ("ball", "box", "key", "door", "object")
LOCATIONS = ("left", "right", "front", "behind")
MAX_STEPS = 4
"""The most steps a BabyAI mission has (two pairs joined by ', then' or 'after you', as in GoToSeq)."""
MISSION_TARGETS = ("mission(T)", "mission(D)", "mission(A)", "mission(B)",
                   *(f"mission{k}({p})" for k in range(2, MAX_STEPS + 1) for p in "TDAB"))
"""The selectors of the objects the episode's mission names, one per parameter of its verbs: ``mission(T)`` of
its first step, ``mission2(T)`` … ``mission4(T)`` of its later steps (in the order they are to be done)."""
MISSION_SELECTOR = re.compile(r"mission(\d?)\(([TDAB])\)")


def target_name(colour: str | None, kind: str, loc: str | None = None) -> str:
    """The target naming a description: ``red_ball``, ``ball``, ``left(blue_door)``."""
    desc = (f"{colour}_" if colour else "") + kind
    return f"{loc}({desc})" if loc else desc


def parse_target(name: str) -> tuple[str | None, str, str | None]:
    """(colour or None, type, location or None) of a target name; WorldError for another name."""
    m = re.fullmatch(r"(?:([a-z]+)\()?(?:([a-z]+)_)?([a-z]+)(\))?", name)
    if m is None or bool(m.group(1)) != bool(m.group(4)) or (m.group(1) and m.group(1) not in LOCATIONS) or (
            m.group(2) and m.group(2) not in COLOURS) or m.group(3) not in KINDS:
        raise WorldError(f"unknown BabyAI target {name!r}: a target is [colour_]type or location([colour_]type), "
                         f"colours {list(COLOURS)}, types {list(KINDS)}, locations {list(LOCATIONS)} "
                         f"(e.g. red_ball, left(door))")
    return m.group(2), m.group(3), m.group(1)


TARGETS = tuple(target_name(c, k, loc) for loc in (None, *LOCATIONS) for c in (None, *COLOURS) for k in KINDS)
"""Every target name a world knows: each description, with and without a colour and a location."""


@dataclass(frozen=True)
class Step:
    """One instruction of a mission: its verb (``goto``, ``pickup``, ``open``, ``put_next``) and its targets."""

    verb: str
    bindings: Mapping[str, str]


@dataclass(frozen=True)
class Mission:
    """A mission parsed: its text and its steps in the order they are to be done."""

    text: str
    steps: tuple[Step, ...]

    @property
    def bindings(self) -> dict[str, str]:
        """The targets of its first step by parameter (``{"T": "red_ball"}``): what ``mission(T)`` names."""
        return dict(self.steps[0].bindings)

    def target(self, step: int, parameter: str) -> str | None:
        """What parameter ``parameter`` of step ``step`` (from 1) names; None past its steps or its verb's parameters."""
        return self.steps[step - 1].bindings.get(parameter) if 1 <= step <= len(self.steps) else None

    def only(self, verbs: tuple[str, ...], what: str) -> Mission:
        """Itself, when every step's verb is one of ``verbs``; else WorldError naming the mission and ``what`` reads it."""
        bad = [s.verb for s in self.steps if s.verb not in verbs]
        if bad or len(self.steps) > MAX_STEPS:
            raise WorldError(f"BabyAI mission {self.text!r} is not one {what} can do: its steps are "
                             f"{[s.verb for s in self.steps]}; it does {list(verbs)}, at most {MAX_STEPS} steps")
        return self


_LOC_WORDS = {"in front of you": "front", "behind you": "behind", "on your left": "left", "on your right": "right"}
_DESC = re.compile(
    r"(?:the|a) (?:(" + "|".join(COLOURS) + r") )?(" + "|".join(KINDS) + r")"
    r"(?: (" + "|".join(_LOC_WORDS) + r"))?"
)
_VERBS = (
    ("goto", re.compile(r"go to (?P<T>.+)"), ("T",)),
    ("pickup", re.compile(r"pick up (?P<T>.+)"), ("T",)),
    ("open", re.compile(r"open (?P<D>.+)"), ("D",)),
    ("put_next", re.compile(r"put (?P<A>.+?) next to (?P<B>.+)"), ("A", "B")),
)


def _desc(text: str) -> str | None:
    m = _DESC.fullmatch(text)
    if m is None:
        return None
    return target_name(m.group(1), m.group(2), _LOC_WORDS[m.group(3)] if m.group(3) else None)


def _step(text: str) -> Step | None:
    for verb, rx, params in _VERBS:
        m = rx.fullmatch(text)
        if m is None:
            continue
        got = {p: _desc(m.group(p)) for p in params}
        if all(got.values()):
            if verb == "open" and parse_target(str(got["D"]))[1] != "door":
                return None
            return Step(verb, {p: str(v) for p, v in got.items()})
    return None


def _steps(text: str) -> tuple[Step, ...] | None:
    one = _step(text)
    if one is not None:
        return (one,)
    # Sequences, as BabyAI says them: "A, then B" and "A after you B" (B first); "A and B" (either order).
    for sep, flip in ((", then ", False), (" after you ", True), (" and ", False)):
        i = text.find(sep)
        while i >= 0:
            a, b = _steps(text[:i]), _steps(text[i + len(sep):])
            if a is not None and b is not None:
                return (*b, *a) if flip else (*a, *b)
            i = text.find(sep, i + 1)
    return None


def parse_mission(text: str) -> Mission:
    """The mission's steps and their targets; WorldError naming the mission when the grammar does not cover it.

    The grammar is BabyAI's: ``go to D``, ``pick up D``, ``open D`` (a door),
    ``put D next to D``, joined by ``and``, ``, then`` and ``after you``, where
    a description D is ``the|a [colour] type [in front of you|behind you|on
    your left|on your right]``.
    """
    steps = _steps(text.strip())
    if steps is None:
        raise WorldError(f"BabyAI mission {text!r} is not one hitab can read: a mission is 'go to D', 'pick up D', "
                         f"'open D' or 'put D next to D', joined by 'and', ', then' or 'after you'; D is "
                         f"'the|a [colour] type [in front of you|behind you|on your left|on your right]'")
    return Mission(text, steps)

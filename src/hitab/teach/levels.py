"""Corrections at the level at fault: which HFA of the trained agent's stack a correction belongs to, and recording it there.

While an HFA H is tested, the agent's stack runs H's state, the sub-HFA G
that state runs, G's own sub-HFA, and so on. A correction pressed at H's
level may really be G's fault: G raised ``done`` too early (H acted on the
flag), never raised it (H waits for it), or chose the wrong state of its own.
The example then belongs in G — in G's state, with the features as G sees
them there, its parameters bound as the parent binds them, and stored under
G's own column names like every example G was taught with — so that G is
relearned and every HFA that uses G runs the new version.

**The proposal** (:func:`propose_level`). For a key pressed at level 0 the
decision it contradicts is followed down the stack as long as it turns on a
flag raised (or not raised) from below, as ``teach.unlearning.find_fault``
does for one level:

- *raised too early*: the HFA's learned function, at the features it saw,
  would choose the wanted state were the ``done``/``failed`` flag down, and
  the trace shows the sub-HFA entering that flag state: the sub-HFA's move
  into its flag is blamed — it should have stayed where it was, at the
  features it saw then;
- *never raised*: the function would choose the wanted state were the flag
  up: the sub-HFA's current state is blamed for not going to its flag state;
- otherwise the decision of that level is its own: the proposal stops there.

A wrong choice of a sub-HFA's own state (not a flag) does not change the
decision of the level above, so no proposal finds it: a person picks that
level, and the scripted demonstrator judges every level on its own policy.

**Recording** (:func:`record_at`, through ``Session.correct(state, level=L)``).
The example is ⟨the state of the HFA at depth L, the features it sees now →
``state``⟩ with its default example, stored with ``lesson`` = the HFA under
test. When that HFA raised a flag it should not have (it is back in
``start``, and nothing has moved at its level or entered it since), the
example is ⟨the state it left, the features it saw then → ``state``⟩: it
should have stayed (or gone to ``state``) instead. A sub-HFA that started
the wrong way is corrected ``at_start``: ⟨start, the features it chose on →
``state``⟩, as long as it has made that one move only (the features of a
start decided in the very tick its parent entered it are its entry's,
``hitab.teach.entries``). The trained HFA itself can be corrected so too.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from hitab.errors import SessionError
from hitab.model.behaviours import RAISING_FLAGS
from hitab.model.examples import Example, ExampleKind
from hitab.model.library import Library

if TYPE_CHECKING:
    from hitab.teach.session import Session
    from hitab.teach.unlearning import Trace

__all__ = ["LevelProposal", "decides", "propose_level", "raised_here", "record_at", "running_level", "started_here"]


@dataclass(frozen=True)
class LevelProposal:
    """Where a correction should go: the level of the trained agent's stack, its HFA, the state to record."""

    level: int
    """0: the HFA being trained; 1: the sub-HFA its state runs; and so on down."""
    hfa: str
    state: str
    """The state of ``hfa`` the correction should choose (press its key at that level)."""
    kind: str
    """``"own-transition"``, ``"flag-too-early"`` or ``"flag-missing"`` (of the deepest level found)."""
    why: str
    """Why, level by level, in words."""

    def to_json(self) -> dict[str, Any]:
        return {"level": self.level, "hfa": self.hfa, "state": self.state, "kind": self.kind, "why": self.why}


def _columns(library: Library, hfa: str) -> list[str]:
    h = library.hfa(hfa)
    return [fu.column(library.feature(fu.feature).parameters) for fu in h.features]


def decides(library: Library, hfa: str, state: str, features: Mapping[str, float]) -> str:
    """What ``hfa``'s learned function of ``state`` chooses at ``features`` (a state without one stays)."""
    h = library.hfa(hfa)
    fn = h.transitions.get(state)
    if fn is None or h.state(state).behaviour in RAISING_FLAGS:
        return state
    cols = _columns(library, hfa)
    decide = fn.compile(cols, h.state_names, hfa=hfa, state=state)
    width = len(cols) * (1 + int(getattr(fn, "history", 0)))  # past ticks it reads are not known here: NaN
    x = np.full((1, width), np.nan)
    x[0, : len(cols)] = [float(features.get(c, math.nan)) for c in cols]
    return h.state_names[int(decide(x)[0])]


def _flag_columns(library: Library, hfa: str) -> list[str]:
    return [fu.column(()) for fu in library.hfa(hfa).features if library.feature(fu.feature).builtin]


def raised_here(trace: Trace, level: int, library: Library) -> tuple[str, str, dict[str, float], int] | None:
    """(HFA, the state it left, the features it saw then, tick) if the last move at ``level`` entered a flag state.

    Nothing at ``level`` may have moved since, and the level above may not
    have entered it again; otherwise None.
    """
    for t in reversed(trace.ticks):
        for depth, name, old, new in reversed(t.changes):
            if depth == level:
                h = library.hfa(name) if library.is_hfa(name) else None
                if h is None or new not in h.state_names or h.state(new).behaviour not in RAISING_FLAGS:
                    return None
                if len(t.stack) <= level or t.stack[level][0] != name:
                    return None
                return name, old, dict(t.features[level]), t.tick
            if depth == level - 1:
                above = library.hfa(name) if library.is_hfa(name) else None
                if above is not None and new in above.state_names and library.is_hfa(above.state(new).behaviour):
                    return None  # the level above started a sub-HFA again since
    return None


def propose_level(session: Session, wanted: str) -> LevelProposal:
    """The level a correction to ``wanted`` (a state of the trained HFA) belongs to (the module docstring)."""
    lib = session.library
    rt, agent = session.runtime, session.agent
    stack = rt.stack(agent)
    if not stack:
        raise SessionError("the trained agent runs nothing")
    hfa, state = stack[0]
    lib.hfa(hfa).state(wanted)
    features = rt.features(agent, 0)
    level, want, kind = 0, wanted, "own-transition"
    own = f"{hfa}'s own transition from {state} chose otherwise"
    why: list[str] = []
    while True:
        h = lib.hfa(hfa)
        if decides(lib, hfa, state, features) == want:
            if level == 0:
                own = f"{hfa} already chooses {want} from {state} here"
            break
        sub = h.state(state).behaviour
        if not lib.is_hfa(sub):
            break
        step = None
        for col in _flag_columns(lib, hfa):
            up = bool(features.get(col, 0.0))
            if decides(lib, hfa, state, {**features, col: 0.0 if up else 1.0}) != want:
                continue
            g = lib.hfa(sub)
            if up:
                found = raised_here(session.trace, level + 1, lib)
                if found is not None and found[0] == sub:
                    _, old, then, tick = found
                    step = (old, then, old, "flag-too-early",
                            f"{sub} raised {col} at tick {tick} (from {old}); {hfa} would have chosen {want} had it not")
            else:
                flag_states = [s.name for s in g.states if s.behaviour == col]
                if flag_states and len(stack) > level + 1 and stack[level + 1][0] == sub:
                    now = stack[level + 1][1]
                    step = (now, rt.features(agent, level + 1), flag_states[0], "flag-missing",
                            f"{sub} did not raise {col} from {now}; {hfa} would have chosen {want} had it")
            if step is not None:
                break
        if step is None:
            break
        state, features, want, kind = step[0], step[1], step[2], step[3]
        hfa, level = sub, level + 1
        why.append(step[4])
    return LevelProposal(level, hfa, want, kind, "; ".join(why) if level else own)


def started_here(session: Session, level: int) -> tuple[str, dict[str, float], str, int] | None:
    """(HFA, the features it started on, the state it chose, tick) if the HFA at ``level`` has moved once: from start.

    That one move is its start transition. Its features are those the
    trace kept for that tick, or, when its parent entered it within that very
    tick, those its entry kept. None if it has not moved since it (re)started,
    has moved again, or the trace no longer holds the move.
    """
    stack = session.runtime.stack(session.agent)
    if not 0 <= level < len(stack):
        return None
    name, now = stack[level]
    # Only its last run counts: since its parent last entered it, and since it last raised a flag
    # (which sends it back to start).
    entered = [e for e in session.entry_book.of(name) if e.level == level and e.episode == session.episode]
    since = entered[-1].tick if level and entered else -1
    moves = [(t, old, new) for t in session.trace.ticks if t.tick >= since
             for depth, hfa, old, new in t.changes if depth == level and hfa == name]
    flags = {st.name for st in session.library.hfa(name).states if st.behaviour in RAISING_FLAGS}
    last = max((i for i, (_, _, new) in enumerate(moves) if new in flags), default=-1)
    mine = moves[last + 1:]
    if len(mine) != 1 or mine[0][1] != "start" or mine[0][2] != now:
        return None
    t = mine[0][0]
    if len(t.stack) > level and t.stack[level] == (name, "start"):
        return name, dict(t.features[level]), now, t.tick
    if entered and entered[-1].tick == t.tick:  # entered and started within one tick: what its entry saw
        return name, dict(entered[-1].features), now, t.tick
    return None


def record_at(session: Session, lesson: str, state: str, level: int, *,
              at_start: bool = False) -> tuple[list[Example], bool]:
    """Record ``state`` as a correction of the HFA at ``level`` of the trained agent's stack (>= 1, or 0 ``at_start``).

    With ``at_start`` the correction is of how that HFA started (its first
    move, from ``start``, on the features it saw as it was entered): it must
    not have moved again since. Returns the examples recorded and whether the
    HFA at that level still runs where the example's decision was made (so
    that it can be moved to ``state`` now).
    """
    lib = session.library
    rt, agent = session.runtime, session.agent
    stack = rt.stack(agent)
    now = stack[level] if level < len(stack) else None
    if at_start:
        started = started_here(session, level)
        if started is None:
            raise SessionError(f"the HFA at level {level} has not just started: it has moved more than once since "
                               "it started, or not at all; correct it where it is now")
        lib.hfa(started[0]).state(state)
        return _record(session, lesson, started[0], "start", started[1], state), True
    raised = raised_here(session.trace, level, lib)
    target = raised[0] if raised is not None else now[0] if now is not None else None
    if target is None:
        raise SessionError(f"nothing runs at level {level} below {stack[0][0]!r} now: the agent runs "
                           f"{[n for n, _ in stack]}")
    g = lib.hfa(target)
    g.state(state)  # unknown state: DefinitionError naming the HFA
    going = g.state(state).behaviour
    if raised is not None and going not in RAISING_FLAGS and (now is None or (now[0] == target and now[1] == "start")):
        from_state, features, live = raised[1], raised[2], False
    elif now is not None:
        from_state, features, live = now[1], rt.features(agent, level), True
    else:  # pragma: no cover - raised is None and now is None was refused above
        raise SessionError(f"nothing runs at level {level}")
    return _record(session, lesson, target, from_state, features, state), live


def _record(session: Session, lesson: str, target: str, from_state: str, features: dict[str, float],
            state: str) -> list[Example]:
    """⟨from_state, features → state⟩ in ``target`` from ``lesson``, with its default example."""
    lib = session.library
    rt, agent = session.runtime, session.agent
    going = lib.hfa(target).state(state).behaviour
    base: dict[str, Any] = {"hfa": target, "agent": agent, "tick": rt.tick, "episode": session.episode,
                            "lesson": lesson}
    rows = [Example(from_state=from_state, to_state=state, features=features, kind=ExampleKind.CORRECTION, **base)]
    if state != from_state and going not in RAISING_FLAGS:
        after = {**features, **dict.fromkeys(_flag_columns(lib, target), 0.0)}
        rows.append(Example(from_state=state, to_state=state, features=after, kind=ExampleKind.DEFAULT, **base))
    return session.project.add_examples(rows)


def running_level(stack: Sequence[tuple[str, str]], hfa: str) -> int | None:
    """The depth at which ``hfa`` runs in ``stack`` (None if it does not)."""
    for d, (name, _) in enumerate(stack):
        if name == hfa:
            return d
    return None

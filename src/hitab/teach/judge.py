"""How the scripted demonstrator judges what the agent is about to do: each level of its stack against its lesson's policy.

This is rules 1 and 2 of :class:`~hitab.teach.demonstrator.Demonstrator`
seen from one tick: :meth:`Judge.disagreement` finds the first level, from
the top, about to decide otherwise than its own lesson's policy (a
:class:`Seen`, with whether it is urgent and whether correcting it fails a
check episode); :meth:`Judge.went_wrong` says whether the agent is about to
do what must be stopped at once (a flag raised wrongly, or trouble). With ``patience`` the policy is followed
along (:class:`Follow`): it is asked from the state it would have each level
in by now, had it made every move since that level started, and
:meth:`Judge.advance` makes its moves after each tick. The demonstrator
decides when to press (patience, its error model) and where.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from hitab.model.behaviours import RAISING_FLAGS, Flag
from hitab.model.runtime import Runtime
from hitab.scenarios.base import Lesson, PolicyView
from hitab.teach.levels import started_here
from hitab.teach.session import Session

__all__ = ["Follow", "Ghost", "Judge", "Seen"]


@dataclass(frozen=True)
class Seen:
    """A disagreement between a level of the agent's stack and its lesson's policy, about to happen."""

    level: int
    hfa: str
    state: str
    nxt: str
    want: str
    urgent: bool
    """Corrected at once, whatever the patience."""
    failure: bool
    """A correction of it fails the check episode."""
    at_start: bool = False
    """The mistake is how the sub-behaviour started (its start transition, when its parent entered it)."""

    @property
    def key(self) -> tuple[int, str]:
        return (self.level, self.hfa)

    @property
    def seen(self) -> tuple[int, str, str, str, str]:
        return (self.level, self.hfa, self.state, self.nxt, self.want)


@dataclass
class Ghost:
    """Where the policy would have one level of the stack: the state it would be in, for one run of an HFA."""

    hfa: str
    run: Any
    """Which run of it: the episode for the top level, the tick its parent last entered it below."""
    state: str



@dataclass
class Follow:
    """Where the policy would have each level of the stack, followed tick after tick through one episode."""

    ghosts: dict[int, Ghost] = field(default_factory=dict)
    """Per level of the stack, where the policy would have it."""
    wants: dict[int, tuple[str, str]] = field(default_factory=dict)
    """Per level, the HFA and the move its policy wants at this tick."""


@dataclass(frozen=True)
class Judge:
    """Judges the trained agent's stack against ``lessons``' policies (by HFA name): rules 1 and 2."""

    lessons: Mapping[str, Lesson]
    patience: int
    """0: the policy is asked from where the agent is (the first experiments' rule); else it is followed along."""
    at_fault: bool
    """Every level is judged (else only the HFA taught)."""

    def went_wrong(self, rt: Runtime, world: Any, agent: int, lesson: Lesson, library: Any) -> str | None:
        """What the agent is about to do that must be stopped at once: ``"flag"`` (a flag raised wrongly) or
        ``"trouble"`` (the world reports it in trouble); None: nothing.

        Every level is judged (with ``at_fault``) as long as the levels above it stay.
        """
        if self.raises_wrongly(rt, world, agent, lesson, library):
            return "flag"
        return "trouble" if bool(world.trouble(np.array([agent]))[0]) else None

    def raises_wrongly(self, rt: Runtime, world: Any, agent: int, lesson: Lesson, library: Any) -> bool:
        """Whether a level of the agent's stack is about to raise ``done``/``failed`` when its policy does not want it."""
        for depth, (name, state) in enumerate(rt.stack(agent)):
            les = lesson if depth == 0 else self.lessons.get(name) if self.at_fault else None
            if les is None or not library.is_hfa(name):
                return False
            nxt = rt.peek(agent, depth)
            assert nxt is not None
            if library.hfa(name).state(nxt).behaviour in RAISING_FLAGS:
                view = PolicyView(hfa=name, state=state, features=rt.features(agent, depth), world=world, agent=agent,
                                  tick=rt.tick)
                if str(les.policy(view)) != nxt:
                    return True
            if nxt != state:
                return False
        return False

    def disagreement(self, session: Session, lesson: Lesson, follow: Follow) -> Seen | None:
        """The first level, from the top, about to decide otherwise than its lesson's policy (None: none is).

        Without ``at_fault`` only the trained HFA is judged.
        """
        state = session.state()
        if self.patience == 0:
            want = self.want(session, lesson)  # from where the agent is: the rule of the first experiments
        else:
            want = self._decision(session, lesson, follow, 0, lesson.hfa.name, state)[0]
        nxt = session.next_state()
        if not self.at_fault:
            return None if want == nxt else self._seen(session, 0, lesson.hfa.name, state, nxt, want)
        top = self._at(session, lesson, 0, state, nxt, want) if want != nxt else None
        below = self.below(session, follow, leaving=nxt != state, judged=top is None)
        return top or below

    def below(self, session: Session, follow: Follow, *, leaving: bool, judged: bool = True) -> Seen | None:
        """The first level below the top about to decide otherwise than its policy, the levels above staying.

        A level that moves (the agent and the policy agreeing) stops every
        level below it, whose decisions then do not count; but a
        sub-behaviour going wrong as its parent gives it up (the target lost)
        is urgent (rule 1), unless it has just raised its flag and so ended:
        it is going wrong when it disagrees with its policy now, or started
        the wrong way since it was entered. Without ``judged`` (a level above
        is already at fault) the levels are only followed, not judged.
        """
        rt, a = session.runtime, session.agent
        stack = rt.stack(a)
        for depth in range(1, len(stack)):
            name, state = stack[depth]
            les = self.lessons.get(name)
            if les is None:
                return None
            if leaving:
                if not judged or rt.flag(a, depth - 1) is not Flag.NONE:
                    return None
                want, nxt = self._decision(session, les, follow, depth, name, state)
                seen = self._started(session, les, depth) or (
                    self._seen(session, depth, name, state, nxt, want) if want != nxt else None)
                if seen is not None:
                    return replace(seen, urgent=True, failure=True)
                continue
            want, nxt = self._decision(session, les, follow, depth, name, state)
            if want != nxt and judged:
                return self._at(session, les, depth, state, nxt, want)
            leaving = nxt != state
        return None

    def _at(self, session: Session, lesson: Lesson, depth: int, state: str, nxt: str, want: str) -> Seen:
        """The disagreement at ``depth``: about how it started when that went wrong, else about now."""
        return self._started(session, lesson, depth) or self._seen(session, depth, lesson.name, state, nxt, want)

    def _started(self, session: Session, lesson: Lesson, depth: int) -> Seen | None:
        """The behaviour at ``depth`` is going wrong because it started the wrong way: that start, or None.

        It has made one move since it started, and its policy, on what it saw
        then, wanted another one: correcting it where it is now would not
        teach its start transition.
        """
        started = started_here(session, depth)
        if started is None:
            return None
        name, features, chose, tick = started
        want = self._first_move(session, lesson, features, tick)
        if want == chose:
            return None
        return replace(self._seen(session, depth, name, "start", chose, want), at_start=True)

    def _first_move(self, session: Session, lesson: Lesson, features: Mapping[str, float], tick: int) -> str:
        view = PolicyView(hfa=lesson.name, state="start", features=features, world=session.world,
                          agent=session.agent, tick=tick)
        return str(lesson.policy(view))

    def _decision(self, session: Session, lesson: Lesson, follow: Follow, depth: int, name: str,
                  state: str) -> tuple[str, str]:
        """What the policy wants next and what the agent is about to choose at ``depth`` of the stack.

        With ``patience`` the policy decides from where it would have the
        level by now (``Ghost``), not from where the agent is: an agent that
        moved into a wrong state from which the policy would simply stay is
        still seen to be wrong. The policy's choice is kept to follow it
        after the tick (``advance``).
        """
        rt, a = session.runtime, session.agent
        at = state if self.patience == 0 else self._ghost(session, lesson, follow, depth, name, state)
        features = rt.features(a, depth)

        def policy(frm: str) -> str:
            return str(lesson.policy(PolicyView(hfa=name, state=frm, features=features, world=session.world, agent=a,
                                                tick=rt.tick)))

        nxt = rt.peek(a, depth)
        assert nxt is not None
        want = policy(at)
        if at != state and want != nxt:
            # Wrong from where the policy would be: is it wrong from where the agent is, too? Then it is
            # corrected from there (a full robot loading is told "done", not taken back to where it set out),
            # and the policy goes on from where the agent is.
            here = policy(state)
            if here != nxt:
                want = here
                follow.ghosts[depth].state = state
        follow.wants[depth] = (name, want)
        return want, nxt

    def _ghost(self, session: Session, lesson: Lesson, follow: Follow, depth: int, name: str, state: str) -> str:
        """Where the policy would have the level at ``depth`` now, had it made every move since the level started."""
        if depth == 0:
            run: Any = session.episode
        else:
            entered = [e.tick for e in session.entry_book.of(name) if e.level == depth and e.episode == session.episode]
            run = entered[-1] if entered else None
        g = follow.ghosts.get(depth)
        if g is None or g.hfa != name or g.run != run:
            at = state
            started = started_here(session, depth) if depth and state != "start" else None
            if started is not None:  # it moved in the very tick it was entered: the policy's first move instead
                at = self._first_move(session, lesson, started[1], started[3])
            g = follow.ghosts[depth] = Ghost(name, run, at)
        return g.state

    def advance(self, session: Session, follow: Follow) -> None:
        """After a tick: the policy has made the moves it wanted (a flag sends it back to start)."""
        for depth, (name, want) in follow.wants.items():
            g = follow.ghosts.get(depth)
            if g is not None and g.hfa == name:
                h = session.library.hfa(name)
                g.state = "start" if h.state(want).behaviour in RAISING_FLAGS else want
        follow.wants.clear()

    def _seen(self, session: Session, level: int, hfa: str, state: str, nxt: str, want: str) -> Seen:
        """A disagreement, with how urgent it is and whether correcting it fails the check (rules 1 and 3)."""
        h = session.library.hfa(hfa)
        raising = h.state(nxt).behaviour in RAISING_FLAGS
        raised_for = h.state(want).behaviour in RAISING_FLAGS
        trouble = bool(session.world.trouble(np.array([session.agent]))[0]) if session.level == 0 else False
        return Seen(level, hfa, state, nxt, want, urgent=raising or trouble, failure=raising or raised_for or trouble)


    def want(self, session: Session, lesson: Lesson) -> str:
        """What ``lesson``'s policy chooses from where the trained agent is."""
        rt, a = session.runtime, session.agent
        view = PolicyView(hfa=lesson.hfa.name, state=session.state(), features=rt.features(a), world=session.world,
                          agent=a, tick=rt.tick)
        return str(lesson.policy(view))

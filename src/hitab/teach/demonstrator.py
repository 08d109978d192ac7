"""Scripted demonstrators: teach a scenario's curriculum through ``Session`` exactly as a person would.

A demonstrator knows the task's correct policy. In training mode it chooses
a state whenever its policy says the behaviour should change; then it
switches to testing, watches, and corrects the agent whenever the agent's
state differs from its own choice; it stops when the agent needs no
correction for ``clean_episodes`` episodes in a row or when its budget of
examples is spent.

An ``ErrorModel`` makes it err as people do, for experiments on noise and
unlearning: presses come a few ticks late (a delay drawn per press), a
press now and then hits another state's key, and some mistakes of the
agent go uncorrected. Every draw comes from the demonstrator's own seeded
generator, so the same seed gives the same presses. The default makes no
error; ``ErrorModel.named("novice")`` is the setting experiments use for a
new user.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from hitab.model.examples import ExampleKind
from hitab.scenarios.base import Lesson, PolicyView, Scenario
from hitab.teach.session import Mode, Session

__all__ = ["NOVICE", "Demonstrator", "ErrorModel", "LessonResult", "Tally"]


@dataclass(frozen=True)
class ErrorModel:
    """How a simulated demonstrator errs; the default errs never.

    ``delay``: each press comes ``d`` ticks after the moment it was needed,
    ``d`` drawn uniformly from ``delay[0]..delay[1]`` (inclusive) per press:
    the key meant then is pressed then, whatever the agent does by that time
    (a reaction under way is not taken back; a demonstration of the state the
    agent is already in changes nothing and is not recorded), and nothing
    new is noticed while a press is on its way. ``wrong_key``: the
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


@dataclass
class Tally:
    """The demonstrator's running totals over every lesson taught so far."""

    examples: int = 0
    """Demonstrations and corrections recorded (default examples not counted)."""
    ticks: int = 0
    """Ticks watched, training and testing (a person's time: 10 ticks a second)."""
    presses: int = 0
    """Keys pressed: state keys (wrong ones included) and the switches to testing."""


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
        }


@dataclass
class Demonstrator:
    """Teaches ``scenario``'s curriculum through a ``Session``.

    ``budget`` caps the examples (transitions and corrections) per HFA and
    ``total_budget`` (None: no cap) over every lesson together: once it is
    spent, teaching stops and the lessons not reached stay untaught;
    ``rounds`` caps test-and-correct rounds; ``train_episodes`` are
    demonstrated before the first test; ``mistakes`` is the probability that
    a choice is deliberately wrong (the same as ``errors.wrong_key``; give one
    or the other); ``errors`` is the ``ErrorModel``; ``clean_episodes`` is how many testing
    episodes in a row must pass without a correction to finish a lesson;
    ``linger`` is how many ticks it keeps watching (and correcting) after a
    testing episode's task is over, since what the agent does next matters too (a
    robot that stays evading after the boss has left would not be noticed
    if the episode ended the moment the boss was gone). ``on_example`` is
    called with the running ``Tally`` after every example recorded. With
    ``unlearn`` every correction also unlearns the examples it finds to be
    mistakes (``Session.correct(..., unlearn=True)``).
    """

    scenario: Scenario
    seed: int = 0
    budget: int = 400
    rounds: int = 30
    train_episodes: int = 2
    clean_episodes: int = 3
    linger: int = 20
    mistakes: float = 0.0
    monolithic: bool = False
    progress: Callable[[str], None] | None = None
    errors: ErrorModel = field(default_factory=ErrorModel)
    total_budget: int | None = None
    on_example: Callable[[Tally], None] | None = None
    unlearn: bool = False

    def __post_init__(self) -> None:
        for name in ("budget", "rounds", "clean_episodes"):
            if getattr(self, name) < 1:
                raise ValueError(f"the Demonstrator's {name!r} must be at least 1. Got {getattr(self, name)!r}.")
        for name in ("train_episodes", "linger"):
            if getattr(self, name) < 0:
                raise ValueError(f"the Demonstrator's {name!r} must be >= 0. Got {getattr(self, name)!r}.")
        if not 0.0 <= self.mistakes <= 1.0:
            raise ValueError(f"the Demonstrator's mistake rate must be in [0, 1]. Got {self.mistakes!r}.")
        if not isinstance(self.errors, ErrorModel):
            raise ValueError(f"the Demonstrator's errors must be an ErrorModel. Got {self.errors!r}.")
        if self.mistakes:
            if self.errors.wrong_key:
                raise ValueError("give the Demonstrator a mistake rate or an ErrorModel's wrong_key, not both")
            self.errors = replace(self.errors, wrong_key=self.mistakes)
        if self.total_budget is not None and self.total_budget < 1:
            raise ValueError(f"the Demonstrator's 'total_budget' must be at least 1. Got {self.total_budget!r}.")
        self.tally = Tally()
        self.rng = np.random.default_rng(self.seed)
        self._episode_seed = self.seed * 100_003

    def lessons(self) -> Sequence[Lesson]:
        return (self.scenario.monolithic,) if self.monolithic else tuple(self.scenario.curriculum)

    def _next_seed(self) -> int:
        self._episode_seed += 1
        return self._episode_seed

    def teach(self, session: Session) -> list[LessonResult]:
        """Teach every lesson bottom-up; each trained HFA is saved to the library.

        With a ``total_budget``, the lessons not reached before it is spent are
        not started (they are absent from the result and the library).
        """
        out = []
        for lesson in self.lessons():
            if self.total_budget is not None and self.tally.examples >= self.total_budget:
                break
            out.append(self.teach_lesson(session, lesson))
        return out

    def _view(self, session: Session, lesson: Lesson) -> PolicyView:
        rt = session.runtime
        a = session.agent
        return PolicyView(
            hfa=lesson.hfa.name, state=session.state(), features=rt.features(a), world=session.world, agent=a,
            tick=rt.tick,
        )

    def _want(self, session: Session, lesson: Lesson) -> str:
        return str(lesson.policy(self._view(session, lesson)))

    def _press(self, session: Session, lesson: Lesson, want: str, result: LessonResult) -> str:
        """The key actually pressed when the demonstrator means ``want`` (a wrong one now and then)."""
        result.presses += 1
        self.tally.presses += 1
        if self.errors.wrong_key and want != session.state() and self.rng.random() < self.errors.wrong_key:
            others = [s for s in lesson.hfa.state_names if s not in (want, session.state(), "start")]
            if others:
                result.mistakes += 1
                return str(self.rng.choice(others))
        return want

    def _delay(self) -> int:
        lo, hi = self.errors.delay
        return lo if lo == hi else int(self.rng.integers(lo, hi + 1))

    def _recorded(self, result: LessonResult, n: int = 1) -> None:
        self.tally.examples += n
        if self.on_example is not None:
            self.on_example(self.tally)

    def _spent(self, result: LessonResult) -> bool:
        if self.total_budget is not None and self.tally.examples >= self.total_budget:
            return True
        return result.demonstrations + result.corrections >= self.budget

    def _count(self, session: Session, name: str, result: LessonResult) -> None:
        exs = session.project.examples(name)
        result.demonstrations = sum(e.kind is ExampleKind.DEMONSTRATION for e in exs)
        result.corrections = sum(e.kind is ExampleKind.CORRECTION for e in exs)
        result.defaults = sum(e.kind is ExampleKind.DEFAULT for e in exs)

    def teach_lesson(self, session: Session, lesson: Lesson) -> LessonResult:
        t0 = time.perf_counter()
        h = lesson.hfa
        result = LessonResult(h.name)
        # A lesson for coordinators says which level of the team it trains (0: the world's agents).
        level = lesson.level
        if level or session.level:
            session.select(level, lesson.agent)
        session.stop_training()
        self._new_episode(session, lesson)  # the lesson's own world, before its targets are bound
        if h.name in session.library:
            session.train(h.name, lesson.bindings)
        else:
            session.new_hfa(h.name, h.states, h.features, parameters=h.parameters, bindings=lesson.bindings, doc=h.doc)
        spent = lambda: result.demonstrations + result.corrections  # noqa: E731
        for episode in range(self.train_episodes):
            if self._spent(result):
                break
            if episode:
                self._new_episode(session, lesson)
            session.training()
            result.episodes += 1
            pending: tuple[int, str] | None = None  # a press on its way: the tick it lands, the key meant
            for _ in range(lesson.episode_ticks):
                want = self._want(session, lesson)
                if pending is None and want != session.state():
                    pending = (session.runtime.tick + self._delay(), want)
                if pending is not None and session.runtime.tick >= pending[0]:
                    key, pending = pending[1], None
                    if key != session.state():  # the key of the state it is in changes nothing
                        recorded = session.choose(self._press(session, lesson, key, result))
                        if recorded[0].kind is ExampleKind.DEMONSTRATION:
                            result.demonstrations += 1
                            self._recorded(result)
                        if self._spent(result):
                            break
                session.step()
                self._watched(result)
                if self._finished(session, lesson):
                    break
        clean_run = 0
        while result.rounds < self.rounds and not self._spent(result):
            result.rounds += 1
            self._new_episode(session, lesson)
            self._test(session, result)
            result.episodes += 1
            corrected = False
            over = -1  # ticks watched since the task was over
            fix: tuple[int, str] | None = None  # a correction on its way: the tick it lands, the key meant
            let_go: tuple[str, str, str] | None = None  # a mistake the demonstrator did not notice
            for _ in range(lesson.episode_ticks):
                # Watch what the agent is about to do and correct it before it goes wrong,
                # so the correction carries the features the agent decided on.
                want = self._want(session, lesson)
                nxt = session.next_state()
                if fix is None:
                    if want == nxt:
                        let_go = None
                    else:
                        seen = (session.state(), nxt, want)
                        if seen != let_go:
                            let_go = None
                            if self.errors.missed and self.rng.random() < self.errors.missed:
                                let_go = seen
                                result.missed += 1
                            else:
                                fix = (session.runtime.tick + self._delay(), want)
                if fix is not None and session.runtime.tick >= fix[0]:
                    key, fix = fix[1], None
                    session.correct(self._press(session, lesson, key, result), unlearn=self.unlearn)
                    result.corrections += 1
                    self._recorded(result)
                    corrected = True
                    self._test(session, result)
                    if self._spent(result):
                        break
                session.step()
                self._watched(result)
                over = over + 1 if over >= 0 or self._finished(session, lesson) else -1
                if over >= self.linger:
                    break
            clean_run = 0 if corrected else clean_run + 1
            if self.progress:
                self.progress(f"{h.name}: round {result.rounds}, {spent()} examples, {'clean' if not corrected else 'corrected'}")
            if clean_run >= self.clean_episodes:
                result.learned = True
                break
        if session.mode is not Mode.TESTING:
            session.testing()
        session.save()
        session.stop_training()
        self._count(session, h.name, result)
        result.seconds = time.perf_counter() - t0
        return result

    def _test(self, session: Session, result: LessonResult) -> None:
        """Press T: learn what changed and let the agent run on its own."""
        session.testing()
        result.presses += 1
        self.tally.presses += 1

    def _watched(self, result: LessonResult) -> None:
        result.ticks += 1
        self.tally.ticks += 1

    def _new_episode(self, session: Session, lesson: Lesson) -> None:
        seed = self._next_seed()
        make = lesson.make_world or self.scenario.make_world
        session.use_world(make(seed), seed=seed)

    def _finished(self, session: Session, lesson: Lesson) -> bool:
        """Whether this episode of the lesson is over: the whole task is, or the lesson succeeded."""
        whole = lesson is self.scenario.monolithic or (
            self.scenario.curriculum and lesson is self.scenario.curriculum[-1]
        )
        if whole:
            return bool(self.scenario.step_done(session.world))
        ok = lesson.success
        return bool(ok is not None and ok(session.world, session.agents_runtime, session.agent))

"""Scripted demonstrators: teach a scenario's curriculum through ``Session`` exactly as a person would.

A demonstrator knows the task's correct policy. In training mode it chooses
a state whenever its policy says the behaviour should change; then it
switches to testing, watches, and corrects the agent whenever the agent's
state differs from its own choice; it stops when the agent needs no
correction for ``clean_episodes`` episodes in a row or when its budget of
examples is spent. A rate of deliberate mistakes makes it choose a wrong
state now and then, for experiments on noise and unlearning.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from hitab.model.examples import ExampleKind
from hitab.teach.session import Mode, Session

__all__ = ["Demonstrator", "LessonResult"]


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
    seconds: float = 0.0

    @property
    def examples(self) -> int:
        """Demonstrated transitions and corrections (default examples not counted)."""
        return self.demonstrations + self.corrections

    def as_dict(self) -> dict[str, Any]:
        return {
            "examples": self.examples, "demonstrations": self.demonstrations, "corrections": self.corrections,
            "default_examples": self.defaults, "rounds": self.rounds, "episodes": self.episodes,
            "learned": self.learned, "mistakes": self.mistakes, "seconds": round(self.seconds, 3),
        }


@dataclass
class Demonstrator:
    """Teaches ``scenario``'s curriculum through a ``Session``.

    ``budget`` caps the examples (transitions and corrections) per HFA;
    ``rounds`` caps test-and-correct rounds; ``train_episodes`` are
    demonstrated before the first test; ``mistakes`` is the probability that
    a choice is deliberately wrong; ``clean_episodes`` is how many testing
    episodes in a row must pass without a correction to finish a lesson;
    ``linger`` is how many ticks it keeps watching (and correcting) after a
    testing episode's task is over, since what the agent does next matters too (a
    robot that stays evading after the boss has left would not be noticed
    if the episode ended the moment the boss was gone).
    """

    scenario: Any
    seed: int = 0
    budget: int = 400
    rounds: int = 30
    train_episodes: int = 2
    clean_episodes: int = 3
    linger: int = 20
    mistakes: float = 0.0
    monolithic: bool = False
    progress: Callable[[str], None] | None = None

    def __post_init__(self) -> None:
        for name in ("budget", "rounds", "clean_episodes"):
            if getattr(self, name) < 1:
                raise ValueError(f"the Demonstrator's {name!r} must be at least 1. Got {getattr(self, name)!r}.")
        for name in ("train_episodes", "linger"):
            if getattr(self, name) < 0:
                raise ValueError(f"the Demonstrator's {name!r} must be >= 0. Got {getattr(self, name)!r}.")
        if not 0.0 <= self.mistakes <= 1.0:
            raise ValueError(f"the Demonstrator's mistake rate must be in [0, 1]. Got {self.mistakes!r}.")
        self.rng = np.random.default_rng(self.seed)
        self._episode_seed = self.seed * 100_003

    def lessons(self) -> Sequence[Any]:
        return (self.scenario.monolithic,) if self.monolithic else tuple(self.scenario.curriculum)

    def _next_seed(self) -> int:
        self._episode_seed += 1
        return self._episode_seed

    def teach(self, session: Session) -> list[LessonResult]:
        """Teach every lesson bottom-up; each trained HFA is saved to the library."""
        return [self.teach_lesson(session, lesson) for lesson in self.lessons()]

    def _view(self, session: Session, lesson: Any) -> Any:
        from hitab.world.scenarios.base import PolicyView

        rt = session.runtime
        a = session.agent
        return PolicyView(
            hfa=lesson.hfa.name, state=session.state(), features=rt.features(a), world=session.world, agent=a,
            tick=rt.tick,
        )

    def _choice(self, session: Session, lesson: Any, result: LessonResult) -> str:
        want: str = lesson.policy(self._view(session, lesson))
        if self.mistakes and want != session.state() and self.rng.random() < self.mistakes:
            others = [s for s in lesson.hfa.state_names if s not in (want, session.state(), "start")]
            if others:
                result.mistakes += 1
                return str(self.rng.choice(others))
        return want

    def _count(self, session: Session, name: str, result: LessonResult) -> None:
        exs = session.project.examples(name)
        result.demonstrations = sum(e.kind is ExampleKind.DEMONSTRATION for e in exs)
        result.corrections = sum(e.kind is ExampleKind.CORRECTION for e in exs)
        result.defaults = sum(e.kind is ExampleKind.DEFAULT for e in exs)

    def teach_lesson(self, session: Session, lesson: Any) -> LessonResult:
        t0 = time.perf_counter()
        h = lesson.hfa
        result = LessonResult(h.name)
        # A lesson for coordinators says which level of the team it trains (0: the world's agents).
        level = int(getattr(lesson, "level", 0))
        if level or session.level:
            session.select(level, int(getattr(lesson, "agent", 0)))
        session.stop_training()
        self._new_episode(session, lesson)  # the lesson's own world, before its targets are bound
        if h.name in session.library:
            session.train(h.name, lesson.bindings)
        else:
            session.new_hfa(h.name, h.states, h.features, parameters=h.parameters, bindings=lesson.bindings, doc=h.doc)
        spent = lambda: result.demonstrations + result.corrections  # noqa: E731
        for episode in range(self.train_episodes):
            if episode:
                self._new_episode(session, lesson)
            session.training()
            result.episodes += 1
            for _ in range(lesson.episode_ticks):
                want = self._choice(session, lesson, result)
                if want != session.state():
                    recorded = session.choose(want)
                    result.demonstrations += recorded[0].kind is ExampleKind.DEMONSTRATION
                    if spent() >= self.budget:
                        break
                session.step()
                if self._finished(session, lesson):
                    break
        clean_run = 0
        while result.rounds < self.rounds and spent() < self.budget:
            result.rounds += 1
            self._new_episode(session, lesson)
            session.testing()
            result.episodes += 1
            corrected = False
            over = -1  # ticks watched since the task was over
            for _ in range(lesson.episode_ticks):
                # Watch what the agent is about to do and correct it before it goes wrong,
                # so the correction carries the features the agent decided on.
                want = self._choice(session, lesson, result)
                if want != session.next_state():
                    session.correct(want)
                    result.corrections += 1
                    corrected = True
                    session.testing()
                    if spent() >= self.budget:
                        break
                session.step()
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

    def _new_episode(self, session: Session, lesson: Any) -> None:
        seed = self._next_seed()
        make = getattr(lesson, "make_world", None) or self.scenario.make_world
        session.use_world(make(seed), seed=seed)

    def _finished(self, session: Session, lesson: Any) -> bool:
        """Whether this episode of the lesson is over: the whole task is, or the lesson succeeded."""
        whole = lesson is getattr(self.scenario, "monolithic", None) or (
            self.scenario.curriculum and lesson is self.scenario.curriculum[-1]
        )
        if whole:
            return bool(self.scenario.step_done(session.world))
        ok = getattr(lesson, "success", None)
        return bool(ok is not None and ok(session.world, session.agents_runtime, session.agent))

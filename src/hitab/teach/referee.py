"""Running a check episode again from its first tick, and judging it: rule 3 of the scripted demonstrator.

:class:`Referee` runs the behaviour alone from an :class:`EpisodeStart` (the
world as the episode began, the behaviours as they were then), runs the
demonstrator's own policy from the same start, and gives the verdict that
:class:`hitab.teach.demonstrator.Demonstrator`'s docstring writes down.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from hitab.model.runtime import Runtime
from hitab.scenarios.base import Lesson, PolicyView, Scenario, oracle_library
from hitab.teach.judge import Judge

__all__ = ["EpisodeStart", "Referee", "Run"]


@dataclass(frozen=True)
class EpisodeStart:
    """A check episode as it began: enough to run it again, the behaviour left alone."""

    world: Any
    """A snapshot of the world at its first tick."""
    library: Any
    """The behaviours as they were then."""
    seed: int
    """The runtime's seed."""
    bindings: dict[str, str]


@dataclass(frozen=True)
class Run:
    """How one run of a check episode went, left alone: what its verdict rests on (rule 3)."""

    flag: bool
    """A level raised a flag its policy did not want."""
    trouble: int | None
    """The first tick, from the episode's first, the world reported the agent in trouble (None: never)."""
    ok: bool
    """The lesson's success test held at its end."""


class Referee:
    """Runs and judges check episodes of ``scenario``'s lessons (its flat lesson with ``monolithic``)."""

    def __init__(self, scenario: Scenario, judge: Judge, *, monolithic: bool = False) -> None:
        self.scenario = scenario
        self.judge = judge
        self.monolithic = monolithic
        self._oracle: Any = None
        """Every lesson's HFA run by its policy: the demonstrator's own run of a check episode."""

    def verdict(self, run: Run, start: EpisodeStart | None, lesson: Lesson, agent: int) -> bool | None:
        """A check episode's verdict from the behaviour's run, measured against the policy's own (rule 3).

        It succeeds when nothing went wrong. It fails on a flag raised
        wrongly. Otherwise it fails only where the policy, driving every level
        from the same start, does not: a start from which the policy itself
        fails the success test is no check (None), and trouble counts only
        when it comes before the policy's own (an arena's robot that
        touches an obstacle its teacher would have touched sooner has
        done no worse).
        """
        if not run.flag and run.trouble is None and run.ok:
            return True
        if run.flag or start is None:
            return False
        teacher = self.teacher(start, lesson, agent)
        if not teacher.ok:
            return None
        if not run.ok:
            return False
        assert run.trouble is not None
        return teacher.trouble is not None and run.trouble >= teacher.trouble

    def teacher(self, start: EpisodeStart, lesson: Lesson, agent: int) -> Run:
        """The policy's own run of a check episode: every level driven by its lesson's policy, from its start.

        The lesson's HFA is driven by its policy tick by tick, as in training (a flat lesson's policy needs the
        world); the behaviours below run their lessons' policies.
        """
        if self._oracle is None:
            self._oracle = oracle_library(self.scenario, monolithic=False)
            if self.monolithic:
                self._oracle.add(self.scenario.monolithic.hfa)
        return self.run(start, self._oracle, lesson, agent, judge=False, drive=True)

    def alone(self, start: EpisodeStart, lesson: Lesson, agent: int) -> Run:
        """How the behaviour, as it was when the episode began and left alone, does in it (rule 3)."""
        return self.run(start, start.library, lesson, agent, judge=True)

    def run(self, start: EpisodeStart, library: Any, lesson: Lesson, agent: int, *, judge: bool,
            drive: bool = False) -> Run:
        """Run the episode ``start`` began with ``library``'s behaviours.

        ``judge``: watch for flags raised wrongly; ``drive``: the lesson's policy moves its HFA.
        """
        world = start.world.snapshot()
        rt = Runtime(library, world, behaviour="idle", seed=start.seed)
        rt.assign([agent], lesson.name, start.bindings)
        if drive:
            rt.hold([agent])
        trouble: int | None = None
        for tick in range(lesson.episode_ticks):
            if judge and self.judge.raises_wrongly(rt, world, agent, lesson, library):
                return Run(True, trouble, False)
            if trouble is None and bool(world.trouble(np.array([agent]))[0]):
                trouble = tick
            if drive:
                state = rt.state_of(agent, 0)
                want = str(lesson.policy(PolicyView(hfa=lesson.name, state=str(state), features=rt.features(agent),
                                                    world=world, agent=agent, tick=rt.tick)))
                if want != state:
                    rt.switch([agent], want)
            rt.step()
            if self.finished(world, rt, agent, lesson):
                break
        return Run(False, trouble, self.succeeded(world, rt, agent, lesson))

    def whole(self, lesson: Lesson) -> bool:
        """Whether ``lesson`` is the whole task (the top of the curriculum, or the flat lesson)."""
        return lesson is self.scenario.monolithic or bool(
            self.scenario.curriculum and lesson is self.scenario.curriculum[-1])

    def finished(self, world: Any, runtime: Runtime, agent: int, lesson: Lesson) -> bool:
        """Whether an episode of ``lesson`` is over: the whole task is, or the lesson succeeded."""
        if self.whole(lesson):
            return bool(self.scenario.step_done(world))
        ok = lesson.success
        return bool(ok is not None and ok(world, runtime, agent))

    def succeeded(self, world: Any, runtime: Runtime, agent: int, lesson: Lesson) -> bool:
        """The lesson's success test at the end of an episode (the scenario's for the whole task; none: yes)."""
        ok = getattr(self.scenario, "success", None) if self.whole(lesson) else lesson.success
        return True if ok is None else bool(ok(world, runtime, agent))

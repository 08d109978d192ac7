"""``reuse``: five tasks on one field that share ``goto``, ``explore``, ``flee``, ``load`` and ``unload``.

A family for measuring how a behaviour library pays off: each task is taught
bottom-up from atoms (``forward``, ``turn_left``, ``turn_right``) and the
actuators ``load`` and ``unload``, and each task after the first reuses HFAs
an earlier one taught, with the same features and, where a parameter is
bound, other bindings. The field is the harvest arena (8 m x 8 m, no
obstacles, three food sources and a station), with a camera that sees only
3 m (60°), and, in the tasks that have one, a boss who wanders the field
throughout at 0.3 m/s (within ``BOSS_REACH``, 1 m, of it counts as a
violation). The robot carries up to ``CAPACITY`` units. A task whose own
HFA must finish for a later task to reuse it (deposit, search) goes on for
``SETTLE`` ticks after its goal, so that the HFA is seen to raise ``done``.

The lessons (every one in the world of its own task, or a quiet field
without the boss; see ``LESSONS``):

* ``goto(T)``: face T, drive to it, done within 0.5 m (``distance_to(T)``,
  ``bearing_to(T)``), taught with T = ``station``;
* ``deposit``: ``goto(station)``, then ``unload`` until empty; done;
* ``harvest``: ``goto(nearest(food))``, then ``load`` until full; done;
* ``forage``: ``harvest``, ``deposit``, again;
* ``explore``: drive ahead, turn from walls (front and left sonars);
* ``search``: ``explore`` until a food source is in view, then ``harvest``;
  done when full;
* ``flee(T)``: turn from T and drive away, turning from walls first;
* ``guard``: ``explore``; ``flee(boss)`` from when the boss comes within
  ``WARY`` (2 m) until it is ``SAFE`` (3 m) away; success: no violation in
  600 ticks;
* ``safe_forage``: ``forage``, fleeing the boss as ``guard`` does; success:
  two loads deposited without a violation.

The tasks, in the order the library grows (``TASKS``):

====  ===============  ==========================  ===============================
 N    task             new lessons                 reused (taught by an earlier task)
====  ===============  ==========================  ===============================
 1    ``deposit``      goto, deposit               (none)
 2    ``forage``       harvest, forage             goto, deposit
 3    ``search``       explore, search             harvest (and goto inside it)
 4    ``guard``        flee, guard                 explore
 5    ``safe_forage``  safe_forage                 forage, flee (and all below)
====  ===============  ==========================  ===============================

``ReuseScenario(task=N)`` is task N with its whole curriculum (every lesson
it runs, directly or through others, bottom-up), as a from-scratch teaching
sees it; ``new_lessons(N)`` and ``reused_lessons(N)`` split that curriculum
by what the tasks before N taught.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np

from hitab.errors import DefinitionError
from hitab.model.features import FeatureUse
from hitab.model.hfa import HFA, Rules, State
from hitab.model.library import Library
from hitab.model.runtime import Runtime
from hitab.model.world import World
from hitab.scenarios.base import Lesson, RulePolicy, Scenario, raised_done
from hitab.scenarios.harvest import HarvestArena, harvest_atomic_basics
from hitab.world.arena import ObjectSpec, RobotSpec

__all__ = ["BOSS_REACH", "CAPACITY", "GOAL", "LESSONS", "TASKS", "ReuseScenario", "new_lessons", "reuse_arena",
           "reused_lessons"]

CAPACITY = 3
"""Units of food the robot carries when full."""
GOAL = 2 * CAPACITY
"""Units deposited for ``forage`` and ``safe_forage`` (two full loads)."""
BOSS_REACH = 1.0
"""Metres: within this of the boss counts as a violation."""
BOSS_SPEED = 0.3
"""Metres a second the boss wanders at (the robot drives at 0.5)."""
WARY = 2.0
"""Metres: ``guard`` and ``safe_forage`` flee the boss when it comes this close, ..."""
SAFE = 3.0
"""... and go back to what they were doing once it is this far."""
ARRIVE = 0.5
SETTLE = 10
"""Ticks a task whose HFA must finish (deposit, search) goes on after its goal, for its HFA to raise ``done``."""
_ROBOT = RobotSpec(kind="rover", radius=0.25, max_speed=0.5, max_turn=1.5, camera_range=3.0, sonar_range=3.0)


class ReuseArena(HarvestArena):
    """The harvest arena that remembers, per robot, the tick its load last changed (``changed_at``)."""

    def reset(self, seed: int | None = None) -> None:
        super().reset(seed)
        self.changed_at = np.zeros(self.n_agents, dtype=np.int64)

    def apply(self, actions: np.ndarray) -> None:
        before = self.stored.copy()
        super().apply(actions)
        self.changed_at[self.stored != before] = self.tick

    def settled(self) -> np.ndarray:
        """Per robot: its load has not changed for ``SETTLE`` ticks."""
        return np.asarray(self.tick - self.changed_at >= SETTLE)


def reuse_arena(seed: int, *, copies: int = 1, start_stored: int = 0, boss: bool = False) -> ReuseArena:
    """The field: a station, three food sources and, with ``boss``, a boss who wanders the field throughout."""
    objects = [ObjectSpec("station", "station", radius=0.5)]
    objects += [ObjectSpec(f"food{i}", "food", radius=0.4) for i in range(3)]
    if boss:
        objects.append(ObjectSpec("boss", "boss", radius=0.3, motion="wander", speed=BOSS_SPEED, reach=BOSS_REACH))
    return ReuseArena(copies, size=(8.0, 8.0), robots=_ROBOT, objects=objects, copies=copies, seed=seed,
                      start_stored=start_stored, capacity=CAPACITY)


def _world(**kw: Any) -> Callable[..., ReuseArena]:
    return lambda seed, copies=1: reuse_arena(seed, copies=copies, **kw)


_QUIET = _world()
_FULL = _world(start_stored=CAPACITY)
_BOSS = _world(boss=True)


def _deposited(goal: int) -> Callable[[World, Runtime, int], bool]:
    def ok(world: World, runtime: Runtime, agent: int) -> bool:
        assert isinstance(world, ReuseArena)
        return bool(world.deposited[agent] >= goal and world.violations[agent] == 0)
    return ok


def _full(world: World, runtime: Runtime, agent: int) -> bool:
    assert isinstance(world, ReuseArena)
    return bool(world.stored[agent] >= CAPACITY)


def _unharmed(world: World, runtime: Runtime, agent: int) -> bool:
    assert isinstance(world, ReuseArena)
    return bool(world.violations[agent] == 0)


def _lessons() -> dict[str, Lesson]:
    from hitab.scenarios.atomic import explore_lesson, flee_lesson, goto_lesson

    near = ("distance_to(boss)", "<", WARY)
    far = ("distance_to(boss)", ">", SAFE)
    out = {
        "goto": goto_lesson(arrive=ARRIVE, bindings={"T": "station"}, make_world=_QUIET, success=raised_done),
        "deposit": Lesson(
            hfa=HFA("deposit", (State("go", "goto", {"T": "station"}), State("unload", "unload"), State("done", "done")),
                    (FeatureUse("stored"), FeatureUse("done")),
                    doc="Go to the station and unload until empty; done when empty."),
            # Empty, it rests in start: said done once, it does not start over.
            policy=RulePolicy({"start": Rules([(("stored", ">", 0), "go")]), "go": Rules([("done", "unload")]),
                               "unload": Rules([(("stored", "<=", 0), "done")])}),
            episode_ticks=350, success=raised_done, make_world=_FULL),
        "harvest": Lesson(
            hfa=HFA("harvest", (State("go", "goto", {"T": "nearest(food)"}), State("load", "load"),
                                State("done", "done")),
                    (FeatureUse("food_below"), FeatureUse("stored"), FeatureUse("done")),
                    doc="Go to the nearest food source and load until full; done when full."),
            # Entered full (after a flight from the boss), it is done at once.
            policy=RulePolicy({"start": Rules([(("stored", ">=", CAPACITY), "done")], otherwise="go"),
                               "go": Rules([("done", "load")]),
                               "load": Rules([(("stored", ">=", CAPACITY), "done"), (("food_below", "==", 0), "go")])}),
            episode_ticks=500, success=raised_done, make_world=_QUIET),
        "forage": Lesson(
            hfa=HFA("forage", (State("harvest", "harvest"), State("deposit", "deposit")), (FeatureUse("done"),),
                    doc="Harvest, then deposit, and again."),
            policy=RulePolicy({"start": Rules([], otherwise="harvest"), "harvest": Rules([("done", "deposit")]),
                               "deposit": Rules([("done", "harvest")])}),
            episode_ticks=1200, success=_deposited(GOAL), make_world=_QUIET),
        "explore": explore_lesson(make_world=_QUIET, episode_ticks=300),
        "search": Lesson(
            hfa=HFA("search", (State("explore", "explore"), State("harvest", "harvest"), State("done", "done")),
                    (FeatureUse("visible", {"T": "nearest(food)"}), FeatureUse("stored"), FeatureUse("done")),
                    doc="Explore until a food source is in view, then harvest; done when full."),
            # Full, it rests in start: said done once, it does not start over.
            policy=RulePolicy({"start": Rules([(("stored", ">=", CAPACITY), "start"),
                                               ("visible(nearest(food))", "harvest")], otherwise="explore"),
                               "explore": Rules([("visible(nearest(food))", "harvest")]),
                               "harvest": Rules([("done", "done")])}),
            episode_ticks=600, success=raised_done, make_world=_QUIET),
        "flee": flee_lesson(bindings={"T": "boss"}, make_world=_BOSS, episode_ticks=300),
        "guard": Lesson(
            hfa=HFA("guard", (State("explore", "explore"), State("flee", "flee", {"T": "boss"})),
                    (FeatureUse("distance_to", {"T": "boss"}),),
                    doc=f"Explore; run from the boss when it comes within {WARY:g} m, until it is {SAFE:g} m away."),
            policy=RulePolicy({"start": Rules([(near, "flee")], otherwise="explore"),
                               "explore": Rules([(near, "flee")]), "flee": Rules([(far, "explore")])}),
            episode_ticks=600, success=_unharmed, make_world=_BOSS),
        "safe_forage": Lesson(
            hfa=HFA("safe_forage", (State("forage", "forage"), State("flee", "flee", {"T": "boss"})),
                    (FeatureUse("distance_to", {"T": "boss"}),),
                    doc=f"Forage; run from the boss when it comes within {WARY:g} m, until it is {SAFE:g} m away."),
            policy=RulePolicy({"start": Rules([(near, "flee")], otherwise="forage"),
                               "forage": Rules([(near, "flee")]), "flee": Rules([(far, "forage")])}),
            episode_ticks=1500, success=_deposited(GOAL), make_world=_BOSS),
    }
    return out


LESSONS: dict[str, Lesson] = _lessons()
"""Every lesson of the family by name; each the same object in every task that runs it."""

TASKS: tuple[str, ...] = ("deposit", "forage", "search", "guard", "safe_forage")
"""Task N (from 1) is the lesson ``TASKS[N - 1]``, taught with every lesson it runs."""

_SUCCESS: dict[str, Callable[[World, Runtime, int], bool]] = {
    "deposit": _deposited(CAPACITY), "forage": _deposited(GOAL), "search": _full,
    "guard": _unharmed,
    "safe_forage": _deposited(GOAL)}
_WORLD: dict[str, Callable[..., ReuseArena]] = {
    "deposit": _FULL, "forage": _QUIET, "search": _QUIET, "guard": _BOSS, "safe_forage": _BOSS}


def _curriculum(task: str) -> tuple[Lesson, ...]:
    """Every lesson ``task`` runs, directly or through others, each after those it runs (then the task)."""
    names = set(LESSONS)
    order: list[str] = []

    def visit(name: str) -> None:
        for s in LESSONS[name].hfa.states:
            if s.behaviour in names and s.behaviour not in order:
                visit(s.behaviour)
        if name not in order:
            order.append(name)

    visit(task)
    return tuple(LESSONS[n] for n in order)


def _check_task(n: int) -> str:
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= len(TASKS):
        raise DefinitionError(f"scenario 'reuse' has tasks 1 to {len(TASKS)}. Got task={n!r}.")
    return TASKS[n - 1]


def new_lessons(n: int) -> tuple[str, ...]:
    """The lessons of task ``n`` that no task before it taught, in teaching order."""
    before = {les.name for k in range(1, n) for les in _curriculum(_check_task(k))}
    return tuple(les.name for les in _curriculum(_check_task(n)) if les.name not in before)


def reused_lessons(n: int) -> tuple[str, ...]:
    """The lessons of task ``n`` that a task before it taught (the library it starts from holds them)."""
    new = set(new_lessons(n))
    return tuple(les.name for les in _curriculum(_check_task(n)) if les.name not in new)


class ReuseScenario(Scenario):
    """Task ``task`` (1 to 5) of the reuse family, with every lesson it runs (see the module docstring)."""

    name = "reuse"
    version = 1
    description = "Five tasks on one field sharing goto, explore, flee, load and unload, taught from atoms."
    n_agents = 1
    curricula = ("atomic",)
    options: ClassVar[tuple[str, ...]] = ("task",)

    def __init__(self, curriculum: str = "atomic", task: int | str = 1) -> None:
        from hitab.scenarios.flat import flat_lesson

        self._take_curriculum(curriculum)
        self.task_number = int(task)
        self.top = _check_task(self.task_number)
        self.curriculum = _curriculum(self.top)
        self.max_ticks = self.curriculum[-1].episode_ticks
        self.monolithic = flat_lesson(self)

    def option_values(self) -> dict[str, str]:
        return {"task": str(self.task_number)}

    def library(self) -> Library:
        lib = harvest_atomic_basics()
        lib.basics = "reuse-atomic"
        return lib

    def make_world(self, seed: int, *, copies: int = 1) -> ReuseArena:
        return _WORLD[self.top](seed, copies=copies)

    def success(self, world: World, runtime: Runtime, agent: int = 0) -> bool:
        return _SUCCESS[self.top](world, runtime, agent)

    def episode_done(self, world: World) -> np.ndarray:
        assert isinstance(world, ReuseArena)
        shape = (world.copies, -1)
        clean = (world.violations == 0).reshape(shape).all(axis=1)
        if self.top == "guard":
            return np.zeros(world.copies, dtype=bool)  # a violation may come until the last tick
        goal = {"deposit": (world.deposited >= CAPACITY) & world.settled(), "forage": world.deposited >= GOAL,
                "search": (world.stored >= CAPACITY) & world.settled(), "safe_forage": world.deposited >= GOAL}[self.top]
        return np.asarray(goal.reshape(shape).all(axis=1) & clean, dtype=bool)

    def step_done(self, world: World) -> bool:
        return bool(self.episode_done(world).all())

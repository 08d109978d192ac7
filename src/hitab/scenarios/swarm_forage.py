"""``swarm-forage``: box foraging at the published scale, thousands of foragers under up to four levels of coordinators.

The task of Sullivan & Luke's swarm hierarchies: foragers on a square field
(``SwarmField``) find boxes, each needing ``k`` foragers attached before it
moves, and bring them to the home base at the centre; a delivered box
reappears elsewhere. The measure is boxes (and their weight, the foragers
they needed) collected over time. Four configurations, ``--hierarchy``:

==========  =========  ========  =========================  ==========================
hierarchy   field      foragers  top coordinators           boxes (count x need)
==========  =========  ========  =========================  ==========================
L1          200 x 200  50        10 at level 1              9 x 5, 1 x 25
L2          200 x 200  50        2 at level 2               9 x 5, 1 x 25
L3          300 x 300  625       5 at level 3               25 x 5, 5 x 25, 1 x 125
L4          500 x 500  3,125     5 at level 4               125 x 5, 25 x 25, 10 x 125, 1 x 625
==========  =========  ========  =========================  ==========================

Every coordinator has five subordinates (one to five at all times: help is
lent by swapping, see ``swarm_logic``). Behaviours, bottom-up, each with
the published handful of features:

* ``goto(X)`` [``direction_to(X)``]: forward, turn left, turn right;
* ``return_with_box`` [``distance_to(nearest_box)``, ``distance_to(home)``,
  ``attached``]: go to the nearest box, grip it, pull it home; done when it
  is delivered;
* ``help(X)`` [``distance_to(X)``, ``can_see_box``]: go to X, then take the
  box there home; done when it is home (or gone);
* ``forage`` [``can_see_box``]: wander until a box is in sight, then take it
  home;
* level 1 ``control_forage`` [``someone_attached``, ``someone_done``]: the
  group forages; once a member holds a box (the group is *called* to it)
  everyone helps with it; when it is home, forage again;
* levels 2-4 ``supervise2``.. [``needs_help``, ``done``]: let the
  children work; when a group below needs help, ``lend``: swap free
  foragers of idle groups into it (directed from above), and give them
  back once the box is home; ``lend`` is done when nobody below needs
  help and nobody is on loan, and the children work again.

The hand-coded swarm (``swarm_baseline``) does the same task with the same
rules written directly in NumPy, no HFA.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from hitab.errors import WorldError
from hitab.model.behaviours import Context, Flag
from hitab.model.features import FeatureKind, FeatureUse
from hitab.model.hfa import HFA, Rules, State
from hitab.model.library import Library
from hitab.model.params import Param
from hitab.model.runtime import Runtime
from hitab.model.world import World
from hitab.scenarios.base import Evaluation, Lesson, RulePolicy, Scenario, TeamLesson, raised_done
from hitab.scenarios.swarm_baseline import run_baseline
from hitab.scenarios.swarm_logic import PER_GROUP, displaced, give_back, help_state, lend
from hitab.scenarios.swarm_task import (
    GRIP_AT,
    HIERARCHIES,
    TURN_AT,
    Hierarchy,
    get_hierarchy,
    group_tops,
    regular_parents,
    swarm_field,
    trace,
)
from hitab.team.aggregates import any_done, any_of, team_feature
from hitab.team.command import TeamBehaviour
from hitab.team.hierarchy import Team
from hitab.world.swarm import SIGHT, SwarmField, swarm_field_basics

__all__ = [
    "HIERARCHIES",
    "MAX_LEVEL",
    "Hierarchy",
    "SwarmForageScenario",
    "check_hierarchy",
    "curriculum",
    "get_hierarchy",
    "group_tops",
    "regular_parents",
    "swarm_field",
    "swarm_forage_basics",
    "swarm_team",
    "top_behaviour",
]

MAX_LEVEL = 4
"""The deepest coordinators the library has behaviours for."""
def swarm_team(agents: Runtime, *, seed: int = 0) -> Team:
    """The hierarchy over a ``SwarmField``'s foragers (``world.levels`` levels of coordinators), wired to the field."""
    world = agents.world
    if not isinstance(world, SwarmField):
        raise WorldError(f"the swarm team needs a SwarmField. Got {type(world).__name__}.")
    team = Team(agents, regular_parents(world.n_agents, world.levels), seed=seed)
    world.set_groups(team.live_parent(0))
    return team


def _parents(team: Team) -> list[np.ndarray]:
    return [team.live_parent(j) for j in range(team.levels - 1)]


def _field(team: Team) -> SwarmField:
    w = team.world
    if not isinstance(w, SwarmField):
        raise WorldError(f"swarm coordinators need a SwarmField below them. Got {type(w).__name__}.")
    return w


def check_hierarchy(team: Team, *, most: int = PER_GROUP) -> None:
    """Raise ``AssertionError`` unless every coordinator of every level has one to ``most`` subordinates."""
    for level in range(1, team.levels):
        sizes = np.bincount(team.live_parent(level - 1), minlength=team.size(level))
        if sizes.min() < 1 or sizes.max() > most:
            bad = np.flatnonzero((sizes < 1) | (sizes > most))[:5]
            raise AssertionError(f"level-{level} coordinators {bad.tolist()} have {sizes[bad].tolist()} subordinates")


# ---------------------------------------------------------------------- coordinators' features and behaviour


def _needs_help(team: Team, level: int, coords: np.ndarray, args: Mapping[str, str]) -> np.ndarray:
    world = _field(team)
    parents = _parents(team)
    h = help_state(world, parents[0], team.size(1))
    tops = group_tops(parents, level)
    hit = np.bincount(tops[h.needy], minlength=team.size(level))
    return (hit[np.asarray(coords, dtype=np.int64)] > 0).astype(float)


def _on_loan(team: Team, level: int, coords: np.ndarray, args: Mapping[str, str]) -> np.ndarray:
    parents = _parents(team)
    tops = group_tops(parents, level)
    n = displaced(parents[0], team.home(0), tops, team.size(level))
    return n[np.asarray(coords, dtype=np.int64)].astype(float)


def _lend_behaviour(level: int) -> type[TeamBehaviour]:
    class Lend(TeamBehaviour):
        """Lend free foragers of idle groups below to the groups below that need help; give them back after."""

        name = f"lend{level}"
        doc = (f"Level {level}: swap free foragers of idle groups into the groups below that need help, "
               "and give them back when the box is home; done when nobody needs help or is on loan.")

        def tick(self, ctx: Context, agents: np.ndarray) -> np.ndarray | None:
            team = ctx.world.team  # type: ignore[attr-defined]
            world = _field(team)
            parents = _parents(team)
            tops = group_tops(parents, type(self).level)

            def swap(a: np.ndarray, b: np.ndarray) -> None:
                team.swap(0, a, b)
                world.invalidate()

            coords = np.asarray(agents, dtype=np.int64)
            home = team.home(0)
            lend(world, parents[0], tops, coords, swap)
            give_back(world, parents[0], home, tops, coords, swap)
            # Done where nobody below needs help and nobody is away from home.
            h = help_state(world, parents[0], len(tops))
            n = team.size(type(self).level)
            busy = np.bincount(tops[h.needy], minlength=n) + displaced(parents[0], home, tops, n)
            idle = coords[busy[coords] == 0]
            if idle.size:
                ctx.raise_flag(idle, Flag.DONE)
            return None

    Lend.level = level
    Lend.__name__ = Lend.__qualname__ = f"Lend{level}"
    return Lend


LEND = {k: _lend_behaviour(k) for k in range(2, MAX_LEVEL + 1)}


def swarm_forage_basics() -> Library:
    """The swarm field's basics and the coordinators' features and behaviours at every level."""
    lib = swarm_field_basics()
    lib.basics = "swarm-forage"
    lib.add_feature(any_of("someone_attached", "holding", doc="Some member holds the box the group is called to."))
    lib.add_feature(any_done("someone_done", doc="Some member's behaviour is done (its box is home)."))
    for k in range(2, MAX_LEVEL + 1):
        lib.add_feature(team_feature(f"needs_help{k}", _needs_help, kind=FeatureKind.BOOLEAN, level=k,
                                     doc="A group below is called to a box that needs more foragers than it has."))
        lib.add_feature(team_feature(f"on_loan{k}", _on_loan, level=k,
                                     doc="Foragers below that are away from their home group."))
        lib.add_behaviour(LEND[k])
    return lib





# ---------------------------------------------------------------------- lessons


def _near_home(world: World, runtime: Runtime, agent: int) -> bool:
    assert isinstance(world, SwarmField)
    return bool(math.hypot(world.x[agent] - world.home[0], world.y[agent] - world.home[1]) < world.home_radius)


def _collected(k: int) -> Any:
    def ok(world: World, runtime: Runtime, agent: int) -> bool:
        assert isinstance(world, SwarmField)
        return world.collected >= k

    return ok


def _delivered(need: int) -> Any:
    def ok(world: World, runtime: Runtime, agent: int) -> bool:
        assert isinstance(world, SwarmField)
        return need in world.delivered_need

    return ok


def _done_and(ok: Any) -> Any:
    """A lesson's success: its HFA raised ``done`` (the episode goes on to show it) and ``ok`` holds."""
    def both(world: World, runtime: Runtime, agent: int) -> bool:
        return raised_done(world, runtime, agent) and bool(ok(world, runtime, agent))

    return both


class _TurnField(SwarmField):
    """``goto``'s lesson field: the forager starts with home well off to one side, left on even seeds, right on odd.

    Each episode then begins with a long turn, and the demonstrator's two training episodes (consecutive
    seeds) show both turns held while the target is far off; after that every turn is a single tick (a turn
    step is wider than ``TURN_AT``), so a side not shown from the start is left to a tie in its state.
    """

    def reset(self, seed: int | None = None) -> None:
        super().reset(seed)
        side = 1.0 if self.seed % 2 == 0 else -1.0
        off = side * self.rng.uniform(0.6, 1.6, self.n_agents)
        toward = np.arctan2(self.home[1] - self.y, self.home[0] - self.x)
        self.heading = (toward - off + math.pi) % (2 * math.pi) - math.pi


def _lesson_field(n: int, size: float, boxes: list[int], *, levels: int, field: type[SwarmField] = SwarmField,
                  **kw: Any) -> Any:
    # Every lesson's field has all the scenario's levels (one coordinator each above the lesson's own
    # level), so the session can select any level in any lesson's world.
    def make(seed: int, copies: int = 1) -> SwarmField:
        if copies != 1:
            raise WorldError("a swarm field holds one episode; run copies as separate fields")
        return field(n, size=size, boxes=boxes, seed=seed, levels=levels, **kw)

    return make


def _supervise_lesson(k: int, levels: int) -> TeamLesson:
    wanted = f"needs_help{k}"
    child = "control_forage" if k == 2 else f"supervise{k - 1}"
    groups = PER_GROUP ** (k - 1)
    # A field just big enough to hold the lesson: one box needing every forager below, two small ones.
    size = {2: 100.0, 3: 130.0, 4: 170.0}[k]
    big = PER_GROUP ** k
    boxes = [big, PER_GROUP, PER_GROUP]
    return TeamLesson(
        hfa=HFA(f"supervise{k}", (
            State("work", child),
            State("lend", f"lend{k}"),
        ), (FeatureUse(wanted), FeatureUse("done")),
            doc=f"Level {k}: let the children work; when a group below needs help, lend it foragers and "
                "give them back after (lend is done when nobody needs help and nobody is on loan)."),
        policy=RulePolicy({
            "start": Rules([], otherwise="work"),
            "work": Rules([(wanted, "lend")]),
            "lend": Rules([("done", "work")]),
        }),
        episode_ticks=2000,
        success=_delivered(big),
        make_world=_lesson_field(groups * PER_GROUP, size, boxes, levels=levels),
        level=k,
    )


def curriculum(levels: int) -> tuple[Lesson, ...]:
    """The lessons for a hierarchy with ``levels`` levels of coordinators, bottom-up."""
    X = Param("X")
    d = "direction_to(X)"
    left, right = (d, ">", TURN_AT), (d, "<", -TURN_AT)
    goto = Lesson(
        hfa=HFA("goto", (State("forward", "forward"), State("left", "turn_left"), State("right", "turn_right")),
                (FeatureUse("direction_to", {"T": X}),), parameters=("X",),
                doc="Head for X: turn toward it when it is off to a side, else go straight."),
        policy=RulePolicy({
            "start": Rules([(left, "left"), (right, "right")], otherwise="forward"),
            "forward": Rules([(left, "left"), (right, "right")]),
            "left": Rules([((d, "<=", TURN_AT), "forward")]),
            "right": Rules([((d, ">=", -TURN_AT), "forward")]),
        }),
        episode_ticks=300,
        bindings={"X": "home"},
        success=_near_home,
        make_world=_lesson_field(1, 120.0, [1], start="anywhere", levels=levels, field=_TurnField),
    )
    dbox, dhome, att = "distance_to(nearest_box)", "distance_to(home)", "attached"
    return_with_box = Lesson(
        hfa=HFA("return_with_box", (
            State("approach", "goto", {"X": "nearest_box"}),
            State("grip", "grip"),
            State("carry", "goto", {"X": "home"}),
            State("done", "done"),
            State("failed", "failed"),
        ), (FeatureUse("distance_to", {"T": "nearest_box"}), FeatureUse("distance_to", {"T": "home"}),
            FeatureUse("attached")),
            doc="Go to the nearest box, grip it and pull it home; done when it is home, failed if no box is in sight."),
        policy=RulePolicy({
            "start": Rules([(att, "carry")], otherwise="approach"),
            "approach": Rules([(att, "carry"), ((dbox, "<", 0), "failed"), ((dbox, "<=", GRIP_AT), "grip")]),
            "grip": Rules([(att, "carry"), ((dbox, ">", GRIP_AT), "approach")]),
            "carry": Rules([({"all": [{"not": {"feature": att}}, {"feature": dhome, "op": "<", "value": 25.0}]},
                             "done"),
                            ({"not": {"feature": att}}, "approach")]),
        }),
        episode_ticks=500,
        success=_done_and(_collected(1)),
        make_world=_lesson_field(1, 120.0, [1, 1], start="near_box", levels=levels),
    )
    dx, see = "distance_to(X)", "can_see_box"
    helpx = Lesson(
        hfa=HFA("help", (
            State("go", "goto", {"X": X}),
            State("collect", "return_with_box"),
            State("done", "done"),
        ), (FeatureUse("distance_to", {"T": X}), FeatureUse("can_see_box"), FeatureUse("done"),
            FeatureUse("failed")), parameters=("X",),
            doc="Go to X, then take the box there home; done when it is home or X is gone."),
        policy=RulePolicy({
            "start": Rules([], otherwise="go"),
            "go": Rules([((dx, "<", 0), "done"),
                         ({"all": [{"feature": see}, {"feature": dx, "op": "<=", "value": SIGHT}]}, "collect")]),
            "collect": Rules([("done", "done"), ("failed", "go")]),
        }),
        episode_ticks=600,
        bindings={"X": "call"},
        success=_done_and(_collected(1)),
        make_world=_lesson_field(1, 120.0, [1] * 6, calls={0: 0}, levels=levels),
    )
    forage = Lesson(
        hfa=HFA("forage", (
            State("search", "wander"),
            State("collect", "return_with_box"),
            State("done", "done"),
        ), (FeatureUse("can_see_box"), FeatureUse("done"), FeatureUse("failed")),
            doc="Wander until a box is in sight, then take it home; done when it is home."),
        policy=RulePolicy({
            "start": Rules([(see, "collect")], otherwise="search"),
            "search": Rules([(see, "collect")]),
            "collect": Rules([("done", "done"), ("failed", "search")]),
        }),
        episode_ticks=800,
        success=_done_and(_collected(1)),
        make_world=_lesson_field(1, 100.0, [1, 1, 1, 1], levels=levels),
    )
    sa, sd = "someone_attached", "someone_done"
    control = TeamLesson(
        hfa=HFA("control_forage", (
            State("forage", "forage"),
            State("help", "help", {"X": "call"}),
        ), (FeatureUse(sa), FeatureUse(sd)),
            doc="The group forages; once a member holds a box, all help with it; when it is home, forage again."),
        policy=RulePolicy({
            "start": Rules([(sa, "help")], otherwise="forage"),
            "forage": Rules([(sa, "help")]),
            "help": Rules([({"all": [{"feature": sd}, {"not": {"feature": sa}}]}, "forage")]),
        }),
        episode_ticks=2000,
        success=_collected(2),
        make_world=_lesson_field(PER_GROUP, 90.0, [PER_GROUP] * 3, levels=levels),
        level=1,
    )
    lessons: list[Lesson] = [goto, return_with_box, helpx, forage, control]
    lessons += [_supervise_lesson(k, levels) for k in range(2, levels + 1)]
    return tuple(lessons)


def top_behaviour(levels: int) -> str:
    return "control_forage" if levels == 1 else f"supervise{levels}"


# ---------------------------------------------------------------------- the scenario


class SwarmForageScenario(Scenario):
    """Box foraging by a swarm under a hierarchy of coordinators: ``hierarchy`` is L1, L2, L3 or L4."""

    name = "swarm-forage"
    version = 1
    options = ("hierarchy",)

    def __init__(self, hierarchy: str = "L1") -> None:
        self.config = get_hierarchy(hierarchy)
        cfg = self.config
        self.hierarchy = cfg.name
        self.description = (
            f"{cfg.foragers} foragers under {cfg.levels} level(s) of coordinators ({cfg.tops} at the top) bring "
            f"boxes needing up to {max(cfg.needs)} foragers home ({cfg.name})."
        )
        self.n_agents = cfg.foragers
        self.max_ticks = cfg.ticks
        self.curriculum = curriculum(cfg.levels)
        self.monolithic = self.curriculum[-1]
        self.no_monolithic = (
            "its top HFA commands coordinators over thousands of foragers, so there is no single flat HFA of "
            "basic behaviours to teach instead; compare with the hand-coded swarm (the demo does)"
        )

    def make_world(self, seed: int, *, copies: int = 1) -> SwarmField:
        if copies != 1:
            raise WorldError("a swarm field holds one episode; run copies as separate fields")
        return swarm_field(self.config, seed)

    def library(self) -> Library:
        return swarm_forage_basics()

    def team(self, agents: Runtime) -> Team:
        return swarm_team(agents)

    def success(self, world: World, runtime: Runtime, agent: int = 0) -> bool:
        """A whole episode has no end state; an episode counts as a success once any box is home."""
        assert isinstance(world, SwarmField)
        return world.collected > 0

    def run(self, library: Library, seed: int, *, ticks: int | None = None, every: int = 50) -> dict[str, Any]:
        """Run the learned swarm for ``ticks`` (default ``max_ticks``): boxes and weight collected every ``every`` ticks."""
        world = self.make_world(seed)
        team = self.team(Runtime(library, world, behaviour="idle", seed=seed))
        top = team.levels - 1
        team.assign(top, np.arange(team.size(top)), top_behaviour(self.config.levels))
        return trace(world, team.step, ticks or self.max_ticks, every)

    def evaluate_library(
        self, library: Library, *, episodes: int = 3, first_seed: int = 0,
        progress: Callable[[int], None] | None = None,
    ) -> Evaluation:
        """``episodes`` seeded runs of the learned swarm; success: it collected at least 90% of the hand-coded swarm's boxes."""
        ok, ticks = [], []
        for i in range(episodes):
            learned = self.run(library, first_seed + i)
            base = run_baseline(self.hierarchy, first_seed + i, ticks=self.max_ticks)
            ok.append(learned["boxes"][-1] >= 0.9 * base["boxes"][-1])
            ticks.append(self.max_ticks)
        return Evaluation(top_behaviour(self.config.levels), tuple(range(first_seed, first_seed + episodes)),
                          tuple(ok), tuple(ticks))

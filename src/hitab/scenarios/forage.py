"""``forage``: fast scouts find heavy boxes, slow pushers carry them home in pairs, under two levels of coordinators.

A 10 m x 10 m room with two obstacles, a home base in a corner and two
boxes lying somewhere. Robots of two kinds share it: two **scouts** (fast,
with a wide camera that sees 8 m) and four **pushers** (slow, short-sighted,
strong). A box moves only while at least ``NEED`` pushers are at it: then it
travels with them, and it is home once it comes within reach of the base,
where it stays. A box is *known* to the team once any robot has seen it.

The team is a hierarchy of three levels. At level 1, three coordinators per
room: the ``pool`` (every robot at first) and one crew per box, whose role
is the box's name (``box0``, ``box1``). At level 2, one coordinator over
the three. Behaviours, bottom-up:

* ``search`` (scouts): wander, and spin away from what is just ahead;
* ``reach(T)`` (pushers): go to T; done when touching it;
* ``explore`` (the pool, a heterogeneous team): scouts run ``search`` while
  pushers wait (``stop``);
* ``crew(B)`` (a crew): wait until it has ``NEED`` pushers, send them to B
  (``reach(B)``), and once enough of them are at B carry it home together
  (``reach(home)``); rest when B is home;
* ``forage`` (level 2): let everyone work (the pool explores, each crew
  works its own box); when a box becomes known and its crew is short of
  pushers, ``recruit(B)``: move the pushers of the pool nearest B into B's
  crew, so the groups change as boxes are found.

Success: both boxes home within ``max_ticks``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any, ClassVar

import numpy as np

from hitab.errors import WorldError
from hitab.model.behaviours import Context, Flag
from hitab.model.features import Feature, FeatureKind, FeatureUse
from hitab.model.hfa import HFA, Rules, State
from hitab.model.library import Library
from hitab.model.params import Param
from hitab.model.runtime import Runtime
from hitab.model.world import World
from hitab.scenarios.base import Evaluation, Lesson, RulePolicy, Scenario, TeamLesson, raised_done
from hitab.team.aggregates import count, global_feature, size, team_feature
from hitab.team.command import TeamBehaviour
from hitab.team.hierarchy import Team
from hitab.world.arena import Arena, ObjectSpec, RobotSpec
from hitab.world.basics import arena_basics

__all__ = ["NEED", "PUSHER", "SCOUT", "ForageArena", "ForageScenario", "Recruit", "forage_arena", "forage_basics"]

NEED = 2
"""Pushers a box needs to move."""
SCOUT = RobotSpec(kind="scout", radius=0.2, max_speed=0.8, max_turn=2.0, fov=2 * math.pi / 3, camera_range=8.0,
                  sonar_range=3.0)
PUSHER = RobotSpec(kind="pusher", radius=0.25, max_speed=0.3, max_turn=1.0, fov=math.pi / 3, camera_range=2.0,
                   sonar_range=2.0)
HOME_AT = (1.2, 1.2)
_CARRY = 0.35
"""Metres beyond touching within which a pusher still holds a box."""
_DELIVER = 0.35
"""Metres beyond touching the base within which a box counts as home."""
_ROLES = ("pool", "box0", "box1")


class ForageArena(Arena):
    """The arena with heavy boxes: a box moves with its pushers while ``need`` of them hold it.

    Adds three features: ``known(T)`` (some robot of the copy has seen T),
    ``at_home(T)`` (box T has been brought home; it stays there, no longer
    moving) and ``boxes_left`` (boxes not yet home in the copy). ``layout`` says
    how a team over this room starts: ``"pool"`` (every robot in the pool)
    or ``"crew"`` (pushers in the first box's crew).
    """

    FEATURES: ClassVar[dict[str, tuple[str, ...]]] = {
        **Arena.FEATURES, "known": ("T",), "at_home": ("T",), "boxes_left": (),
    }

    def __init__(self, n_agents: int, *, need: int = NEED, layout: str = "pool", **kw: Any) -> None:
        if layout not in ("pool", "crew"):
            raise WorldError(f"ForageArena.layout must be 'pool' or 'crew'. Got {layout!r} instead.")
        self.need = int(need)
        self.layout = layout
        super().__init__(n_agents, **kw)

    @property
    def n_boxes(self) -> int:
        """How many boxes each copy holds."""
        return len(self._boxes)

    def reset(self, seed: int | None = None) -> None:
        super().reset(seed)
        self._boxes = [k for k, kind in enumerate(self.object_kinds) if kind == "box"]
        self._home = self.object_names.index("home")
        self.is_pusher = np.array([k == "pusher" for k in self.robot_kinds])
        self.found = np.zeros((self.copies, len(self.object_specs)), dtype=bool)
        self.home = np.zeros((self.copies, len(self.object_specs)), dtype=bool)
        self.boxes_home = np.zeros(self.copies, dtype=np.int64)
        self._see()

    def _see(self) -> None:
        for k in self._boxes:
            seen = self.visible(self.object_names[k])
            self.found[np.unique(self.copy_of[seen]), k] = True

    def compute(self, feature: str, agents: np.ndarray, args: Mapping[str, str]) -> np.ndarray:
        agents = np.asarray(agents, dtype=np.int64)
        if feature == "boxes_left":
            left = len(self._boxes) - self.boxes_home
            return np.asarray(left[self.copy_of[agents]], dtype=float)
        if feature in ("known", "at_home"):
            if "T" not in args:
                raise WorldError(f"feature {feature!r} needs its parameter 'T' bound to a target")
            table = self.found if feature == "known" else self.home
            t = args["T"]
            if t in self.object_names:
                return table[self.copy_of[agents], self.object_names.index(t)].astype(float)
            idx, _ = self.resolve(t)
            k = idx[agents]
            return ((k >= 0) & table[self.copy_of[agents], np.maximum(k, 0)]).astype(float)
        return super().compute(feature, agents, args)

    def apply(self, actions: np.ndarray) -> None:
        x0, y0 = self.x.copy(), self.y.copy()
        super().apply(actions)
        cp = self.copy_of
        for k in self._boxes:
            # Pushers that held the box as they moved carry it toward where they are now.
            bx, by = self.obj_pos[cp, k, 0], self.obj_pos[cp, k, 1]
            hold = self.obj_radius[k] + self.radius + _CARRY
            free = self.present[cp, k] & ~self.home[cp, k]
            held = self.is_pusher & free & ((x0 - bx) ** 2 + (y0 - by) ** 2 <= hold * hold)
            n = np.bincount(cp[held], minlength=self.copies)
            sx = np.bincount(cp[held], weights=self.x[held], minlength=self.copies)
            sy = np.bincount(cp[held], weights=self.y[held], minlength=self.copies)
            moving = np.flatnonzero(n >= self.need)
            if moving.size:
                tx, ty = sx[moving] / n[moving], sy[moving] / n[moving]
                px, py = self.obj_pos[moving, k, 0], self.obj_pos[moving, k, 1]
                dx, dy = tx - px, ty - py
                d = np.sqrt(dx * dx + dy * dy)
                step = np.minimum(d, 0.1) / np.maximum(d, 1e-9)
                self.obj_pos[moving, k, 0] = px + step * dx
                self.obj_pos[moving, k, 1] = py + step * dy
            hx, hy = self.obj_pos[:, self._home, 0], self.obj_pos[:, self._home, 1]
            reach = self.obj_radius[self._home] + self.obj_radius[k] + _DELIVER
            home = self.present[:, k] & ~self.home[:, k] & (
                (self.obj_pos[:, k, 0] - hx) ** 2 + (self.obj_pos[:, k, 1] - hy) ** 2 <= reach * reach)
            if home.any():
                self.home[home, k] = True
                self.boxes_home[home] += 1
        self._cache = {}
        self._see()


def forage_arena(seed: int, *, copies: int = 1, scouts: int = 2, pushers: int = 4, boxes: int = 2,
                 layout: str = "pool") -> ForageArena:
    """The forage room: ``scouts`` then ``pushers`` robots per copy, ``boxes`` boxes, home in a corner."""
    specs = ([SCOUT] * scouts + [PUSHER] * pushers) * copies
    objects = [ObjectSpec("home", "home", radius=0.6, at=HOME_AT, base=True)]
    objects += [ObjectSpec(f"box{i}", "box", radius=0.3) for i in range(boxes)]
    return ForageArena(len(specs), size=(10.0, 10.0), robots=specs, objects=objects, random_obstacles=2,
                       obstacle_radius=(0.3, 0.6), copies=copies, seed=seed, layout=layout)


class Recruit(TeamBehaviour):
    """Move the pool's pushers nearest B into B's crew until it has enough; then done (level 2)."""

    name = "recruit"
    parameters = ("B",)
    doc = "Send the free pushers nearest B to B's crew."
    level = 2

    def start(self, ctx: Context, agents: np.ndarray) -> None:
        team = ctx.world.team  # type: ignore[attr-defined]
        box = ctx.args["B"]
        for top in np.asarray(agents, dtype=np.int64).tolist():
            groups, _ = team.members(2, np.array([top]))
            crew = [g for g in groups.tolist() if team.role_of(1, g) == box]
            pool = [g for g in groups.tolist() if team.role_of(1, g) == "pool"]
            if not crew or not pool:
                continue
            have, _ = team.members(1, np.array(crew[:1]), role="pusher")
            free, _ = team.members(1, np.array(pool), role="pusher")
            want = NEED - len(have)
            if want > 0 and free.size:
                d = team.read(0, "distance_to", {"T": box}, free)
                team.move(0, free[np.argsort(d, kind="stable")[:want]], crew[0])
        ctx.raise_flag(np.asarray(agents, dtype=np.int64), Flag.DONE)


def _crew_size(team: Team, level: int, coords: np.ndarray, args: Mapping[str, str]) -> np.ndarray:
    """For each level-2 coordinator: how many pushers the crew of box B has."""
    out = np.zeros(len(coords))
    for i, top in enumerate(coords.tolist()):
        groups, _ = team.members(2, np.array([top]))
        crew = [g for g in groups.tolist() if team.role_of(1, g) == args["B"]]
        if crew:
            out[i] = len(team.members(1, np.array(crew), role="pusher")[0])
    return out


def forage_basics() -> Library:
    """The arena's basics, the forage room's two features, and the coordinators' features and recruit."""
    lib = arena_basics()
    lib.basics = "forage"
    lib.add_feature(Feature("known", FeatureKind.BOOLEAN, ("T",), doc="Some robot of the team has seen T."))
    lib.add_feature(Feature("at_home", FeatureKind.BOOLEAN, ("T",), doc="Box T has been brought home."))
    lib.add_feature(Feature("boxes_left", FeatureKind.CONTINUOUS, doc="Boxes not yet home."))
    B = Param("B")
    lib.add_feature(count("n_holding", "touching", {"T": B}, role="pusher", doc="Pushers of the crew touching B."))
    lib.add_feature(size("n_pushers", role="pusher", doc="Pushers in the group."))
    lib.add_feature(global_feature("box_home", "at_home", {"T": B}, kind=FeatureKind.BOOLEAN,
                                   doc="B has been brought home."))
    lib.add_feature(size("members", doc="Robots in the group."))
    lib.add_feature(global_feature("box_known", "known", {"T": B}, kind=FeatureKind.BOOLEAN, level=2,
                                   doc="Some robot has seen B."))
    lib.add_feature(team_feature("crew_size", _crew_size, level=2, parameters=("B",),
                                 doc="Pushers in B's crew."))
    lib.add_feature(global_feature("left", "boxes_left", level=2, doc="Boxes not yet home."))
    lib.add_behaviour(Recruit)
    return lib





def _found_one(world: World, runtime: Runtime, agent: int) -> bool:
    assert isinstance(world, ForageArena)
    return bool(world.found[world.copy_of[agent]].any())



def _box0_home(world: World, runtime: Runtime, agent: int) -> bool:
    assert isinstance(world, ForageArena)
    return bool(world.boxes_home[world.copy_of[agent]] >= 1)


def _group_roles(world: ForageArena) -> list[str]:
    return [*_ROLES] * world.copies


class ForageScenario(Scenario):
    """Scouts find boxes; pushers carry them home in pairs; crews form as boxes are found."""

    name = "forage"
    version = 1
    description = "Two scouts and four pushers under two levels of coordinators bring two heavy boxes home."
    n_agents = 6
    max_ticks = 3000

    def __init__(self) -> None:
        T, B = Param("T"), Param("B")
        ahead = "obstacle_ahead"
        search = Lesson(
            hfa=HFA("search", (State("wander", "wander"), State("spin", "turn_left")), (FeatureUse(ahead),),
                    doc="Wander; spin away from what is just ahead."),
            policy=RulePolicy({
                "start": Rules([(ahead, "spin")], otherwise="wander"),
                "wander": Rules([(ahead, "spin")]),
                "spin": Rules([((ahead, "==", 0), "wander")]),
            }),
            episode_ticks=600,
            success=_found_one,
            make_world=lambda seed, copies=1: forage_arena(seed, copies=copies, scouts=1, pushers=0),
        )
        reach = Lesson(
            hfa=HFA("reach", (State("go", "goto", {"T": T}), State("done", "done")), (FeatureUse("done"),),
                    parameters=("T",), doc="Go to T; done when touching it."),
            policy=RulePolicy({"start": Rules([], otherwise="go"), "go": Rules([("done", "done")])}),
            episode_ticks=600,
            bindings={"T": "box0"},
            success=raised_done,
            make_world=lambda seed, copies=1: forage_arena(seed, copies=copies, scouts=0, pushers=1, boxes=1),
        )
        explore = TeamLesson(
            hfa=HFA("explore", (State("scatter", "idle", roles={"scout": "search", "pusher": "stop"}),),
                    (FeatureUse("members"),), doc="Scouts search while pushers wait."),
            policy=RulePolicy({"start": Rules([], otherwise="scatter")}),
            episode_ticks=100,
            level=1,
        )
        hold, pushers, done = "n_holding(B)", "n_pushers", "box_home(B)"
        crew = TeamLesson(
            hfa=HFA("crew", (
                State("wait", "stop"),
                State("gather", "reach", {"T": B}),
                State("carry", "reach", {"T": "home"}),
                State("rest", "stop"),
            ), (FeatureUse("n_holding", {"B": B}), FeatureUse("n_pushers"), FeatureUse("box_home", {"B": B})),
                parameters=("B",),
                doc="Gather enough pushers at B, then carry it home together; rest when it is home."),
            policy=RulePolicy({
                "start": Rules([(done, "rest"), ((pushers, ">=", NEED), "gather")], otherwise="wait"),
                "wait": Rules([(done, "rest"), ((pushers, ">=", NEED), "gather")]),
                "gather": Rules([(done, "rest"), ((hold, ">=", NEED), "carry")]),
                "carry": Rules([(done, "rest"), ((hold, "<", NEED), "gather")]),
            }),
            episode_ticks=1500,
            bindings={"B": "box0"},
            success=_box0_home,
            make_world=lambda seed, copies=1: forage_arena(seed, copies=copies, scouts=0, pushers=NEED, boxes=1,
                                                           layout="crew"),
            level=1,
            agent=1,
        )
        k0, k1 = "box_known(box0)", "box_known(box1)"
        c0, c1 = "crew_size(box0)", "crew_size(box1)"

        def short(known: str, crew: str) -> dict[str, Any]:
            return {"all": [{"feature": known}, {"feature": crew, "op": "<", "value": NEED}]}

        forage = TeamLesson(
            hfa=HFA("forage", (
                State("work", "idle", roles={"pool": "explore", "box0": ("crew", {"B": "box0"}),
                                             "box1": ("crew", {"B": "box1"})}),
                State("recruit0", "recruit", {"B": "box0"}),
                State("recruit1", "recruit", {"B": "box1"}),
            ), (FeatureUse("box_known", {"B": "box0"}), FeatureUse("box_known", {"B": "box1"}),
                FeatureUse("crew_size", {"B": "box0"}), FeatureUse("crew_size", {"B": "box1"}), FeatureUse("done")),
                doc="Everyone works; when a box is found and its crew is short, recruit the nearest pushers."),
            policy=RulePolicy({
                "start": Rules([], otherwise="work"),
                "work": Rules([(short(k0, c0), "recruit0"), (short(k1, c1), "recruit1")]),
                "recruit0": Rules([("done", "work")]),
                "recruit1": Rules([("done", "work")]),
            }),
            episode_ticks=self.max_ticks,
            level=2,
        )
        self.curriculum = (search, reach, explore, crew, forage)
        self.monolithic = forage
        self.no_monolithic = (
            "its top HFA coordinates crews of coordinators and its robots are of two kinds, so there is no "
            "single flat HFA of basic behaviours to teach instead; compare hierarchical and flat on servo "
            "or patrol, or with and without the coordinator on patrol-swarm"
        )

    # ------------------------------------------------------------------ worlds and teams

    def make_world(self, seed: int, *, copies: int = 1) -> ForageArena:
        return forage_arena(seed, copies=copies)

    def library(self) -> Library:
        return forage_basics()

    def team(self, agents: Runtime) -> Team:
        """Per copy: the pool and one crew per box at level 1, one coordinator over them at level 2."""
        world = agents.world
        if not isinstance(world, ForageArena):
            raise WorldError(f"the forage team needs a ForageArena. Got {type(world).__name__}.")
        cp = world.copy_of
        groups = 3 * cp  # the pool of each copy
        if world.layout == "crew":
            groups = groups + world.is_pusher  # pushers in the first box's crew
        return Team(agents, [groups, np.arange(3 * world.copies) // 3], sizes=[3 * world.copies, world.copies],
                    roles={0: list(world.robot_kinds), 1: _group_roles(world)})

    # ------------------------------------------------------------------ judging

    def episode_done(self, world: World) -> np.ndarray:
        assert isinstance(world, ForageArena)
        return np.asarray(world.boxes_home >= world.n_boxes)

    def step_done(self, world: World) -> bool:
        return bool(self.episode_done(world).all())

    def success(self, world: World, runtime: Runtime, agent: int = 0) -> bool:
        assert isinstance(world, ForageArena)
        return bool(self.episode_done(world)[world.copy_of[agent]])

    def run_episodes(self, library: Library, *, episodes: int = 100, first_seed: int = 0) -> Evaluation:
        """``episodes`` rooms side by side, the whole team under ``forage``; success: both boxes home in time."""
        world = self.make_world(first_seed, copies=episodes)
        team = self.team(Runtime(library, world, behaviour="idle", seed=first_seed))
        team.assign(2, np.arange(episodes), "forage")
        ended = np.full(episodes, -1, dtype=np.int64)
        for t in range(1, self.max_ticks + 1):
            team.step()
            over = self.episode_done(world) & (ended < 0)
            ended[over] = t
            if (ended >= 0).all():
                break
        ok = ended >= 0
        ended[~ok] = self.max_ticks
        return Evaluation("forage", tuple([first_seed] * episodes), tuple(ok.tolist()), tuple(ended.tolist()))

    def evaluate_library(
        self, library: Library, *, episodes: int = 100, first_seed: int = 0,
        progress: Callable[[int], None] | None = None,
    ) -> Evaluation:
        return self.run_episodes(library, episodes=episodes, first_seed=first_seed)


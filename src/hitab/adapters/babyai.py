"""BabyAI's levels (MiniGrid's instruction-following grids) as a hitab world, with BabyAI's bot beside it.

``BabyAIWorld("GoToLocal", copies=n)`` runs ``n`` episodes of
``BabyAI-GoToLocal-v0`` side by side, one agent each, through the Gymnasium
adapter (``GymWorld``). Its basic behaviours are the env's own actions
(``left``, ``right``, ``forward``, ``pickup``, ``drop``, ``toggle``, and
``wait``, BabyAI's ``done`` action, which changes nothing: the idle
behaviour). Its features are read from the agent's symbolic view (the 7x7
grid of object, colour and state codes in front of it) and the mission:

* for a target ``T`` (an object description bound as a parameter):
  ``seen(T)``, ``ahead(T)`` and ``side(T)`` (cells forward and to the right
  of the agent to the nearest matching object in view; -1 and 0 when none
  is seen), ``facing(T)`` (it is in the cell in front), ``way(T)`` and
  ``steps(T)`` (the first turn and the length of the shortest walk, through
  the free cells seen so far this episode, to a cell beside a T seen so far,
  as BabyAI's bot plans its walks; the turn counted in
  quarter turns to the right, 0 straight on to 3 a quarter turn left, so
  that "straight on" and "turn" are one threshold apart), ``holding(T)``
  (the agent carries it), ``is_open(T)`` (the nearest seen one is an open
  door); ``drop_way(T)`` and ``drop_steps(T)`` (the same walk, to face an
  empty cell beside a T, where a thing dropped lies next to it),
  ``front_beside(T)`` (the cell in front is such a cell);
* for two targets ``A`` and ``B``: ``next_to(A, B)`` (an A lies beside a B);
* of the cells around the agent: ``front_free``, ``front_wall``,
  ``front_closed``, ``front_locked`` (the cell in front), ``left_free``,
  ``right_free``, ``free_ahead`` (free cells straight ahead, up to 6), and
  ``carrying`` (the agent holds anything);
* of what the agent has seen so far this episode (the map BabyAI's bot keeps
  too, made of the cells each view showed): ``explore_way`` and
  ``explore_steps`` (the first turn and length of the shortest walk, through
  the free cells seen, to face the nearest cell not yet seen; once every
  reachable cell is seen, the nearest closed door);
* of the mission: ``mission_steps`` (how many steps it has) and
  ``steps_done`` (how many of them, in their order, are done so far).

Targets are object descriptions as BabyAI's missions say them, written
``[colour_]type`` or ``location([colour_]type)``: ``red_ball``, ``ball``,
``left(blue_door)``, ``object`` (colours red, green, blue, purple, yellow, grey; types ball, box,
key, door, object; locations left, right, front, behind, relative to where
the agent started). ``mission(T)`` (and ``mission(D)``, ``mission(A)``,
``mission(B)``) is the object the episode's own mission names for that
parameter in its first step, ``mission2(T)`` … ``mission4(T)`` in its later
steps (in the order they are to be done): the mission text is parsed
(``parse_mission``) when the episode starts. A mission outside the grammar
is refused with its text.

``bot_action(agent)`` is what BabyAI's own bot
(``minigrid.utils.baby_ai_bot.BabyAIBot``) would do now in that agent's
episode: a bot is made for an episode when it is first asked, and told every
action the agent then takes (the bot replans from the agent's actual moves,
as it does when it advises an agent).
"""

from __future__ import annotations

import contextlib
import copy
import io
from collections.abc import Mapping
from typing import Any

import gymnasium
import minigrid  # noqa: F401  (registers the BabyAI-* environments with Gymnasium)
import numpy as np
from minigrid.core.constants import COLORS, DIR_TO_VEC, OBJECT_TO_IDX, STATE_TO_IDX
from minigrid.utils.baby_ai_bot import BabyAIBot, GoNextToSubgoal
from minigrid.wrappers import ImgObsWrapper

from hitab.adapters.babyai_missions import (
    COLOURS,
    KINDS,
    LOCATIONS,
    MAX_STEPS,
    MISSION_SELECTOR,
    MISSION_TARGETS,
    TARGETS,
    Mission,
    Step,
    parse_mission,
    parse_target,
    target_name,
)
from hitab.adapters.worlds import Action, GymWorld, Observed
from hitab.errors import WorldError
from hitab.model.features import FeatureKind
from hitab.model.scene import Agents, Marks, Poses, Rect, Scene
from hitab.model.world import World

__all__ = [
    "ACTIONS",
    "BOT_GOALS",
    "CIRCLE",
    "COLOURS",
    "FEATURES",
    "KINDS",
    "LOCATIONS",
    "MAX_STEPS",
    "MISSION_TARGETS",
    "NO_WAY",
    "BabyAIWorld",
    "Mission",
    "Step",
    "parse_mission",
    "parse_target",
    "target_name",
]


VIEW = 7
"""The agent's view is VIEW x VIEW cells; it stands at the middle of the bottom row, looking up."""
_AX, _AY = VIEW // 2, VIEW - 1

ACTIONS = (
    Action("left", 0, doc="Turn left (a quarter turn on the spot)."),
    Action("right", 1, doc="Turn right (a quarter turn on the spot)."),
    Action("forward", 2, doc="Move one cell forward, if the cell in front is free."),
    Action("pickup", 3, doc="Pick up the object in front, if the hands are free."),
    Action("drop", 4, doc="Drop what is carried in the cell in front, if it is free."),
    Action("toggle", 5, doc="Open or close the door in front (a locked one needs its key)."),
    Action("wait", 6, doc="Do nothing this tick (BabyAI's 'done' action)."),
)
_ACTION_NAMES = tuple(a.name for a in ACTIONS)


def _none(rows: np.ndarray, args: Mapping[str, str]) -> np.ndarray:  # pragma: no cover - BabyAIWorld computes
    raise WorldError("a BabyAI feature is computed by its world")


_B = FeatureKind.BOOLEAN
FEATURES = (
    Observed("seen", _none, _B, ("T",), doc="An object matching T is in the agent's view (not behind a wall)."),
    Observed("ahead", _none, parameters=("T",),
             doc="Cells forward to the nearest T in view (0: beside the agent; -1: none seen)."),
    Observed("side", _none, parameters=("T",),
             doc="Cells to the right of the agent to the nearest T in view (negative: left; 0 when none is seen)."),
    Observed("facing", _none, _B, ("T",), doc="A T is in the cell in front of the agent."),
    Observed("way", _none, parameters=("T",),
             doc="The turn the shortest walk (through the free cells seen so far this episode) to a cell beside a "
                 "T seen so far starts with (or, beside it already, the "
                 "turn that faces it), in quarter turns to the right: 0 straight on, 1 right, 2 behind, 3 left; "
                 "4 when no way is seen."),
    Observed("steps", _none, parameters=("T",),
             doc="Cells to walk, through the free cells seen so far, to a cell beside the nearest T seen so far "
                 "(0: beside it; -1: no way seen)."),
    Observed("holding", _none, _B, ("T",), doc="The agent carries a T."),
    Observed("is_open", _none, _B, ("T",), doc="The nearest T in view is an open door."),
    Observed("drop_way", _none, parameters=("T",),
             doc="The turn the shortest walk (over the cells seen so far) to face an empty cell beside a T starts "
                 "with (or, beside "
                 "such a cell already, the turn that faces it), as for way: 0 straight on, 1 right, 2 behind, 3 "
                 "left; 4 when none is seen."),
    Observed("drop_steps", _none, parameters=("T",),
             doc="Cells to walk (over the cells seen so far) to stand beside an empty cell beside a T (0: there; "
                 "-1: none seen)."),
    Observed("front_beside", _none, _B, ("T",),
             doc="The cell in front is empty and beside a T: what is dropped now lies next to it."),
    Observed("next_to", _none, _B, ("A", "B"), doc="An A lies (not carried) in a cell beside a B."),
    Observed("front_free", _none, _B, doc="The cell in front can be walked into (empty, or an open door)."),
    Observed("front_wall", _none, _B, doc="The cell in front is a wall."),
    Observed("front_closed", _none, _B, doc="The cell in front is a closed door (not locked)."),
    Observed("front_locked", _none, _B, doc="The cell in front is a locked door."),
    Observed("left_free", _none, _B, doc="The cell to the agent's left can be walked into."),
    Observed("right_free", _none, _B, doc="The cell to the agent's right can be walked into."),
    Observed("free_ahead", _none, doc="Free cells straight ahead before something blocks the way (0 to 6)."),
    Observed("carrying", _none, _B, doc="The agent carries an object."),
    Observed("mission_steps", _none, doc="The number of steps of the episode's mission (1 to 4)."),
    Observed("steps_done", _none,
             doc="The mission's steps done so far, in their order (a go-to step is done once its target is in "
                 "front, a pick-up once it is held, an open once the door is open, a put-next once A lies by B)."),
    Observed("explore_way", _none,
             doc="The turn the shortest walk, through the free cells seen so far this episode, to face the nearest "
                 "cell not yet seen starts with, as for way (0 straight on, 1 right, 2 behind, 3 left); with every "
                 "reachable cell seen, toward the nearest closed door; 4 when there is neither."),
    Observed("explore_steps", _none,
             doc="Cells to walk (through free cells seen so far) to beside the nearest cell not yet seen, or with "
                 "none, the nearest closed door (0: beside it; -1: neither)."),
)


# ----------------------------------------------------------------------------- targets and missions


# ----------------------------------------------------------------------------- the world


def _walkable(img: np.ndarray) -> np.ndarray:
    """Per cell of a batch of views (..., 3): whether the agent could step there (empty, floor, goal, open door)."""
    kind, state = img[..., 0], img[..., 2]
    return ((kind == OBJECT_TO_IDX["empty"]) | (kind == OBJECT_TO_IDX["floor"]) | (kind == OBJECT_TO_IDX["goal"])
            | ((kind == OBJECT_TO_IDX["door"]) & (state == STATE_TO_IDX["open"])))


_STEPS = ((0, -1), (1, 0), (0, 1), (-1, 0))
"""Moves in view coordinates: straight on, right, back, left (the agent looks toward -y)."""
CIRCLE = 8
"""Actions in a row on one spot (turns, bumps, toggles) after which the world reports the agent in trouble: two
full turns, a door opened and shut four times (``trouble``). BabyAI's bot takes at most six in its own runs (looking
round a small room, opening its door)."""
NO_WAY = 4.0
"""The value of ``way``, ``drop_way`` and ``explore_way`` when no walk is seen."""


def _beside(cells: np.ndarray) -> np.ndarray:
    """The cells beside (one of the four neighbours of) a marked cell, over the last two axes."""
    out = np.zeros_like(cells)
    out[..., 1:, :] |= cells[..., :-1, :]
    out[..., :-1, :] |= cells[..., 1:, :]
    out[..., :, 1:] |= cells[..., :, :-1]
    out[..., :, :-1] |= cells[..., :, 1:]
    return out


def _walk(free: np.ndarray, goal: np.ndarray, start: tuple[int, int] = (_AX, _AY),
          moves: tuple[tuple[int, int], ...] = _STEPS) -> tuple[float, float]:
    """The first turn and length of the shortest walk from the agent through ``free`` cells to beside a ``goal``.

    In view coordinates by default; ``start`` and ``moves`` (straight on, right, back, left) give another frame.
    """
    beside = _beside(goal)
    wide, high = free.shape
    if beside[start]:
        for d, (dx, dy) in enumerate(moves):
            x, y = start[0] + dx, start[1] + dy
            if 0 <= x < wide and 0 <= y < high and goal[x, y]:
                return float(d), 0.0
    first: dict[tuple[int, int], int] = {start: -1}
    frontier = [start]
    k = 0
    while frontier:
        k += 1
        nxt = []
        for x0, y0 in frontier:
            for d, (dx, dy) in enumerate(moves):
                x, y = x0 + dx, y0 + dy
                if not (0 <= x < wide and 0 <= y < high) or (x, y) in first or not free[x, y]:
                    continue
                first[(x, y)] = d if (x0, y0) == start else first[(x0, y0)]
                if beside[x, y]:
                    return float(first[(x, y)]), float(k)
                nxt.append((x, y))
        frontier = nxt
    return NO_WAY, -1.0


def _quiet_reset(env: Any, seed: int | None) -> Any:
    # BabyAI's level generator prints each rejected layout while it draws one; a world has no use for that.
    with contextlib.redirect_stdout(io.StringIO()):
        return env.reset(seed=seed)


BOT_GOALS = ("approach",)
"""What a bot may be asked to plan instead of the whole mission: ``approach``, to face an empty cell beside the
put-next mission's B (the part of its plan that carries A there)."""


class _Bot:
    """BabyAI's bot for one episode, told every action taken there; its suggestion for the current tick."""

    def __init__(self, env: Any, tick: int, goal: str | None = None) -> None:
        self.env = env
        self.goal = goal
        self.bot = self._new()
        self.tick = tick
        self.action = self._plan(None)

    def _new(self) -> BabyAIBot:
        bot = BabyAIBot(self.env)
        if self.goal == "approach":
            bot.stack = [GoNextToSubgoal(bot, self.env.unwrapped.instrs.desc_fixed, reason="PutNext")]
        return bot

    def _plan(self, taken: int | None) -> int:
        try:
            return int(self.bot.replan(taken))
        except Exception:  # the bot lost track (an object it relied on moved): a new one plans from here
            self.bot = self._new()
            return int(self.bot.replan(None))

    def taken(self, action: int, tick: int) -> None:
        self.action = self._plan(action)
        self.tick = tick


class BabyAIWorld(GymWorld):
    """``copies`` episodes of one BabyAI level side by side (``level`` such as ``"GoToLocal"``); see the module.

    ``verbs``: the verbs its missions may have (``("goto",)``); a mission with another is refused on reset.
    ``bot_goal``: what its bots plan instead of the whole mission (``"approach"``, see ``BOT_GOALS``).
    """

    def __init__(self, level: str, *, copies: int = 1, render: bool = False,
                 verbs: tuple[str, ...] | None = None, bot_goal: str | None = None) -> None:
        self.level = level
        self.verbs = verbs
        """The verbs its missions may have (None: any the grammar reads); another is refused by name on reset."""
        if bot_goal is not None and (bot_goal not in BOT_GOALS or not level.startswith("PutNext")):
            raise WorldError(f"a BabyAI bot's goal is one of {list(BOT_GOALS)}, in a PutNext level. "
                             f"Got {bot_goal!r} in {level!r}.")
        self.bot_goal = bot_goal
        """What its bots plan (None: the whole mission; see ``BOT_GOALS``)."""
        self.env_id = f"BabyAI-{level}-v0"
        if self.env_id not in gymnasium.registry:
            known = sorted(k[len("BabyAI-"):-3] for k in gymnasium.registry if k.startswith("BabyAI-"))
            raise WorldError(f"unknown BabyAI level {level!r}; minigrid has {known}")
        env_id = self.env_id
        kw: dict[str, Any] = {"render_mode": "rgb_array"} if render else {}
        self._bots: dict[int, _Bot] = {}
        self._cache: dict[Any, Any] = {}
        self._token = object()
        self.missions: list[Mission] = []
        super().__init__(lambda **_: ImgObsWrapper(gymnasium.make(env_id, **kw)), features=FEATURES, actions=ACTIONS,
                         copies=copies, idle="wait", targets=(*TARGETS, *MISSION_TARGETS), render=False,
                         name=f"gymnasium:{env_id}")
        self.renders = False

    # ------------------------------------------------------------------ episodes

    @property
    def episode_limit(self) -> int | None:
        return int(self.envs[0].unwrapped.max_steps)

    def reset(self, seed: int | None = None) -> None:
        self._logged(seed)
        rows = []
        for env, s in zip(self.envs, self._copy_seeds(seed), strict=True):
            obs, _ = _quiet_reset(env, s)
            rows.append(self._flat(obs))
        self.obs = np.array(rows, dtype=float)
        self.tick = 0
        self.returns[:] = 0.0
        self.terminated[:] = False
        self.truncated[:] = False
        self.missions = [parse_mission(str(env.unwrapped.mission)) for env in self.envs]
        if self.verbs is not None:
            for m in self.missions:
                m.only(self.verbs, f"hitab's {self.level} curriculum")
        self._objects: dict[tuple[int, str], list[Any]] = {}
        self._cache_things = {}
        self._start = [(tuple(int(v) for v in e.unwrapped.agent_pos), int(e.unwrapped.agent_dir)) for e in self.envs]
        self._bots = {}
        self._turns = np.zeros(self.copies, dtype=np.int64)
        self._seen_map = [np.zeros((int(e.unwrapped.width), int(e.unwrapped.height)), dtype=bool) for e in self.envs]
        self._see(range(self.copies))
        self._changed()
        self._done_steps = np.zeros(self.copies, dtype=np.int64)
        self._count_steps()

    def _count_steps(self) -> None:
        """Move each copy's count of steps done past every step, in order, whose goal now holds."""
        for c in range(self.copies):
            steps = self.missions[c].steps
            while self._done_steps[c] < len(steps) and self._step_holds(c, int(self._done_steps[c]) + 1):
                self._done_steps[c] += 1

    def _step_holds(self, c: int, k: int) -> bool:
        """Whether the goal of step ``k`` (from 1) of copy ``c``'s mission holds now."""
        verb = self.missions[c].steps[k - 1].verb
        sel = "mission" if k == 1 else f"mission{k}"
        a = np.array([c])
        if verb == "goto":
            return bool(self._facing(a, f"{sel}(T)")[0])
        if verb == "pickup":
            u = self.envs[c].unwrapped
            return any(o is u.carrying for o in self._matching(c, f"{sel}(T)"))
        if verb == "open":
            return any(bool(o.is_open) for o in self._matching(c, f"{sel}(D)"))
        return bool(self._next_to(a, f"{sel}(A)", f"{sel}(B)")[0])

    def _see(self, copies: Any) -> None:
        """Mark the cells each copy's current view shows as seen (its own cell included)."""
        for c in copies:
            u = self.envs[c].unwrapped
            img = self.obs[c].reshape(VIEW, VIEW, 3)
            f = np.array(DIR_TO_VEC[int(u.agent_dir)])
            r = np.array((-f[1], f[0]))
            top = np.asarray(u.agent_pos) + f * (VIEW - 1) - r * (VIEW // 2)
            vi, vj = np.nonzero(img[..., 0] != OBJECT_TO_IDX["unseen"])
            ij = top[None, :] - f[None, :] * vj[:, None] + r[None, :] * vi[:, None]
            m = self._seen_map[c]
            ok = (ij[:, 0] >= 0) & (ij[:, 0] < m.shape[0]) & (ij[:, 1] >= 0) & (ij[:, 1] < m.shape[1])
            m[ij[ok, 0], ij[ok, 1]] = True
            m[tuple(int(v) for v in u.agent_pos)] = True

    def apply(self, actions: np.ndarray) -> None:
        over = self.terminated | self.truncated
        before = [tuple(e.unwrapped.agent_pos) for e in self.envs]
        super().apply(actions)
        # Turns, bumps into what is in front and toggles since the agent last moved, picked up or dropped.
        stayed = np.array([int(self.env_action(actions[c])) in (0, 1, 2, 5) and tuple(e.unwrapped.agent_pos) == before[c]
                           for c, e in enumerate(self.envs)])
        self._turns = np.where(over, self._turns, np.where(stayed, self._turns + 1, 0))
        for c, bot in self._bots.items():
            if not (self.terminated[c] or self.truncated[c]):
                bot.taken(int(self.env_action(actions[c])), self.tick)
        self._see(range(self.copies))
        self._changed()
        self._count_steps()

    def snapshot(self, *, fresh: bool = False) -> World:
        """A deep copy (MiniGrid's envs are plain Python objects: copied, not replayed); its bots start afresh."""
        bots, self._bots = self._bots, {}
        try:
            out = copy.deepcopy(self)
        finally:
            self._bots = bots
        if fresh:
            out.clear_records()
        return out

    def _changed(self) -> None:
        self._token = object()
        self._cache = {}

    def readings_token(self) -> object | None:
        return self._token

    @property
    def succeeded(self) -> np.ndarray:
        """Per copy: its mission was accomplished (BabyAI gives a positive reward only then)."""
        return np.asarray(self.returns > 0)

    def trouble(self, agents: np.ndarray) -> np.ndarray:
        """An episode that BabyAI ended without success (a wrong object picked up in a strict level), or an
        agent going round in circles: ``CIRCLE`` turns, bumps into what is in front or toggles in a row on one
        spot (turning round and round, a door opened and shut again and again).
        """
        a = np.asarray(agents, dtype=np.int64)
        c = self.copy_of[a]
        return np.asarray((self.terminated[c] & ~(self.returns[c] > 0)) | (self._turns[c] >= CIRCLE))

    # ------------------------------------------------------------------ the bot

    def bot_action(self, agent: int) -> str:
        """The action BabyAI's bot would take now in ``agent``'s episode (a name of ``ACTIONS``)."""
        c = int(agent)
        bot = self._bots.get(c)
        if bot is None:
            bot = self._bots[c] = _Bot(self.envs[c], self.tick, self.bot_goal)
        return _ACTION_NAMES[bot.action] if 0 <= bot.action < len(_ACTION_NAMES) else "wait"

    def bot_action_at(self, agent: int, tick: int) -> str | None:
        """The bot's action at ``tick`` if that is now (None for another tick: the bot plans only from now)."""
        return self.bot_action(agent) if tick in (-1, self.tick) else None

    # ------------------------------------------------------------------ features

    def _views(self, agents: np.ndarray) -> np.ndarray:
        return self.obs[agents].reshape(len(agents), VIEW, VIEW, 3)

    def resolve(self, agent: int, target: str) -> str | None:
        """The description a target stands for in ``agent``'s episode (``mission(T)`` read from its mission).

        None when the mission names nothing for that parameter (``mission(D)`` in a go-to mission): no object.
        """
        if target in MISSION_TARGETS:
            m = MISSION_SELECTOR.fullmatch(target)
            assert m is not None
            return self.missions[int(self.copy_of[int(agent)])].target(int(m.group(1) or 1), m.group(2))
        self.check_target(target)
        return target

    def _matching(self, c: int, target: str) -> list[Any]:
        """The objects of copy ``c`` a target describes, as BabyAI matches a description (``ObjDesc``).

        Type and colour must match; a location is relative to where and how the
        agent stood when the episode began, within the room it began in.
        """
        name = self.resolve(c, target)
        if name is None:
            return []
        key = (c, name)
        if key not in self._objects:
            colour, kind, loc = parse_target(name)
            u = self.envs[c].unwrapped
            (ax, ay), d = self._start[c]
            room = u.room_from_pos(ax, ay) if loc and hasattr(u, "room_from_pos") else None
            fx, fy = ((1, 0), (0, 1), (-1, 0), (0, -1))[d]
            found = []
            for obj in self._things(c):
                if (kind != "object" and obj.type != kind) or (kind == "object" and obj.type == "door") or (
                        colour is not None and obj.color != colour):
                    continue
                if loc is not None:
                    i, j = obj.init_pos if obj.init_pos is not None else obj.cur_pos
                    if room is not None and not room.pos_inside(i, j):
                        continue
                    vx, vy = i - ax, j - ay
                    along, across = vx * fx + vy * fy, vx * -fy + vy * fx
                    if not {"front": along > 0, "behind": along < 0, "left": across < 0, "right": across > 0}[loc]:
                        continue
                found.append(obj)
            self._objects[key] = found
        return self._objects[key]

    def _view_coords(self, agents: np.ndarray, target: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per agent and matching object: its cell in the agent's view (x, y) and whether it is seen there."""
        key = ("coords", target, agents.tobytes())
        if key in self._cache:
            return self._cache[key]
        n = len(agents)
        objs = [self._matching(int(c), target) for c in agents]
        m = max([len(o) for o in objs] + [1])
        pos = np.full((n, m, 2), -100, dtype=np.int64)
        kind = np.zeros((n, m), dtype=np.int64)
        apos = np.zeros((n, 2), dtype=np.int64)
        adir = np.zeros(n, dtype=np.int64)
        for r, c in enumerate(agents.tolist()):
            u = self.envs[c].unwrapped
            apos[r] = u.agent_pos
            adir[r] = u.agent_dir
            for k, o in enumerate(objs[r]):
                if o is u.carrying or o.cur_pos is None:
                    continue
                pos[r, k] = o.cur_pos
                kind[r, k] = OBJECT_TO_IDX[o.type]
        # Into view coordinates (minigrid's get_view_coords, for every row and object at once).
        dvec = np.array([[1, 0], [0, 1], [-1, 0], [0, -1]])[adir]  # (n, 2)
        rvec = np.stack([-dvec[:, 1], dvec[:, 0]], axis=1)
        top = apos + dvec * (VIEW - 1) - rvec * (VIEW // 2)
        rel = pos - top[:, None, :]
        vx = rel[..., 0] * rvec[:, None, 0] + rel[..., 1] * rvec[:, None, 1]
        vy = -(rel[..., 0] * dvec[:, None, 0] + rel[..., 1] * dvec[:, None, 1])
        inside = (vx >= 0) & (vx < VIEW) & (vy >= 0) & (vy < VIEW) & (pos[..., 0] >= 0)
        vx, vy = np.clip(vx, 0, VIEW - 1), np.clip(vy, 0, VIEW - 1)
        rows = np.repeat(np.arange(n), m).reshape(n, m)
        seen = inside & (self._views(agents)[rows, vx, vy, 0] == kind)
        self._cache[key] = (vx, vy, seen)
        return vx, vy, seen

    def _nearest(self, agents: np.ndarray, target: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Per agent: whether a T is seen, its ahead and side offsets, and whether it is an open door."""
        key = ("nearest", target, agents.tobytes())
        if key in self._cache:
            return self._cache[key]
        n = len(agents)
        idx = np.arange(n)
        vx, vy, seen = self._view_coords(agents, target)
        ahead = _AY - vy
        side = vx - _AX
        dist = np.where(seen, np.abs(ahead) + np.abs(side), 10_000)
        best = np.argmin(dist, axis=1)
        any_seen = seen[idx, best]
        img = self._views(agents)
        cell = img[idx, vx[idx, best], vy[idx, best]]
        opened = (cell[:, 0] == OBJECT_TO_IDX["door"]) & (cell[:, 2] == STATE_TO_IDX["open"])
        out = (any_seen, np.where(any_seen, ahead[idx, best], -1).astype(float),
               np.where(any_seen, side[idx, best], 0).astype(float), any_seen & opened)
        self._cache[key] = out
        return out

    def compute(self, feature: str, agents: np.ndarray, args: Mapping[str, str]) -> np.ndarray:
        if feature not in self.observed:
            raise WorldError(f"{self.name} has no feature {feature!r}; it has {list(self.observed)}")
        agents = np.asarray(agents, dtype=np.int64)
        params = self.observed[feature].parameters
        missing = [p for p in params if p not in args]
        if missing:
            raise WorldError(f"feature {feature!r} needs {missing} bound")
        if params:
            for p in params:
                if args[p] not in MISSION_TARGETS:
                    self.check_target(args[p])
            t = args[params[0]]
            if feature == "next_to":
                return self._next_to(agents, args["A"], args["B"]).astype(float)
            if feature == "front_beside":
                return self._front_beside(agents, t).astype(float)
            if feature in ("drop_way", "drop_steps"):
                way, steps = self._ways(agents, t, drop=True)
                return way if feature == "drop_way" else steps
            if feature == "holding":
                return np.array([float(any(o is self.envs[int(c)].unwrapped.carrying for o in self._matching(int(c), t)))
                                 for c in agents])
            if feature == "facing":
                return self._facing(agents, t).astype(float)
            if feature in ("way", "steps"):
                way, steps = self._ways(agents, t)
                return way if feature == "way" else steps
            seen, ahead, side, opened = self._nearest(agents, t)
            return {"seen": seen.astype(float), "ahead": ahead, "side": side, "is_open": opened.astype(float)}[feature]
        if feature == "mission_steps":
            return np.array([float(len(self.missions[int(c)].steps)) for c in agents])
        if feature == "steps_done":
            return self._done_steps[agents].astype(float)
        if feature in ("explore_way", "explore_steps"):
            way, steps = self._explore(agents)
            return way if feature == "explore_way" else steps
        img = self._views(agents)
        front = img[:, _AX, _AY - 1]
        kind, state = front[:, 0], front[:, 2]
        door = kind == OBJECT_TO_IDX["door"]
        if feature == "front_free":
            return _walkable(front).astype(float)
        if feature == "front_wall":
            return (kind == OBJECT_TO_IDX["wall"]).astype(float)
        if feature == "front_closed":
            return (door & (state == STATE_TO_IDX["closed"])).astype(float)
        if feature == "front_locked":
            return (door & (state == STATE_TO_IDX["locked"])).astype(float)
        if feature == "left_free":
            return _walkable(img[:, _AX - 1, _AY]).astype(float)
        if feature == "right_free":
            return _walkable(img[:, _AX + 1, _AY]).astype(float)
        if feature == "free_ahead":
            col = _walkable(img[:, _AX, _AY - 1::-1])  # the cells ahead, nearest first
            return np.cumprod(col, axis=1).sum(axis=1).astype(float)
        assert feature == "carrying"
        return np.array([float(self.envs[int(c)].unwrapped.carrying is not None) for c in agents])

    def _ways(self, agents: np.ndarray, target: str, *, drop: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Per agent: the first turn and the length of the shortest walk, over the map seen so far, to beside a T.

        ``drop``: to beside an empty cell that is beside a T (the agent's own cell is not one). The walk goes
        through the free cells seen so far this episode, to a T whose cell has been seen, as BabyAI's bot plans.
        """
        key = ("ways", target, drop, agents.tobytes())
        if key in self._cache:
            return self._cache[key]
        n = len(agents)
        way, steps = np.full(n, NO_WAY), np.full(n, -1.0)
        for r, c in enumerate(agents.tolist()):
            grid, free, start, moves = self._map(c)
            seen = self._seen_map[c]
            goal = np.zeros_like(seen)
            for i, j in self._placed(c, target):
                goal[i, j] = seen[i, j]
            if drop:
                goal = _beside(goal) & seen & (grid[..., 0] == OBJECT_TO_IDX["empty"])
                goal[start] = False
            if goal.any():
                way[r], steps[r] = _walk(free, goal, start, moves)
        self._cache[key] = (way, steps)
        return way, steps

    def _map(self, c: int) -> tuple[np.ndarray, np.ndarray, tuple[int, int], tuple[tuple[int, int], ...]]:
        """Copy ``c``'s grid encoded, its free cells seen so far, the agent's cell and its moves (straight on,
        right, back, left) in grid coordinates."""
        key = ("map", c)
        if key not in self._cache:
            u = self.envs[c].unwrapped
            grid = u.grid.encode()
            free = _walkable(grid) & self._seen_map[c]
            start = (int(u.agent_pos[0]), int(u.agent_pos[1]))
            free[start] = True
            f = tuple(int(v) for v in DIR_TO_VEC[int(u.agent_dir)])
            self._cache[key] = (grid, free, start, (f, (-f[1], f[0]), (-f[0], -f[1]), (f[1], -f[0])))
        return self._cache[key]

    def _explore(self, agents: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per agent: the first turn and length of the walk, over the map seen so far, to face the unseen (see FEATURES)."""
        key = ("explore", agents.tobytes())
        if key in self._cache:
            return self._cache[key]
        n = len(agents)
        way, steps = np.full(n, NO_WAY), np.full(n, -1.0)
        for r, c in enumerate(agents.tolist()):
            grid, free, start, moves = self._map(c)
            seen = self._seen_map[c]
            w, k = _walk(free, ~seen, start, moves)
            if k < 0:
                closed = seen & (grid[..., 0] == OBJECT_TO_IDX["door"]) & (grid[..., 2] == STATE_TO_IDX["closed"])
                if closed.any():
                    w, k = _walk(free, closed, start, moves)
            way[r], steps[r] = w, k
        self._cache[key] = (way, steps)
        return way, steps

    def _placed(self, c: int, target: str) -> list[tuple[int, int]]:
        """The cells where the objects of copy ``c`` a target describes lie (those carried lie nowhere)."""
        u = self.envs[c].unwrapped
        return [(int(o.cur_pos[0]), int(o.cur_pos[1])) for o in self._matching(c, target)
                if o is not u.carrying and o.cur_pos is not None and o.cur_pos[0] >= 0]

    def _next_to(self, agents: np.ndarray, a: str, b: str) -> np.ndarray:
        out = np.zeros(len(agents), dtype=bool)
        for r, c in enumerate(agents.tolist()):
            bs = self._placed(c, b)
            out[r] = any(abs(i - k) + abs(j - m) == 1 for i, j in self._placed(c, a) for k, m in bs)
        return out

    def _front_beside(self, agents: np.ndarray, target: str) -> np.ndarray:
        out = np.zeros(len(agents), dtype=bool)
        for r, c in enumerate(agents.tolist()):
            u = self.envs[c].unwrapped
            i, j = (int(v) for v in u.front_pos)
            if not (0 <= i < u.width and 0 <= j < u.height) or u.grid.get(i, j) is not None:
                continue
            out[r] = any(abs(i - k) + abs(j - m) == 1 for k, m in self._placed(c, target))
        return out

    def _facing(self, agents: np.ndarray, target: str) -> np.ndarray:
        out = np.zeros(len(agents), dtype=bool)
        for r, c in enumerate(agents.tolist()):
            u = self.envs[c].unwrapped
            cell = u.grid.get(*u.front_pos) if 0 <= u.front_pos[0] < u.width and 0 <= u.front_pos[1] < u.height \
                else None
            out[r] = cell is not None and any(cell is o for o in self._matching(c, target))
        return out

    def read(self, f: Observed, agents: np.ndarray, args: Mapping[str, str]) -> np.ndarray:
        return self.compute(f.name, agents, args)

    # ------------------------------------------------------------------ drawing

    def scene(self) -> Scene:
        """The first copies' grids: walls, doors and objects in their colours, the agent; the mission as caption."""
        u = self.envs[0].unwrapped
        w, h = int(u.width), int(u.height)
        walls_x, walls_y = [], []
        for i in range(w):
            for j in range(h):
                cell = u.grid.get(i, j)
                if cell is not None and cell.type == "wall":
                    walls_x.append(i + 0.5)
                    walls_y.append(h - j - 0.5)
        things = self._things(0)
        layers: list[Any] = [Rect(0, 0, w, h, fill="floor")]
        if walls_x:
            layers.append(Marks(len(walls_x), walls_x, walls_y, r=0.5, mark="square", fill="wall", copy=0))
        if things:
            fills = tuple(_hex(o.color) for o in things)
            marks = tuple("disc" if o.type == "ball" else "square" for o in things)
            radius = tuple({"ball": 0.32, "box": 0.38, "key": 0.22, "door": 0.5}.get(o.type, 0.3) for o in things)
            layers.append(Marks(len(things), moving=0, r=radius, mark=marks, fill=fills, stroke="wall", value="present",
                                labels=tuple(o.type for o in things), copy=0))
        layers.append(Agents(r=0.4, px=6, mark="disc", heading=True))
        return Scene(width=w, height=h, layers=tuple(layers), copies=1, per_copy=self.copies,
                     caption=self.missions[0].text if self.missions else "")

    def _things(self, c: int) -> list[Any]:
        u = self.envs[c].unwrapped
        key = ("things", c)
        if key not in self._cache_things:
            found = []
            for i in range(u.width):
                for j in range(u.height):
                    cell = u.grid.get(i, j)
                    if cell is not None and cell.type in ("ball", "box", "key", "door"):
                        found.append(cell)
            if u.carrying is not None:
                found.append(u.carrying)
            self._cache_things[key] = found
        return list(self._cache_things[key])

    _cache_things: dict[Any, list[Any]]

    def poses(self) -> Poses:
        u = self.envs[0].unwrapped
        h = int(u.height)
        x = np.zeros(self.n_agents)
        y = np.zeros(self.n_agents)
        hd = np.zeros(self.n_agents)
        for c, env in enumerate(self.envs):
            v = env.unwrapped
            x[c] = v.agent_pos[0] + 0.5
            y[c] = h - v.agent_pos[1] - 0.5
            hd[c] = -np.pi / 2 * int(v.agent_dir)  # minigrid's directions turn clockwise from +x, y down
        rows = []
        for o in self._things(0):
            if o is u.carrying:
                rows.append((x[0], y[0] + 0.25, 1.0))
            elif o.type == "door":
                i, j = o.cur_pos
                rows.append((i + 0.5, h - j - 0.5, 0.0 if o.is_open else 1.0))
            else:
                i, j = o.cur_pos
                rows.append((i + 0.5, h - j - 0.5, 1.0 if i >= 0 else 0.0))
        flags = np.array([1.0 if e.unwrapped.carrying is not None else 0.0 for e in self.envs])
        return Poses(x, y, hd, flags, np.array(rows, dtype=float).reshape(-1, 3))


def _hex(colour: str) -> str:
    r, g, b = (int(v) for v in COLORS[colour])
    return f"#{r:02x}{g:02x}{b:02x}"


def level_names() -> list[str]:
    """The BabyAI levels minigrid registers (``GoToLocal``, ``PickupLoc`` …)."""
    return sorted(k[len("BabyAI-"):-3] for k in gymnasium.registry if k.startswith("BabyAI-") and k.endswith("-v0"))

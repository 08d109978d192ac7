"""BabyAI's levels as scenarios, taught bottom-up by BabyAI's own bot: ``scenario("gymnasium:BabyAI-GoToLocal-v0")``.

The world is ``hitab.adapters.babyai.BabyAIWorld``: the env's actions are
the atomic behaviours, the features come from the agent's symbolic view and
the mission, whose targets the HFAs take as parameters (``mission(T)``: the
object this episode's mission names). The lessons, each in the BabyAI level
that exercises it:

* ``goto(T)`` on ``GoToObj`` (one object in a room; ``GoToRedBallGrey`` for
  that level): ``left``, ``right``, ``forward``, ``toggle`` until T is in the
  cell in front, then ``done``, reading ``facing(T)``, ``way(T)``,
  ``front_closed`` and ``explore_way`` only (``GOTO_FEATURES``);
* ``pick_up(T)`` on ``PickupLoc``: ``goto(T)``, then ``pickup`` (the env's
  action), ``done`` once it holds T;
* ``open(D)`` on ``OpenDoor``: ``goto(D)``, then ``toggle``, ``done`` once D
  is open;
* ``approach(T)`` on ``PutNextLocal``, the bot planning only that part of
  its plan: ``left``, ``right``, ``forward`` to face an empty cell beside
  the mission's B, ``done`` there;
* ``put_next(A, B)`` on ``PutNextLocal``: ``pick_up(A)`` (the lesson above,
  reused with A), ``approach(B)``, ``drop``; ``done`` once A lies next to B;
* for the other go-to levels (``GoToRedBall``, ``GoToLocal``, ``GoToDoor``),
  ``mission``: ``goto(mission(T))`` in the level itself, so the ``goto``
  taught alone is corrected where distractors stand in its way;
* for ``GoToSeq`` and ``GoToSeqS5R2`` (missions such as "go to a ball, then
  go to the red box and go to a door"), ``sequence``: one state a step,
  ``goto(mission(T))``, ``goto(mission2(T))`` … ``goto(mission4(T))``, each
  moving to the next on ``done`` (``done`` after the last, by
  ``mission_steps`` and ``steps_done``), so one ``goto`` is reused with each
  step's target. A mission of these levels with another verb is refused by
  name.

The demonstrator of every lesson is BabyAI's bot
(``BabyAIWorld.bot_action``): its action each tick is the state chosen
(a movement of the bot is the ``goto`` state of a parent, its ``pickup`` the
``pickup`` state, its ``toggle`` the ``toggle`` state), and a lesson's
``done`` is chosen when the lesson's goal holds (T in front, held, open).
Where there is no world to ask the bot (the oracle of
``oracle_library``, which decides from features alone), the same states
are chosen by the rules of ``_by_features``: turn toward T when it is seen,
follow the shortest walk to it through the free cells seen so far, and when
no way to it is seen follow the walk to the nearest cell not yet seen
(``explore_way``), as the bot explores.

Success is BabyAI's own: the mission accomplished (a positive reward).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from hitab.adapters.babyai import MAX_STEPS, NO_WAY, BabyAIWorld, level_names
from hitab.errors import DefinitionError
from hitab.model.features import FeatureUse
from hitab.model.hfa import HFA, State
from hitab.model.params import Param
from hitab.model.runtime import Runtime
from hitab.model.world import World
from hitab.scenarios.base import Lesson, PolicyView
from hitab.scenarios.envs import EnvScenario

__all__ = ["APPROACH_FEATURES", "GOTO_FEATURES", "LESSON_LEVELS", "TAUGHT", "VERBS", "BabyAIScenario", "BotPolicy", "babyai_scenario", "babyai_scenarios", "is_babyai", "level_of"]

LESSON_LEVELS = {"goto": "GoToObj", "pick_up": "PickupLoc", "open": "OpenDoor", "approach": "PutNextLocal",
                 "put_next": "PutNextLocal"}
"""The BabyAI level each sub-behaviour is taught in."""

_GOTO_LEVELS = ("GoToRedBallGrey", "GoToRedBall", "GoToObj", "GoToLocal", "GoToDoor", "GoToObjDoor")
_SEQ_LEVELS = ("GoToSeq", "GoToSeqS5R2")
TAUGHT = (*_GOTO_LEVELS, "PickupLoc", "OpenDoor", "PutNextLocal", *_SEQ_LEVELS)
"""The levels with a curriculum."""
VERBS = dict.fromkeys(_SEQ_LEVELS, ("goto",))
"""The verbs a level's missions may have, where its curriculum does only some (the others are refused by name)."""


def is_babyai(spec: str) -> bool:
    """Whether ``spec`` names a BabyAI level (``gymnasium:BabyAI-GoToLocal-v0``)."""
    return spec.startswith("gymnasium:BabyAI-") and spec.endswith("-v0")


def level_of(spec: str) -> str:
    """The level a ``gymnasium:BabyAI-<Level>-v0`` name names; DefinitionError for another form."""
    if not is_babyai(spec):
        raise DefinitionError(f"a BabyAI scenario is named gymnasium:BabyAI-<Level>-v0 "
                              f"(e.g. gymnasium:BabyAI-GoToLocal-v0). Got {spec!r}.")
    return spec[len("gymnasium:BabyAI-"):-len("-v0")]


def _t(name: str = "T") -> dict[str, Param]:
    return {"T": Param(name)}


def _by_features(hfa: str, f: Mapping[str, float], p: str) -> str:
    """The rules the oracle decides by without a bot (see the module)."""
    if hfa == "sequence":  # go to the target of the first step not done yet; done after the last
        k = int(f.get("steps_done", 0.0))
        return "done" if k >= f.get("mission_steps", 1.0) else f"go{k + 1}"
    facing = f.get(f"facing({p})", 0.0) > 0.5 if hfa in ("goto", "pick_up", "open") else False
    if hfa == "goto":
        if facing:
            return "done"
        way = f.get(f"way({p})", NO_WAY)
        if way == 0:
            return "toggle" if f.get("front_closed", 0.0) > 0.5 else "forward"
        if way in (1, 2, 3):
            return "left" if way == 3 else "right"
        return _explore(f)
    if hfa == "pick_up":
        return "done" if f.get(f"holding({p})", 0.0) > 0.5 else "pickup" if facing else "goto"
    if hfa == "open":
        if f.get(f"is_open({p})", 0.0) > 0.5 and facing:
            return "done"
        return "toggle" if facing else "goto"
    if hfa == "put_next":
        if f.get("next_to(A, B)", 0.0) > 0.5:
            return "done"
        if f.get("holding(A)", 0.0) < 0.5:
            return "pick_up"
        return "drop" if f.get("front_beside(B)", 0.0) > 0.5 else "approach"
    if hfa == "approach":
        if f.get(f"front_beside({p})", 0.0) > 0.5:
            return "done"
        way = f.get(f"drop_way({p})", NO_WAY)
        if way in (1, 2, 3):
            return "left" if way == 3 else "right"
        if way == 0:
            return "forward"
        return _explore(f)
    return "done" if f.get("done", 0.0) > 0.5 else "goto"


def _explore(f: Mapping[str, float]) -> str:
    """No way to the target seen: walk to face the nearest cell not yet seen (opening a closed door in front);
    with nothing left to see either, turn to look round."""
    way = f.get("explore_way", NO_WAY)
    if way == 0:
        return "toggle" if f.get("front_closed", 0.0) > 0.5 else "forward"
    if way in (1, 2, 3):
        return "left" if way == 3 else "right"
    return "left"


class BotPolicy:
    """The demonstrator of one lesson: BabyAI's bot's action this tick, as a state of the lesson's HFA."""

    def __init__(self, hfa: str, parameter: str = "T") -> None:
        self.hfa = hfa
        self.p = parameter

    def __call__(self, view: PolicyView) -> str:
        f, p = view.features, self.p
        if self.hfa in ("mission", "sequence"):
            return _by_features(self.hfa, f, p)
        ask = getattr(view.world, "bot_action_at", None)  # a world with BabyAI's bot beside it
        act = ask(view.agent, view.tick) if ask is not None else None
        if act is None:
            return _by_features(self.hfa, f, p)
        facing = f.get(f"facing({p})", 0.0) > 0.5
        if self.hfa == "goto":
            if facing:
                return "done"
            return act if act in ("left", "right", "forward", "toggle") else view.state if view.state != "start" \
                else _by_features("goto", f, p)
        if self.hfa == "pick_up":
            if f.get(f"holding({p})", 0.0) > 0.5:
                return "done"
            return "pickup" if act == "pickup" and facing else "goto"
        if self.hfa == "open":
            if f.get(f"is_open({p})", 0.0) > 0.5 and facing:
                return "done"
            return "toggle" if act == "toggle" and facing else "goto"
        if self.hfa == "put_next":  # the bot drops A only where front_beside(B) says; its moves are approach's
            return _by_features("put_next", f, p)
        if self.hfa == "approach":
            if f.get(f"front_beside({p})", 0.0) > 0.5:
                return "done"
            return act if act in ("left", "right", "forward") else view.state if view.state != "start" \
                else _by_features("approach", f, p)
        raise DefinitionError(f"no bot policy for {self.hfa!r}")  # pragma: no cover - built below


def _world(level: str, bot_goal: str | None = None) -> Callable[..., BabyAIWorld]:
    verbs = VERBS.get(level)

    def make(seed: int, *, copies: int = 1) -> BabyAIWorld:
        w = BabyAIWorld(level, copies=copies, verbs=verbs, bot_goal=bot_goal)
        w.reset(seed)
        return w

    return make


def _succeeded(world: World, runtime: Runtime, agent: int) -> bool:
    assert isinstance(world, BabyAIWorld)
    return bool(world.succeeded[int(world.copy_of[agent])])


def _reached(feature: str, parameter: str) -> Callable[[World, Runtime, int], bool]:
    """A lesson's success: ``feature`` of the mission's target holds at the end (or the level's mission is done).

    A sub-behaviour checked where a parent entered it (another level, whose mission is the parent's) succeeds
    by its own goal: T in front for ``goto``, held for ``pick_up``, open for ``open``.
    """

    def ok(world: World, runtime: Runtime, agent: int) -> bool:
        if _succeeded(world, runtime, agent):
            return True
        args = {"T": f"mission({parameter})"}
        a = np.array([agent])
        if feature == "is_open":
            return bool(world.compute("is_open", a, args)[0]) and bool(world.compute("facing", a, args)[0])
        return bool(world.compute(feature, a, args)[0])

    return ok


GOTO_FEATURES = (FeatureUse("facing", _t()), FeatureUse("way", _t()), FeatureUse("front_closed"),
                 FeatureUse("explore_way"))
"""What ``goto(T)`` reads: those its choice depends on (``_by_features``), no more. With the view's offsets, the
walk's length and the free cells around beside them, C4.5 split its few examples on readings unrelated to the
bot's choice (a GoToSeqS5R2 teaching's goto never split on ``way(T)`` at all)."""
APPROACH_FEATURES = (FeatureUse("front_beside", _t()), FeatureUse("drop_way", _t()), FeatureUse("explore_way"),
                     FeatureUse("front_closed"))
"""What ``approach(T)`` reads, for the same reason."""


def _goto(level: str) -> Lesson:
    return Lesson(
        hfa=HFA("goto", (State("left", "left"), State("right", "right"), State("forward", "forward"),
                         State("toggle", "toggle"), State("done", "done")),
                GOTO_FEATURES,
                parameters=("T",),
                doc="Go next to T and face it: follow the walk to it over what has been seen, else walk to face "
                    "what has not been seen yet (opening doors); done when T is in the cell in front."),
        policy=BotPolicy("goto"), episode_ticks=64, bindings={"T": "mission(T)"}, success=_reached("facing", "T"),
        make_world=_world(level),
    )


def _pickup() -> Lesson:
    return Lesson(
        hfa=HFA("pick_up", (State("goto", "goto", _t()), State("pickup", "pickup"), State("done", "done")),
                (FeatureUse("facing", _t()), FeatureUse("holding", _t()), FeatureUse("done")),
                parameters=("T",), doc="Go to T, pick it up; done when holding it."),
        policy=BotPolicy("pick_up"), episode_ticks=64, bindings={"T": "mission(T)"},
        success=_reached("holding", "T"),
        make_world=_world(LESSON_LEVELS["pick_up"]),
    )


def _open() -> Lesson:
    d = {"T": Param("D")}
    return Lesson(
        hfa=HFA("open", (State("goto", "goto", d), State("toggle", "toggle"), State("done", "done")),
                (FeatureUse("facing", d), FeatureUse("is_open", d), FeatureUse("front_locked"), FeatureUse("done")),
                parameters=("D",), doc="Go to door D, open it; done when it is open."),
        policy=BotPolicy("open", "D"), episode_ticks=200, bindings={"D": "mission(D)"},
        success=_reached("is_open", "D"),
        make_world=_world(LESSON_LEVELS["open"]),
    )


def _put_next_done(world: World, runtime: Runtime, agent: int) -> bool:
    """``put_next``'s success: the level's mission accomplished, or the mission's A lies next to its B."""
    if _succeeded(world, runtime, agent):
        return True
    return bool(world.compute("next_to", np.array([agent]), {"A": "mission(A)", "B": "mission(B)"})[0])


def _approach() -> Lesson:
    return Lesson(
        hfa=HFA("approach", (State("left", "left"), State("right", "right"), State("forward", "forward"),
                             State("done", "done")),
                APPROACH_FEATURES,
                parameters=("T",),
                doc="Go next to T: walk to face an empty cell beside a T (where a thing dropped lies next to it); "
                    "done when in front."),
        policy=BotPolicy("approach"), episode_ticks=64, bindings={"T": "mission(B)"},
        success=_reached("front_beside", "B"), make_world=_world(LESSON_LEVELS["approach"], "approach"),
    )


def _put_next() -> Lesson:
    a, b, ab = {"T": Param("A")}, {"T": Param("B")}, {"A": Param("A"), "B": Param("B")}
    return Lesson(
        hfa=HFA("put_next", (State("pick_up", "pick_up", a), State("approach", "approach", b),
                             State("drop", "drop"), State("done", "done")),
                (FeatureUse("holding", a), FeatureUse("next_to", ab), FeatureUse("front_beside", b),
                 FeatureUse("done")),
                parameters=("A", "B"),
                doc="Put A next to B: pick A up, go next to B (facing an empty cell beside it), drop A there; done "
                    "when A lies next to B."),
        policy=BotPolicy("put_next", "A"), episode_ticks=128, bindings={"A": "mission(A)", "B": "mission(B)"},
        success=_put_next_done, make_world=_world(LESSON_LEVELS["put_next"]),
    )


def _sequence(level: str, ticks: int) -> Lesson:
    steps = tuple(State(f"go{k}", "goto", {"T": "mission(T)" if k == 1 else f"mission{k}(T)"})
                  for k in range(1, MAX_STEPS + 1))
    return Lesson(
        hfa=HFA("sequence", (*steps, State("done", "done")),
                (FeatureUse("done"), FeatureUse("mission_steps"), FeatureUse("steps_done")),
                doc=f"Do the episode's mission, go to one target after another: goto reused with the target of "
                    f"each of its steps (1 to {MAX_STEPS}) in turn; done after the last."),
        policy=BotPolicy("sequence"), episode_ticks=ticks, success=_succeeded, make_world=_world(level),
    )


def _mission(level: str, ticks: int) -> Lesson:
    return Lesson(
        hfa=HFA("mission", (State("goto", "goto", {"T": "mission(T)"}), State("done", "done")), (FeatureUse("done"),),
                doc="Do the episode's mission: go to the object it names."),
        policy=BotPolicy("mission"), episode_ticks=ticks, success=_succeeded, make_world=_world(level),
    )


class BabyAIScenario(EnvScenario):
    """One BabyAI level, with the curriculum that teaches it from the env's actions (see the module)."""

    draws_itself = False

    @staticmethod
    def check(level: str) -> None:
        """DefinitionError when ``level`` is not a BabyAI level hitab has a curriculum for."""
        if level not in level_names():
            raise DefinitionError(f"unknown BabyAI level {level!r}; minigrid has {level_names()}")
        if level not in TAUGHT:
            raise DefinitionError(f"BabyAI level {level!r} has no curriculum in hitab yet; taught are {list(TAUGHT)}")

    def __init__(self, level: str) -> None:
        self.check(level)
        self.level = level
        make = _world(level)
        probe = make(0)
        ticks = int(probe.episode_limit or 64)
        if level in ("GoToRedBallGrey", "GoToObj"):
            curriculum: tuple[Lesson, ...] = (_goto(level),)
        elif level in _GOTO_LEVELS:
            curriculum = (_goto("GoToObj"), _mission(level, ticks))
        elif level == "PickupLoc":
            curriculum = (_goto("GoToObj"), _pickup())
        elif level == "PutNextLocal":
            curriculum = (_goto("GoToObj"), _pickup(), _approach(), _put_next())
        elif level in _SEQ_LEVELS:
            curriculum = (_goto("GoToObj"), _sequence(level, ticks))
        else:
            curriculum = (_goto("GoToObj"), _open())
        # The task is the level itself: its last lesson runs in the scenario's own world.
        spec = f"gymnasium:BabyAI-{level}-v0"
        super().__init__(spec, lambda copies, render=False: BabyAIWorld(level, copies=copies, verbs=VERBS.get(level)),
                         curriculum=curriculum, success=lambda w, a: bool(w.succeeded[int(w.copy_of[a])]),  # type: ignore[attr-defined]
                         max_ticks=ticks,
                         description=f"BabyAI's {level}: follow the mission shown above the grid "
                                     f"(e.g. {probe.missions[0].text!r}).")

    def make_world(self, seed: int, *, copies: int = 1) -> BabyAIWorld:
        return _world(self.level)(seed, copies=copies)

    def render_world(self, seed: int, *, copies: int = 1) -> BabyAIWorld:
        return self.make_world(seed, copies=copies)

    def episode_done(self, world: World) -> np.ndarray:
        assert isinstance(world, BabyAIWorld)
        return np.asarray(world.episode_over, dtype=bool)

    def option_values(self) -> dict[str, str]:
        return {}


def babyai_scenario(spec: str) -> BabyAIScenario:
    """The scenario of ``gymnasium:BabyAI-<Level>-v0``, its library registered as the basics of that name."""
    from hitab.model.library import register_basics

    sc = BabyAIScenario(level_of(spec))
    register_basics(spec, sc.library().copy, replace=True)  # a project saved on them reopens in a fresh process
    return sc


def babyai_scenarios(spec: str) -> Callable[[], BabyAIScenario]:
    """The factory of ``gymnasium:BabyAI-<Level>-v0`` (an unknown level, or one without a curriculum, refused now)."""
    BabyAIScenario.check(level_of(spec))

    def make() -> BabyAIScenario:
        return babyai_scenario(spec)

    return make

"""The arena's basic behaviours and features, run through the runtime as an HFA would run them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hitab.model.behaviours import Flag
from hitab.model.features import FeatureUse
from hitab.model.hfa import HFA, Rules, State
from hitab.model.runtime import Runtime
from hitab.world import Arena, ObjectSpec, RobotSpec, arena_basics
from hitab.world.basics import FACING

ROBOT = RobotSpec(radius=0.25, max_speed=0.5, max_turn=1.5, camera_range=5.0, sonar_range=3.0)


def arena(at: tuple[float, float, float], *objects: ObjectSpec, obstacles: tuple[tuple[float, float, float], ...] = (),
          n: int = 1) -> Arena:
    spec = RobotSpec(**{**ROBOT.__dict__, "start": at})
    return Arena(n, robots=spec, objects=list(objects), obstacles=obstacles, copies=n, seed=0)


def run(world: Arena, behaviour: str, ticks: int, bindings: dict[str, str] | None = None,
        library: object = None) -> Runtime:
    rt = Runtime(library or arena_basics(), world, behaviour=behaviour, bindings=bindings, seed=0)  # type: ignore[arg-type]
    rt.step(ticks)
    return rt


def thing(name: str, x: float, y: float, kind: str | None = None, **kw: object) -> ObjectSpec:
    return ObjectSpec(name, kind or name, radius=0.2, at=(x, y), **kw)  # type: ignore[arg-type]


def test_arena_basics_are_registered_with_their_parameters() -> None:
    from hitab.model.library import basics

    lib = basics("arena")
    names = set(lib.basic_behaviours)
    assert {"forward", "backward", "turn_left", "turn_right", "stop", "wander", "goto", "face", "flee"} <= names
    assert lib.get("goto").parameters == ("T",) and lib.get("forward").parameters == ()
    kinds = {f: lib.feature(f).kind.value for f in ("visible", "distance_to", "bearing_to", "near", "touching",
                                                  "sonar_front", "obstacle_ahead", "done", "failed")}
    assert kinds == {"visible": "boolean", "distance_to": "continuous", "bearing_to": "toroidal",
                     "near": "boolean", "touching": "boolean", "sonar_front": "continuous",
                     "obstacle_ahead": "boolean", "done": "boolean", "failed": "boolean"}


@pytest.mark.parametrize(
    ("behaviour", "dx", "dheading"),
    [("forward", 0.5, 0.0), ("backward", -0.25, 0.0), ("turn_left", 0.0, 1.5), ("turn_right", 0.0, -1.5),
     ("stop", 0.0, 0.0)],
)
def test_constant_behaviours_move_by_their_limits(behaviour: str, dx: float, dheading: float) -> None:
    w = arena((5, 5, 0))
    run(w, behaviour, 10)  # one second
    assert w.x[0] == pytest.approx(5 + dx)
    assert w.y[0] == pytest.approx(5.0)
    assert w.heading[0] == pytest.approx(dheading)


def test_goto_reaches_the_target_around_an_obstacle_and_raises_done() -> None:
    w = arena((2, 5, 0), thing("box", 8, 5), obstacles=((5, 5, 0.6),))
    rt = Runtime(arena_basics(), w, behaviour="goto", bindings={"T": "box"}, seed=0)
    side = 0.0
    for _ in range(400):
        rt.step()
        side = max(side, abs(float(w.y[0]) - 5.0))
        if rt.flag(0) == Flag.DONE:
            break
    assert rt.flag(0) == Flag.DONE
    assert math.hypot(w.x[0] - 8, w.y[0] - 5) <= 0.25 + 0.2 + 0.05 + 1e-9
    assert side > 0.6  # it went round the obstacle, which stood on the straight line
    assert w.bumps[0] <= 10  # steered around it, grazing it at most
    # Touching: it stands still.
    rt.step()
    assert w.v[0] == 0.0 and w.w[0] == 0.0


def test_goto_and_face_fail_when_the_target_is_absent() -> None:
    boss = ObjectSpec("boss", "boss", motion="visit", speed=0.3, appear=(500, 500))
    for b in ("goto", "face"):
        w = arena((5, 5, 0), boss)
        rt = run(w, b, 1, {"T": "boss"})
        assert rt.flag(0) == Flag.FAILED, b
        assert w.x[0] == 5.0 and w.heading[0] == 0.0


def test_face_turns_toward_the_target_and_raises_done() -> None:
    w = arena((5, 5, 0), thing("ball", 5, 8))  # straight to the left
    rt = Runtime(arena_basics(), w, behaviour="face", bindings={"T": "ball"}, seed=0)
    for _ in range(40):
        rt.step()
        if rt.flag(0) == Flag.DONE:
            break
    assert rt.flag(0) == Flag.DONE
    assert abs(float(w.sight("ball").bearing[0])) <= FACING
    assert w.x[0] == pytest.approx(5.0) and w.y[0] == pytest.approx(5.0)  # on the spot


def test_flee_runs_away_and_keeps_off_the_walls() -> None:
    w = arena((5, 5, 0), thing("boss", 6, 5))  # right behind... in front of it
    before = 1.0
    run(w, "flee", 100, {"T": "boss"})
    after = math.hypot(w.x[0] - 6, w.y[0] - 5)
    assert after > before + 3.0
    assert w.bumps[0] == 0
    w = arena((5, 5, 0), ObjectSpec("boss", "boss", motion="visit", speed=0.3, appear=(500, 500)))
    run(w, "flee", 20, {"T": "boss"})
    assert (w.x[0], w.y[0]) == (5.0, 5.0)  # nothing to flee: stands still


def test_wander_covers_the_room_without_bumping() -> None:
    n = 50
    w = arena((5, 5, 0), n=n)
    w.reset(3)  # random starts
    cells = set()
    rt = Runtime(arena_basics(), w, behaviour="wander", seed=3)
    for _ in range(600):
        rt.step()
        cells |= set(zip((w.x // 2).astype(int).tolist(), (w.y // 2).astype(int).tolist(), strict=True))
    assert len(cells) == 25  # every 2 m x 2 m cell of the room visited by someone
    assert w.bumps.sum() / n < 20  # a minute each, a few grazes at most
    assert np.all(np.abs(w.v) <= 0.5 + 1e-9)


def test_selectors_nearest_kind_and_named_home() -> None:
    w = arena((5, 5, 0), thing("home", 1, 1), thing("a", 7, 5, "intruder", capturable=True),
              thing("b", 5, 8, "intruder", capturable=True))
    s = w.sight("nearest(intruder)")
    assert s.distance[0] == pytest.approx(2.0) and s.bearing[0] == pytest.approx(0.0)
    assert w.compute("distance_to", np.array([0]), {"T": "home"})[0] == pytest.approx(math.hypot(4, 4))
    # Capture "a": the nearest intruder is now "b".
    w.x[0] = 6.6
    w._cache = {}
    w.apply(np.zeros((1, 2)))
    assert w.captures[0] == 1
    s = w.sight("nearest(intruder)")
    assert s.distance[0] == pytest.approx(math.hypot(1.6, 3.0))


def test_done_and_failed_features_reach_the_parent_hfa() -> None:
    """An HFA over goto: its done feature reads 1 when goto touches T, failed when T is absent."""
    lib = arena_basics()
    h = HFA(
        "fetch",
        (State("go", "goto", {"T": "box"}), State("rest", "stop"), State("give_up", "stop")),
        (FeatureUse("done"), FeatureUse("failed"), FeatureUse("distance_to", {"T": "box"})),
        transitions={"start": Rules([], otherwise="go"), "go": Rules([("done", "rest"), ("failed", "give_up")])},
    )
    lib.add(h)
    w = arena((5, 5, 0), thing("box", 6, 5, capturable=False))
    rt = Runtime(lib, w, behaviour="fetch", seed=0)
    seen = []
    for _ in range(60):
        rt.step()
        seen.append(rt.state_of(0))
    assert seen[0] == "go" and seen[-1] == "rest"
    k = seen.index("rest")
    assert all(s == "go" for s in seen[:k])
    assert rt.features(0)["done"] == 0.0  # cleared once it changed state
    boss = ObjectSpec("box", "box", motion="visit", speed=0.3, appear=(500, 500))
    w = arena((5, 5, 0), boss)
    rt = Runtime(lib, w, behaviour="fetch", seed=0)
    rt.step(3)
    assert rt.state_of(0) == "give_up"


def test_behaviours_run_a_batch_of_robots_each_within_its_own_limits() -> None:
    specs = [RobotSpec(**{**ROBOT.__dict__, "start": (2.0, 2.0 + 2 * i, 0.0), "max_speed": 0.1 * (i + 1)})
             for i in range(4)]
    w = Arena(4, robots=specs, copies=4, seed=0)
    run(w, "forward", 10)
    assert np.allclose(w.x - 2.0, [0.1, 0.2, 0.3, 0.4])

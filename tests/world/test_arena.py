"""The arena: the world interface, and its physics and sensors on cases computed by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hitab.errors import WorldError
from hitab.model.world import world_api_test
from hitab.scenarios.patrol import patrol_arena
from hitab.world import Arena, ObjectSpec, RobotSpec, arena_basics
from hitab.world.arena import AHEAD, CONTACT, wrap_angle

ROBOT = RobotSpec(radius=0.25, max_speed=0.5, max_turn=1.5, fov=math.pi / 3, camera_range=5.0, sonar_range=10.0)


def one(at: tuple[float, float, float] = (5.0, 5.0, 0.0), *objects: ObjectSpec, spec: RobotSpec = ROBOT,
        obstacles: tuple[tuple[float, float, float], ...] = (), occlusion: bool = True) -> Arena:
    """One robot at a fixed pose in an empty 10 m x 10 m room."""
    r = RobotSpec(**{**spec.__dict__, "start": at})
    return Arena(1, robots=r, objects=list(objects), obstacles=obstacles, occlusion=occlusion, seed=0)


def ball(x: float, y: float, **kw: object) -> ObjectSpec:
    return ObjectSpec("ball", "ball", radius=0.1, at=(x, y), **kw)  # type: ignore[arg-type]


def read(w: Arena, feature: str, target: str | None = None) -> float:
    args = {} if target is None else {"T": target}
    return float(w.compute(feature, np.array([0]), args)[0])


# ----------------------------------------------------------------------------- the interface


@pytest.mark.parametrize(
    "make",
    [
        lambda: patrol_arena(3),
        lambda: patrol_arena(3, copies=7),
        lambda: patrol_arena(3, copies=2, robots_per_copy=3, intruders=2),
        lambda: patrol_arena(3, copies=3, noise=0.05),
        lambda: one((5, 5, 0), ball(7, 5, kickable=True)),
    ],
    ids=["patrol", "copies", "teams", "noisy", "kickable"],
)
def test_arena_passes_world_api_test(make: object) -> None:
    world = make()  # type: ignore[operator]
    world_api_test(world, seed=11, behaviours=list(arena_basics().basic_behaviours.values()))


def test_targets_are_object_names_and_kind_selectors() -> None:
    w = patrol_arena(0, intruders=2)
    assert w.targets() == ["home", "intruder0", "intruder1", "boss", "nearest(boss)", "nearest(home)",
                           "nearest(intruder)"]
    with pytest.raises(WorldError, match="unknown target 'nearest\\(dragon\\)'"):
        w.sight("nearest(dragon)")
    with pytest.raises(WorldError, match="needs its parameter 'T'"):
        w.compute("visible", np.array([0]), {})


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"n_agents": 0}, "at least one robot"),
        ({"n_agents": 5, "copies": 2}, "multiple of copies"),
        ({"size": (0.0, 3.0)}, "size must be positive"),
        ({"objects": [ObjectSpec("a", "x"), ObjectSpec("a", "y")]}, "unique"),
        ({"random_obstacles": 3, "size": (2.0, 2.0)}, "too small for random obstacles"),
        ({"robots": [RobotSpec(), RobotSpec()]}, "one RobotSpec or one per robot"),
    ],
)
def test_bad_arenas_say_what_is_wrong(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(WorldError, match=message):
        Arena(**kwargs)  # type: ignore[arg-type]


def test_bad_specs_say_what_is_wrong() -> None:
    with pytest.raises(WorldError, match=r"RobotSpec\.max_speed must be positive\. Got -1"):
        RobotSpec(max_speed=-1)
    with pytest.raises(WorldError, match="motion must be one of"):
        ObjectSpec("a", "a", motion="fly")
    with pytest.raises(WorldError, match="must not look like a selector"):
        ObjectSpec("nearest_x", "a")
    with pytest.raises(WorldError, match="shape \\(1, 2\\)"):
        one().apply(np.zeros((2, 2)))


# ----------------------------------------------------------------------------- camera


def test_camera_sees_ahead_within_range_and_field_of_view() -> None:
    w = one((5, 5, 0), ball(8, 5))
    assert read(w, "distance_to", "ball") == pytest.approx(3.0)
    assert read(w, "bearing_to", "ball") == pytest.approx(0.0)
    assert read(w, "visible", "ball") == 1.0
    # 29 degrees to the left is inside a 60 degree field of view, 31 degrees is not.
    for deg, seen in [(29, 1.0), (31, 0.0), (-29, 1.0), (-31, 0.0)]:
        a = math.radians(deg)
        w = one((5, 5, 0), ball(5 + 3 * math.cos(a), 5 + 3 * math.sin(a)))
        assert read(w, "bearing_to", "ball") == pytest.approx(a)
        assert read(w, "visible", "ball") == seen, deg
    short = RobotSpec(**{**ROBOT.__dict__, "camera_range": 2.5})
    w = one((5, 5, 0), ball(8, 5), spec=short)
    assert read(w, "visible", "ball") == 0.0 and read(w, "distance_to", "ball") == pytest.approx(3.0)


def test_bearing_is_relative_to_the_heading_and_wraps_at_pi() -> None:
    w = one((5, 5, math.pi / 2), ball(5, 8))  # facing up, ball above
    assert read(w, "bearing_to", "ball") == pytest.approx(0.0)
    w = one((5, 5, math.pi / 2), ball(2, 5))  # ball to the left of a robot facing up
    assert read(w, "bearing_to", "ball") == pytest.approx(math.pi / 2)
    above = one((5, 5, 0), ball(2, 5.001))
    below = one((5, 5, 0), ball(2, 4.999))
    assert read(above, "bearing_to", "ball") == pytest.approx(math.pi, abs=1e-3)
    assert read(below, "bearing_to", "ball") == pytest.approx(-math.pi, abs=1e-3)
    assert arena_basics().feature("bearing_to").kind.value == "toroidal"
    assert arena_basics().feature("bearing_to").period == pytest.approx(2 * math.pi)
    assert wrap_angle(3 * math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-3 * math.pi / 2) == pytest.approx(math.pi / 2)


def test_obstacles_hide_what_is_behind_them_unless_occlusion_is_off() -> None:
    w = one((2, 5, 0), ball(8, 5), obstacles=((5, 5, 0.5),), spec=RobotSpec(**{**ROBOT.__dict__, "camera_range": 9}))
    assert read(w, "visible", "ball") == 0.0
    assert read(w, "distance_to", "ball") == pytest.approx(6.0)  # still tracked
    w = one((2, 5, 0), ball(8, 5), obstacles=((5, 5, 0.5),), occlusion=False,
            spec=RobotSpec(**{**ROBOT.__dict__, "camera_range": 9}))
    assert read(w, "visible", "ball") == 1.0


def test_absent_targets_read_far_and_zero() -> None:
    w = one((5, 5, 0), ObjectSpec("boss", "boss", motion="visit", speed=0.3, appear=(50, 50)))
    assert read(w, "present", "boss") == 0.0
    assert read(w, "visible", "boss") == 0.0
    assert read(w, "distance_to", "boss") == pytest.approx(w.far) == pytest.approx(math.hypot(10, 10))
    assert read(w, "bearing_to", "boss") == 0.0
    assert read(w, "near", "boss") == 0.0 and read(w, "touching", "boss") == 0.0


def test_near_and_touching() -> None:
    # near radius 1 m; touching when bodies (0.25 + 0.1) are within CONTACT.
    for x, near, touching in [(6.2, 0.0, 0.0), (5.9, 1.0, 0.0), (5.0 + 0.35 + CONTACT - 1e-6, 1.0, 1.0)]:
        w = one((5, 5, 0), ball(x, 5))
        assert (read(w, "near", "ball"), read(w, "touching", "ball")) == (near, touching), x


# ----------------------------------------------------------------------------- sonar, walls, obstacles


def test_sonars_measure_free_space_to_walls_and_obstacles() -> None:
    w = one((5, 5, 0))
    d = 5.0 - 0.25
    diag = 5.0 / math.sin(math.pi / 4) - 0.25
    assert read(w, "sonar_front") == pytest.approx(d)
    assert read(w, "sonar_back") == pytest.approx(d)
    assert read(w, "sonar_left") == pytest.approx(diag)
    assert read(w, "sonar_right") == pytest.approx(diag)
    w = one((5, 5, 0), obstacles=((7, 5, 0.5),))
    assert read(w, "sonar_front") == pytest.approx(2.0 - 0.5 - 0.25)
    assert read(w, "obstacle_ahead") == 0.0
    w = one((6.0, 5, 0), obstacles=((7, 5, 0.5),))
    assert read(w, "sonar_front") == pytest.approx(0.25) and AHEAD > 0.25
    assert read(w, "obstacle_ahead") == 1.0
    capped = one((5, 5, 0), spec=RobotSpec(**{**ROBOT.__dict__, "sonar_range": 3.0}))
    assert read(capped, "sonar_front") == pytest.approx(3.0)
    assert np.allclose(capped.proximity(np.array([0]), (0, 3), 1.0), [[1.0, 1.0]])


def test_sonar_sees_other_robots_of_the_same_copy_only() -> None:
    specs = [RobotSpec(**{**ROBOT.__dict__, "start": p}) for p in [(2, 5, 0), (5, 5, math.pi), (2, 5, 0), (9, 9, 0)]]
    w = Arena(4, robots=specs, copies=2, seed=0)
    front = w.compute("sonar_front", np.arange(4), {})
    assert front[0] == pytest.approx(3.0 - 0.5)  # robot 1 is 3 m ahead, centre to centre
    assert front[1] == pytest.approx(3.0 - 0.5)
    # Robot 1 stands on robot 2's ray too, but in the other copy: robot 2 sees the wall.
    assert front[2] == pytest.approx(10 - 2 - 0.25)


def test_walls_and_obstacles_stop_robots_and_count_bumps() -> None:
    w = one((9.5, 5, 0))
    for _ in range(20):
        w.apply(np.array([[0.5, 0.0]]))
    assert w.x[0] == pytest.approx(10 - 0.25)
    assert w.bumped[0] and w.bumps[0] > 10
    assert read(w, "bumped") == 1.0
    w = one((5, 5, 0), obstacles=((7, 5, 0.5),))
    for _ in range(80):
        w.apply(np.array([[0.5, 0.0]]))
    assert math.hypot(w.x[0] - 7, w.y[0] - 5) == pytest.approx(0.75, abs=1e-6)
    assert w.bumps[0] > 0


def test_random_obstacles_leave_a_passable_gap() -> None:
    w = patrol_arena(0, copies=300)
    gap = w.obstacle_gap
    assert gap == pytest.approx(2 * 0.25 + 0.3)
    ob = w.obstacles
    for i in range(ob.shape[1]):
        x, y, r = ob[:, i, 0], ob[:, i, 1], ob[:, i, 2]
        assert ((x - r >= gap - 1e-9) & (x + r <= 10 - gap + 1e-9)).mean() > 0.99
        assert ((y - r >= gap - 1e-9) & (y + r <= 10 - gap + 1e-9)).mean() > 0.99
        for j in range(i):
            d = np.hypot(x - ob[:, j, 0], y - ob[:, j, 1]) - r - ob[:, j, 2]
            assert (d >= gap - 1e-9).mean() > 0.99


def test_speed_and_turn_limits_clip_actions() -> None:
    w = one((5, 5, 0))
    w.apply(np.array([[10.0, 10.0]]))
    assert w.v[0] == pytest.approx(0.5) and w.w[0] == pytest.approx(1.5)
    assert w.heading[0] == pytest.approx(0.15)
    # The robot moves along the mean heading of the tick.
    assert w.x[0] == pytest.approx(5 + 0.05 * math.cos(0.075))
    assert w.y[0] == pytest.approx(5 + 0.05 * math.sin(0.075))
    w.apply(np.array([[-10.0, -10.0]]))
    assert w.v[0] == pytest.approx(-0.5) and w.w[0] == pytest.approx(-1.5)
    w.apply(np.array([[np.nan, np.inf]]))
    assert w.v[0] == 0.0 and w.w[0] == 0.0
    assert w.tick == 3


def test_sensor_noise_off_is_exact_and_on_is_seeded_and_unbiased() -> None:
    exact = one((5, 5, 0), ball(8, 5))
    assert read(exact, "distance_to", "ball") == 3.0
    noisy_spec = RobotSpec(**{**ROBOT.__dict__, "sensor_noise": 0.1})
    n = 2000
    specs = [RobotSpec(**{**noisy_spec.__dict__, "start": (5.0, 5.0, 0.0)})] * n

    def world(seed: int) -> Arena:
        return Arena(n, robots=specs, objects=[ball(8, 5)], copies=n, seed=seed)

    a, b, c = world(1), world(1), world(2)
    d = a.compute("distance_to", np.arange(n), {"T": "ball"})
    assert 0.25 < d.std() < 0.35 and abs(d.mean() - 3.0) < 0.03
    b.compute("sonar_front", np.arange(n), {})  # asked in another order: same readings
    assert np.array_equal(b.compute("distance_to", np.arange(n), {"T": "ball"}), d)
    assert not np.array_equal(c.compute("distance_to", np.arange(n), {"T": "ball"}), d)
    bearing = a.compute("bearing_to", np.arange(n), {"T": "ball"})
    assert 0.07 < bearing.std() < 0.13


def test_actuator_noise_spreads_motion() -> None:
    n = 500
    spec = RobotSpec(**{**ROBOT.__dict__, "actuator_noise": 0.2, "start": (5.0, 5.0, 0.0)})
    w = Arena(n, robots=spec, copies=n, seed=4)
    w.apply(np.tile([0.5, 0.0], (n, 1)))
    assert 0.07 < (w.v / 0.5).std() < 0.13 * 2
    assert w.w.std() > 0.2


# ----------------------------------------------------------------------------- events and copies


def test_capture_delivery_and_violations() -> None:
    w = one(
        (5, 5, 0),
        ObjectSpec("intruder", "intruder", radius=0.2, at=(5.4, 5.0), capturable=True, respawn=3),
        ObjectSpec("home", "home", radius=0.5, at=(3.0, 5.0), base=True),
        ObjectSpec("boss", "boss", radius=0.3, at=(5.0, 8.0), reach=1.0),
    )
    assert read(w, "touching", "intruder") == 1.0
    w.apply(np.zeros((1, 2)))
    assert w.captures[0] == 1 and w.carrying[0] == 1 and not w.present[0, 0]
    assert read(w, "carrying") == 1.0 and read(w, "present", "intruder") == 0.0
    w.apply(np.zeros((1, 2)))
    assert not w.present[0, 0]
    w.apply(np.zeros((1, 2)))
    assert w.present[0, 0] and w.tick == 3  # back 3 ticks after the capture, somewhere else
    assert math.dist(w.obj_pos[0, 0], (5.4, 5.0)) > 0.01
    w.x[0] = 3.6
    w._cache = {}
    w.apply(np.zeros((1, 2)))
    assert w.delivered[0] == 1 and w.carrying[0] == 0 and w.first_delivery[0] == w.tick - 1
    assert w.violations[0] == 0
    w.x[0], w.y[0] = 5.0, 7.2  # 0.8 m from the boss, whose reach is 1 m
    w.apply(np.zeros((1, 2)))
    assert w.violations[0] == 1


def test_copies_are_independent_episodes() -> None:
    w = patrol_arena(5, copies=4)
    acts = np.zeros((4, 2))
    acts[0] = [0.5, 0.3]
    before = w.x.copy(), w.y.copy()
    for _ in range(10):
        w.apply(acts)
    assert w.x[0] != before[0][0]
    assert np.array_equal(w.x[1:], before[0][1:]) and np.array_equal(w.y[1:], before[1][1:])
    # Each copy has its own obstacles and objects.
    assert not np.allclose(w.obstacles[0], w.obstacles[1])
    assert w.copy_of.tolist() == [0, 1, 2, 3]


def test_same_seed_same_world_different_seed_different_world() -> None:
    a, b, c = patrol_arena(9, copies=3), patrol_arena(9, copies=3), patrol_arena(10, copies=3)
    assert np.array_equal(a.obstacles, b.obstacles) and np.array_equal(a.x, b.x)
    assert not np.array_equal(a.x, c.x)
    rng = np.random.default_rng(0)
    for _ in range(200):
        m = rng.uniform(-1, 1, (3, 2))
        a.apply(m)
        b.apply(m)
    assert np.array_equal(a.obj_pos, b.obj_pos) and np.array_equal(a.heading, b.heading)


def test_sonar_of_a_crowd_agrees_with_each_robot_alone() -> None:
    """Rays cast for many robots at once (gathering the few near an obstacle) match rays cast one by one."""
    w = patrol_arena(2, copies=400)
    every = w.sonar()
    prox = w.proximity(np.arange(400), (0, 1, 2), 1.2)
    for i in range(0, 400, 7):
        alone = np.array([w._cast(np.array([i]), j)[0] for j in range(4)])
        assert np.allclose(alone, every[i]), i
        assert np.allclose(np.minimum(alone[:3], 1.2), prox[i]), i
    assert (every < 3.0 - 1e-9).any()  # some rays do meet obstacles and walls

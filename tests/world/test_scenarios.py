"""Scenarios: registry, success measures, vectorised evaluation, determinism, rendering."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from hitab.errors import DefinitionError, WorldError
from hitab.model.jsonfmt import hfa_to_json
from hitab.model.runtime import Runtime
from hitab.scenarios import evaluate, oracle_library, scenario, scenario_names
from hitab.scenarios.base import lesson_world, takes_copies
from hitab.store.project import Project
from hitab.teach.demonstrator import Demonstrator
from hitab.teach.session import Session
from hitab.world import Arena, ObjectSpec, RobotSpec
from hitab.world.render import draw, record, render_gif, render_png, snapshot


def test_registry_knows_servo_and_patrol_and_names_the_unknown() -> None:
    assert {"servo", "patrol"} <= set(scenario_names())
    sc = scenario("patrol")
    assert [x.name for x in sc.curriculum] == ["capture", "return_home", "evade", "patrol"]
    assert sc.monolithic.name == "patrol_flat"
    assert [x.name for x in scenario("servo").curriculum] == ["approach_ball", "servo"]
    with pytest.raises(WorldError, match="unknown scenario 'chess'"):
        scenario("chess")
    with pytest.raises(DefinitionError, match="no lesson 'fly'"):
        sc.lesson("fly")


def test_servo_success_means_stopped_within_reach_of_the_ball() -> None:
    sc = scenario("servo")
    w = sc.make_world(0)
    assert isinstance(w, Arena)
    rt = Runtime(sc.library(), w, behaviour="stop", seed=0)
    bx, by = w.obj_pos[0, 0]
    w.x[0], w.y[0] = bx + 0.4, by
    w._cache = {}
    rt.step()
    assert sc.success(w, rt, 0) and sc.episode_done(w).tolist() == [True]
    w.x[0] = bx + 0.7
    w._cache = {}
    assert not sc.success(w, rt, 0)
    w.x[0] = bx + 0.4
    w._cache = {}
    w.apply(np.array([[0.1, 0.0]]))  # moving: not yet
    assert not sc.success(w, rt, 0)


def test_patrol_success_needs_a_delivery_and_no_violation() -> None:
    sc = scenario("patrol")
    w = sc.make_world(0, copies=3)
    assert isinstance(w, Arena)
    rt = Runtime(sc.library(), w, behaviour="stop", seed=0)
    w.delivered[:] = [1, 1, 0]
    w.violations[:] = [0, 2, 0]
    assert [sc.success(w, rt, a) for a in range(3)] == [True, False, False]
    assert sc.episode_done(w).tolist() == [False, False, False]  # the boss has not been and gone
    w.phase[:, w.object_names.index("boss")] = 3
    assert sc.episode_done(w).tolist() == [True, True, False]


@pytest.mark.parametrize("name", ["servo", "patrol"])
def test_oracle_curriculum_succeeds_on_fresh_episodes(name: str) -> None:
    """The demonstrator's own policy, run as the transition functions, solves the task: the goal is reachable."""
    sc = scenario(name)
    ev = evaluate(sc, episodes=40, first_seed=500)
    assert ev.rate >= 0.95, ev.failed
    flat = evaluate(sc, lesson=sc.monolithic.name, episodes=40, first_seed=500)
    assert flat.rate >= 0.95, flat.failed


def test_evaluate_runs_batches_of_copies_and_reports_each_episode() -> None:
    sc = scenario("servo")
    ev = evaluate(sc, episodes=25, first_seed=7, batch=10)
    assert len(ev.successes) == 25
    assert ev.seeds == (7,) * 10 + (8,) * 10 + (9,) * 5
    assert ev.copies == tuple(range(10)) * 2 + tuple(range(5))
    assert all(0 < t <= sc.max_ticks for t in ev.ticks)
    assert str(ev).startswith("servo: ")
    with pytest.raises(DefinitionError, match="at least one episode"):
        evaluate(sc, episodes=0)
    # An episode is judged the moment it is over, as it would be run alone.
    single = evaluate(sc, episodes=1, first_seed=7, batch=1)
    assert single.ticks[0] == ev.ticks[0] or single.successes[0]


def test_evaluate_falls_back_to_one_episode_a_world_for_worlds_without_copies() -> None:
    sc = scenario("servo")
    les = sc.curriculum[0]
    seed_only = type(les)(les.hfa, les.policy, 300, success=les.success, make_world=lambda seed: sc.make_world(seed))
    assert not takes_copies(seed_only.make_world)  # type: ignore[arg-type]
    assert takes_copies(sc.make_world)
    sc.curriculum = (seed_only, sc.curriculum[1])
    ev = evaluate(sc, lesson="approach_ball", episodes=3, first_seed=0)
    assert ev.seeds == (0, 1, 2) and ev.copies == (0, 0, 0)
    with pytest.raises(DefinitionError, match="cannot hold copies"):
        lesson_world(sc, seed_only, 0, copies=4)


def test_lessons_run_in_their_own_worlds() -> None:
    sc = scenario("patrol")
    w = lesson_world(sc, sc.lesson("evade"), 3, copies=2)
    assert isinstance(w, Arena)
    assert "intruder" not in w.object_names and "boss" in w.object_names and w.copies == 2
    ev = evaluate(sc, lesson="evade", episodes=40, first_seed=3)
    assert ev.rate >= 0.9, ev.failed


def test_same_seed_same_trajectory() -> None:
    sc = scenario("patrol")
    lib = oracle_library(sc)

    def trajectory(seed: int) -> np.ndarray:
        w = sc.make_world(seed, copies=4)
        assert isinstance(w, Arena)
        rt = Runtime(lib, w, behaviour="patrol", seed=seed)
        out = []
        for _ in range(300):
            rt.step()
            out.append(np.concatenate([w.x, w.y, w.heading, w.obj_pos.ravel()]))
        return np.array(out)

    a, b, c = trajectory(4), trajectory(4), trajectory(5)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_same_seed_same_examples_and_same_learned_trees(tmp_path: Path) -> None:
    def teach(path: Path) -> tuple[list[tuple[str, str, str]], dict[str, object]]:
        sc = scenario("servo")
        s = Session(Project.open(path), sc.make_world(2), basics=sc.library(), seed=2)
        Demonstrator(sc, seed=2).teach(s)
        exs = [(e.from_state, e.to_state, e.kind.value, *tuple(sorted(e.features.items()))) for e in s.project.examples()]
        trees = {n: hfa_to_json(s.library.hfa(n)) for n in ("approach_ball", "servo")}
        s.close()
        return exs, trees  # type: ignore[return-value]

    a, b = teach(tmp_path / "a.hitab"), teach(tmp_path / "b.hitab")
    assert a[0] == b[0] and len(a[0]) > 4
    assert a[1] == b[1]
    assert any(t["kind"] == "learned" for t in a[1]["approach_ball"]["transitions"].values())  # type: ignore[index]


# ----------------------------------------------------------------------------- rendering


def _world() -> Arena:
    spec = RobotSpec(start=(3.0, 4.0, math.pi / 2))
    objs = [ObjectSpec("home", "home", radius=0.5, at=(8.0, 8.0), base=True),
            ObjectSpec("intruder", "intruder", at=(6.0, 2.0)),
            ObjectSpec("boss", "boss", radius=0.3, at=(2.0, 8.0), reach=1.0)]
    return Arena(1, robots=spec, objects=objs, obstacles=[(7.0, 5.0, 0.6)], seed=0)


def test_draw_puts_robots_objects_and_obstacles_where_they_are() -> None:
    w = _world()
    rt = Runtime(oracle_library(scenario("patrol")), w, behaviour="patrol", seed=0)
    rt.step()
    f = snapshot(w, rt)
    assert f.labels == ("evade/run",)  # the boss stands in the room
    img = draw(f, size=480)
    assert img.mode == "RGB" and img.size == (480, 480 + 16)
    scale = 460 / 10

    def at(x: float, y: float) -> tuple[int, int, int]:
        return img.getpixel((round(10 + x * scale), round(10 + (10 - y) * scale)))  # type: ignore[return-value]

    assert at(float(w.x[0]) - 0.08, float(w.y[0]) - 0.08) == (40, 90, 200)  # the robot's body
    assert at(6.0, 2.0) == (215, 40, 40)  # the intruder
    assert at(2.0, 8.0) == (130, 50, 170)  # the boss
    assert at(7.0, 5.0) == (150, 150, 150)  # the obstacle
    assert at(5.0, 0.5) == (246, 244, 238)  # empty floor


def test_png_and_gif_files_are_valid_images(tmp_path: Path) -> None:
    w = _world()
    rt = Runtime(oracle_library(scenario("patrol")), w, behaviour="patrol", seed=0)
    frames = record(rt, 30, every=3)
    assert len(frames) == 11 and frames[-1].tick == 30
    png = render_png(frames[-1], tmp_path / "last.png", size=320)
    gif = render_gif(frames, tmp_path / "run.gif", size=320, fps=20)
    with Image.open(png) as im:
        assert im.format == "PNG" and im.size == (320, 336)
    with Image.open(gif) as im:
        assert im.format == "GIF" and im.n_frames == 11 and im.info["loop"] == 0
        assert im.info["duration"] == 50
    with pytest.raises(ValueError, match="at least one frame"):
        render_gif([], tmp_path / "none.gif")


def test_labels_near_the_right_wall_are_written_on_the_left() -> None:
    w = Arena(1, robots=RobotSpec(start=(9.6, 5.0, math.pi)), seed=0)
    rt = Runtime(oracle_library(scenario("patrol")), w, behaviour="wander", seed=0)
    img = draw(snapshot(w, rt), size=480)
    scale = 460 / 10
    cx, cy = round(10 + 9.6 * scale), round(10 + 5.0 * scale)
    body = 0.25 * scale + 3  # the robot's outline is dark too
    dark = [x for x in range(13, img.size[0] - 13) for y in range(cy - 8, cy + 8)  # inside the walls
            if sum(img.getpixel((x, y))) < 200 and abs(x - cx) > body]  # type: ignore[arg-type]
    assert dark and max(dark) < cx and min(dark) > cx - 80


def test_run_episodes_judges_any_behaviour_on_the_whole_task() -> None:
    from hitab.scenarios.base import run_episodes

    sc = scenario("servo")
    lib = oracle_library(sc)
    ev = run_episodes(sc, lib, "servo_flat", episodes=12, first_seed=3, batch=5)
    assert ev.behaviour == "servo_flat" and ev.rate == 1.0 and ev.seeds == (3,) * 5 + (4,) * 5 + (5,) * 2
    idle = run_episodes(sc, lib, "stop", episodes=4, ticks=20)
    assert idle.rate == 0.0 and idle.ticks == (20, 20, 20, 20)
    with pytest.raises(DefinitionError, match="at least one tick"):
        run_episodes(sc, lib, "stop", episodes=1, ticks=0)

"""Gymnasium and PettingZoo environments as hitab worlds: the World contract, teaching, teams."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from hitab.adapters import Action, GymWorld, Observed, ParallelWorld
from hitab.errors import DefinitionError, WorldError
from hitab.model import world_api_test
from hitab.model.features import FeatureKind
from hitab.scenarios import scenario
from hitab.scenarios.base import evaluate, oracle_library
from hitab.scenarios.envs import SpreadScenario, mountain_car, spread_world
from hitab.store import Project
from hitab.teach import Session
from hitab.teach.demonstrator import CLASSIC, Demonstrator


def _behaviours(world: GymWorld | ParallelWorld) -> list:
    return list(world.library().basic_behaviours.values())


def test_gym_world_passes_world_api_test_with_declared_features() -> None:
    w = GymWorld("MountainCar-v0", copies=3)
    assert w.feature_names() == ["position", "velocity"] and w.n_agents == 3
    world_api_test(w, behaviours=_behaviours(w))
    # Declared by index and by function, with kinds; a constant continuous action.
    w = GymWorld("MountainCarContinuous-v0", copies=2, features=[
        Observed("x", 0), Observed("right_of_valley", lambda o, a: o[:, 0] > -0.5, FeatureKind.BOOLEAN),
        Observed("phase", lambda o, a: np.arctan2(o[:, 1], o[:, 0]), FeatureKind.TOROIDAL, period=2 * math.pi),
    ], actions=[Action("push", [1.0]), Action("brake", lambda o, a: -np.sign(o[:, 1:2]))])
    world_api_test(w, behaviours=_behaviours(w))
    lib = w.library()
    assert lib.feature("right_of_valley").kind is FeatureKind.BOOLEAN and lib.feature("phase").period == 2 * math.pi
    assert lib.basics == "gymnasium:MountainCarContinuous-v0"


def test_gym_world_refuses_what_it_cannot_do() -> None:
    with pytest.raises(DefinitionError, match="reads column 5; observations have 2"):
        GymWorld("MountainCar-v0", features=[Observed("x", 5)])
    with pytest.raises(DefinitionError, match="not one of the env's actions"):
        GymWorld("MountainCar-v0", actions=[Action("warp", 7)])
    with pytest.raises(DefinitionError, match="declare the behaviours"):
        GymWorld("Pendulum-v1")
    with pytest.raises(WorldError, match="cannot make 'NoSuchEnv-v9'"):
        GymWorld("NoSuchEnv-v9")
    with pytest.raises(WorldError, match="cannot import the PettingZoo env module"):
        ParallelWorld("no_such_package.env_v0")


def test_parallel_world_passes_world_api_test_with_targets() -> None:
    w = spread_world(copies=2)
    assert w.n_agents == 6 and w.targets() == ["landmark_0", "landmark_1", "landmark_2", "nearest(landmark)"]
    world_api_test(w, behaviours=_behaviours(w))
    near = w.compute("distance", np.arange(6), {"L": "nearest(landmark)"})
    each = np.stack([w.compute("distance", np.arange(6), {"L": f"landmark_{k}"}) for k in range(3)])
    assert np.allclose(near, each.min(axis=0))


def test_mountain_car_taught_by_the_demonstrator(tmp_path: Path) -> None:
    sc = scenario("gymnasium:MountainCar-v0")
    s = Session(Project.open(tmp_path / "car.hitab"), sc.make_world(0), basics=sc.library())
    (res,) = Demonstrator(sc, seed=0).teach(s)
    assert res.learned and res.examples <= 40, res
    ev = evaluate(sc, s.library, lesson="climb", episodes=100, first_seed=1_000_000)
    assert ev.rate >= 0.8, ev  # good enough: three check episodes in a row succeeded
    # The first experiments' protocol (every disagreement corrected, three rounds without any) gets further.
    s2 = Session(Project.open(tmp_path / "car2.hitab"), sc.make_world(0), basics=sc.library())
    (classic,) = Demonstrator(sc, seed=0, **CLASSIC).teach(s2)
    assert classic.learned and classic.examples <= 40
    assert evaluate(sc, s2.library, lesson="climb", episodes=100, first_seed=1_000_000).rate >= 0.9
    s2.close()
    s.close()
    # The project reopens on the env's basics by name, in a fresh registry lookup.
    with Project.open(tmp_path / "car.hitab") as p:
        assert p.meta("basics") == "gymnasium:MountainCar-v0"
        from hitab.teach.projectlib import project_library

        assert "climb" in project_library(p).hfas


def test_oracle_curricula_do_what_their_lessons_say() -> None:
    car = mountain_car()
    assert evaluate(car, oracle_library(car, monolithic=False), lesson="climb", episodes=20).rate == 1.0
    sp = SpreadScenario()
    lib = oracle_library(sp, monolithic=False)
    team, team_frac = sp.run_episodes(lib, episodes=30, first_seed=7)
    alone, alone_frac = sp.run_episodes(lib, episodes=30, first_seed=7, how="alone")
    _, rand_frac = sp.run_episodes(lib, episodes=30, first_seed=7, how="random")
    assert team_frac > alone_frac + 0.2 and alone_frac > rand_frac, (team_frac, alone_frac, rand_frac)
    assert team.rate > alone.rate


def test_cli_demo_and_run_on_an_environment(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from hitab.cli import main

    proj, gif = str(tmp_path / "car.hitab"), str(tmp_path / "car.gif")
    assert main(["demo", "gymnasium:MountainCar-v0", "--project", proj, "--quiet", "--episodes", "20"]) == 0
    rate = re.search(r"success rate: (\d\.\d\d) over 20 fresh episodes of climb", capsys.readouterr().out)
    assert rate is not None and float(rate.group(1)) >= 0.8
    assert main(["run", proj, "climb", "--scenario", "gymnasium:MountainCar-v0", "--episodes", "10",
                 "--render", gif, "--every", "20", "--quiet"]) == 0
    out = capsys.readouterr().out
    ran = re.search(r"climb on gymnasium:MountainCar-v0: (\d+)/10 episodes succeeded", out)
    assert ran is not None and int(ran.group(1)) >= 7 and "drawn by the environment" in out
    from PIL import Image

    with Image.open(gif) as im:
        assert im.n_frames >= 3 and im.size == (600, 400)
    assert main(["run", proj, "climb", "--scenario", "gymnasium:NoSuchEnv-v9"]) == 1
    assert "cannot make 'NoSuchEnv-v9'" in capsys.readouterr().err

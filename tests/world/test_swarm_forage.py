"""swarm-forage: heavy boxes, membership lent and given back tick by tick, the hierarchy kept, the hand-coded swarm."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hitab.errors import WorldError
from hitab.model.runtime import Runtime
from hitab.model.world import world_api_test
from hitab.scenarios import scenario
from hitab.scenarios.base import oracle_library
from hitab.scenarios.swarm_baseline import HandCodedSwarm, run_baseline
from hitab.scenarios.swarm_forage import (
    HIERARCHIES,
    SwarmForageScenario,
    check_hierarchy,
    regular_parents,
    swarm_team,
)
from hitab.world.swarm import BEHAVIOURS, GRIP, SwarmField


def test_the_field_honours_the_world_interface() -> None:
    world = SwarmField(12, size=80.0, boxes=[1, 5, 25], seed=3)
    world_api_test(world, behaviours=[b() for b in BEHAVIOURS])


def test_the_four_hierarchies_have_the_published_sizes() -> None:
    for name, foragers, tops, boxes in (("L1", 50, 10, 10), ("L2", 50, 2, 10), ("L3", 625, 5, 31),
                                        ("L4", 3125, 5, 161)):
        h = HIERARCHIES[name]
        assert (h.foragers, h.tops, len(h.needs)) == (foragers, tops, boxes)
        parents = regular_parents(h.foragers, h.levels)
        assert len(np.unique(parents[-1])) == tops
    with pytest.raises(Exception, match="unknown swarm hierarchy"):
        SwarmForageScenario("L9")
    assert scenario("swarm-forage", hierarchy="L3").n_agents == 625
    with pytest.raises(WorldError, match="does not take"):
        scenario("forage", hierarchy="L3")


def _ring(world: SwarmField, agents: np.ndarray, box: int) -> None:
    """Put ``agents`` just outside box ``box``'s edge, within gripping reach."""
    a = np.linspace(0, 2 * math.pi, len(agents), endpoint=False)
    r = world.radius[box] + GRIP / 2
    world.x[agents] = world.bx[box] + r * np.cos(a)
    world.y[agents] = world.by[box] + r * np.sin(a)
    world.invalidate()


def test_a_box_needing_625_moves_only_when_625_are_attached() -> None:
    world = SwarmField(700, size=300.0, boxes=[625], seed=1)
    _ring(world, np.arange(625), 0)
    grip = np.zeros((700, 3))
    grip[:624, 2] = 1.0
    world.apply(grip)
    assert world.n_attached[0] == 624
    where = (world.bx[0], world.by[0])
    # Everyone attached pulls the same way at full speed: 624 are not enough.
    pull = np.zeros((700, 3))
    pull[:624, 0] = 1.0
    world.heading[:624] = 0.0
    held_x = world.x[:624].copy()
    for _ in range(5):
        world.apply(pull)
        assert (world.bx[0], world.by[0]) == where
        assert np.array_equal(world.x[:624], held_x)
    one_more = np.zeros((700, 3))
    one_more[624, 2] = 1.0
    world.heading[:625] = 0.0
    world.apply(one_more)
    assert world.n_attached[0] == 625 and (world.bx[0], world.by[0]) == where  # gripping is not pulling
    x0 = world.bx[0]
    world.heading[:625] = 0.0
    pull[:625, 0] = 1.0
    world.apply(pull)
    # The box moves at the attached group's speed (all of them pull at 1 unit a tick, heading 0) and they with it.
    assert world.bx[0] == pytest.approx(x0 + 1.0)
    assert world.x[:624] == pytest.approx(held_x + 1.0)


def test_a_box_moves_at_the_mean_of_its_foragers_velocities_and_reappears_once_home() -> None:
    world = SwarmField(6, size=100.0, boxes=[4], seed=2)
    _ring(world, np.arange(4), 0)
    act = np.zeros((6, 3))
    act[:4, 2] = 1.0
    world.apply(act)
    world.heading[:4] = 0.0
    act = np.zeros((6, 3))
    act[:2, 0] = 1.0  # two pull, two hold still
    x0 = world.bx[0]
    world.heading[:4] = 0.0
    world.apply(act)
    assert world.bx[0] == pytest.approx(x0 + 0.5)
    # Carry it home: it is delivered, counted with its weight, its foragers let go, and it is elsewhere.
    world.bx[0], world.by[0] = world.home[0] + world.home_radius + 0.4, world.home[1]
    world.heading[:4] = math.pi
    act[:4, 0] = 1.0
    world.apply(act)
    assert (world.collected, world.weight, world.delivered_need) == (1, 4, [4])
    assert (world.attached == -1).all()
    assert math.hypot(world.bx[0] - world.home[0], world.by[0] - world.home[1]) > 3 * world.home_radius


def _field_for_lending(seed: int = 0) -> SwarmField:
    """25 foragers in 5 groups under one level-2 coordinator: group 0 at a box needing 25, the rest at home."""
    world = SwarmField(25, size=90.0, boxes=[25], seed=seed, levels=2)
    return world


def test_membership_moves_between_coordinators_tick_by_tick_and_comes_back() -> None:
    sc = SwarmForageScenario("L2")
    lib = oracle_library(sc, monolithic=False)
    world = _field_for_lending()
    team = swarm_team(Runtime(lib, world, behaviour="idle"))
    _ring(world, np.arange(5), 0)  # group 0 stands at the box; the others are at home, out of sight of it
    assert (world.nearest()[0][5:] == -1).all()
    team.assign(2, [0], "supervise2")
    home = team.home(0)
    history = [team.parent(0)]
    lent_at = None
    for tick in range(1, 1500):
        team.step()
        check_hierarchy(team)
        now = team.parent(0)
        moved = np.flatnonzero(now != history[-1])
        if moved.size and lent_at is None:
            lent_at = tick
            # The first change: group 0 (all five holding on, the box short of 20) is lent free foragers of
            # idle groups, one from each, swapped for as many of its holders; every group keeps five.
            assert world.n_attached[0] == 5
            into = moved[now[moved] == 0]
            out = moved[history[-1][moved] == 0]
            assert into.size == out.size == 4
            assert sorted(home[into].tolist()) == [1, 2, 3, 4]
            assert (world.attached[into] == -1).all() and (world.attached[out] == 0).all()
            assert sorted(now[out].tolist()) == [1, 2, 3, 4]
            # The lenders are called to the box by the holders they received, and set out for it.
            assert (world.calls[:5] == 0).all()
            assert team.stack(1, 1)[0] == ("control_forage", "help")
        history.append(now)
        if world.collected:
            break
    assert lent_at is not None, "group 0 never got help"
    assert world.delivered_need == [25], "the box needing 25 was not brought home"
    # Once the box is home the lent foragers are given back, a swap at a time.
    for _ in range(200):
        if np.array_equal(team.parent(0), home):
            break
        team.step()
        check_hierarchy(team)
    assert np.array_equal(team.parent(0), home)


def test_swap_keeps_sizes_and_refuses_a_lopsided_or_repeated_exchange() -> None:
    sc = SwarmForageScenario("L2")
    world = _field_for_lending()
    team = swarm_team(Runtime(oracle_library(sc, monolithic=False), world, behaviour="idle"))
    team.swap(0, [0, 1], [5, 10])
    assert team.parent(0)[[0, 1, 5, 10]].tolist() == [1, 2, 0, 0]
    check_hierarchy(team)
    assert world.groups[0] == 1  # the field reads the team's live membership
    with pytest.raises(Exception, match="as many units"):
        team.swap(0, [0], [5, 6])
    with pytest.raises(Exception, match="distinct"):
        team.swap(0, [0, 0], [5, 6])


def test_the_hand_coded_swarm_collects_boxes_and_is_deterministic() -> None:
    a = run_baseline("L2", 4, ticks=900, every=300)
    b = run_baseline("L2", 4, ticks=900, every=300)
    assert a == b
    assert a["ticks"] == [0, 300, 600, 900]
    assert a["boxes"][-1] >= 3 and a["weight"][-1] >= 5 * a["boxes"][-1]
    world = SwarmField(25, size=90.0, boxes=[25], seed=0, levels=2)
    swarm = HandCodedSwarm(world)
    _ring(world, np.arange(5), 0)
    for _ in range(900):
        swarm.step()
        sizes = np.bincount(swarm.groups, minlength=5)
        assert sizes.tolist() == [5] * 5
        if world.collected:
            break
    assert world.delivered_need == [25] and swarm.swaps > 0


def test_the_swarm_scale_run_teaches_l1_in_few_examples_and_races_the_hand_coded_swarm(tmp_path: Path) -> None:
    # One run of the experiment: the whole L1 curriculum through Session, then both swarms on one field.
    from hitab.experiments.registry import Options
    from hitab.experiments.swarm_scale import configs, report, run

    out = run({"hierarchy": "L1", "seed": 0, "ticks": 600})
    assert list(out["per_hfa"]) == ["goto", "return_with_box", "help", "forage", "control_forage"]
    assert out["all_learned"], out["per_hfa"]
    assert out["examples"] == sum(out["per_hfa"].values()) < 100
    assert out["examples_per_level"]["level 0"] + out["examples_per_level"]["level 1"] == out["examples"]
    assert out["ticks"][-1] == 600 and len(out["learned_boxes"]) == len(out["hand_boxes"]) == 7
    # The learned swarm (no hand rules anywhere) brings boxes home.
    assert out["learned_boxes"][-1] >= 2, out
    summary = report([{"config": {"hierarchy": "L1", "seed": 0}, "result": out}], tmp_path)
    assert summary["L1"]["runs"] == 1 and (tmp_path / "boxes-L1.png").exists()
    assert "| L1 |" in (tmp_path / "report.md").read_text()
    assert {c["hierarchy"] for c in configs(Options())} == {"L1", "L2", "L3", "L4"}
    with pytest.raises(ValueError, match="unknown hierarchy"):
        run({"hierarchy": "L7", "seed": 0})


def test_the_trainer_draws_every_forager_and_box_of_the_l4_swarm(tmp_path: Path) -> None:
    from hitab.web.frames import FLAG_CARRYING, decode_frame, encode_frame, scene
    from hitab.web.launch import open_trainer

    trainer = open_trainer(tmp_path / "l4.hitab", scenario="swarm-forage", hierarchy="L4", folder=tmp_path)
    s = trainer.session
    try:
        assert s.world.n_agents == 3125 and s.team is not None and s.team.levels == 5
        assert [s.team.size(k) for k in range(1, 5)] == [625, 125, 25, 5]
        world = s.world
        assert isinstance(world, SwarmField)
        sc = scene(world)
        boxes = [layer for layer in sc["layers"] if layer["shape"] == "marks" and layer["moving"] is not None]
        assert sc["width"] == 500.0 and sc["n"] == 3125 and [b["count"] for b in boxes] == [161]
        assert boxes[0]["value"] == "share" and len(boxes[0]["r"]) == 161
        _ring(world, np.arange(3), 0)
        grip = np.zeros((3125, 3))
        grip[:3, 2] = 1.0
        world.apply(grip)
        f = decode_frame(encode_frame(world, s.agents_runtime))
        assert f["robots"].shape == (3125, 5) and f["objects"].shape == (161, 3)
        assert (f["robots"][:3, 4] == FLAG_CARRYING).all() and (f["robots"][3:, 4] == 0).all()
        assert f["objects"][0, 2] == pytest.approx(3 / 5)  # the share of the foragers it needs that hold it
        # Coordinators of every level can be selected for training.
        s.select(4, 2)
        assert (s.level, s.agent) == (4, 2)
    finally:
        s.close()
    with pytest.raises(Exception, match=r"was made for scenario 'swarm-forage' \(hierarchy L4\), not hierarchy L2"):
        open_trainer(tmp_path / "l4.hitab", scenario="swarm-forage", hierarchy="L2")

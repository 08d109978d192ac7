"""Frames and scenes: what the page's canvas is sent, checked against the world it comes from."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hitab.model.runtime import Runtime
from hitab.scenarios import oracle_library, scenario
from hitab.web.frames import (
    FLAG_CARRYING,
    MAGIC,
    decode_frame,
    encode_frame,
    labels,
    naive_frame,
    scene,
)


@pytest.fixture
def patrol() -> Runtime:
    sc = scenario("patrol")
    world = sc.make_world(3, copies=6)
    rt = Runtime(oracle_library(sc), world, behaviour="patrol", seed=3)
    rt.step(40)
    return rt


def test_a_frame_carries_every_robot_and_object(patrol: Runtime) -> None:
    w: object = patrol.world
    data = encode_frame(patrol.world, patrol, {"mode": "testing", "hfa": "patrol"})
    assert data[:4] == MAGIC and (len(data) - 8) % 4 == 0
    f = decode_frame(data)
    assert f["tick"] == 40 and f["n"] == 6 and f["mode"] == "testing"
    r = f["robots"]
    np.testing.assert_allclose(r[:, 0], w.x, rtol=1e-6)  # type: ignore[attr-defined]
    np.testing.assert_allclose(r[:, 1], w.y, rtol=1e-6)  # type: ignore[attr-defined]
    np.testing.assert_allclose(r[:, 2], w.heading, rtol=1e-6)  # type: ignore[attr-defined]
    assert [f["labels"][int(i)] for i in r[:, 3]] == ["/".join(s for _, s in patrol.stack(a)[-3:]) for a in range(6)]
    carrying = np.asarray(w.carrying) > 0  # type: ignore[attr-defined]
    assert ((r[:, 4].astype(int) & FLAG_CARRYING) > 0).tolist() == carrying.tolist()
    k = len(w.object_specs)  # type: ignore[attr-defined]
    assert f["objects"].shape == (6 * k, 3)
    np.testing.assert_allclose(f["objects"][:, :2], np.asarray(w.obj_pos).reshape(-1, 2), rtol=1e-6)  # type: ignore[attr-defined]
    assert len(data) < len(naive_frame(patrol.world, patrol))


def test_labels_are_shared_by_agents_in_the_same_states(patrol: Runtime) -> None:
    table, index = labels(patrol)
    assert len(table) == len(set(table)) <= 6
    for a in range(6):
        assert table[index[a]] == "/".join(s for _, s in patrol.stack(a)[-3:])


@pytest.mark.parametrize("high", [3, 40, 2**20])
def test_agents_in_the_same_states_are_found_as_numpy_finds_equal_rows(high: int) -> None:
    """The packed rows (one int64 an agent) give np.unique(axis=0)'s order, first indices and places; rows too
    wide to pack (2**20 in each of 8 columns) take np.unique's own way, with the same answer."""
    from hitab.web.frames import _distinct_rows

    rng = np.random.default_rng(high)
    key = rng.integers(-1, high, size=(3000, 8))
    key[::7] = key[0]  # many agents in the same states
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    got_first, got_inverse = _distinct_rows(key)
    assert got_first.tolist() == first.tolist() and got_inverse.tolist() == inverse.reshape(-1).tolist()


def test_a_scene_is_json_and_says_what_is_fixed(patrol: Runtime) -> None:
    s = scene(patrol.world)
    assert json.loads(json.dumps(s)) == s
    assert s["copies"] == 6 and s["per_copy"] == 1 and s["n"] == 6 and s["width"] == 10.0
    floor, obstacles, views, objects, robots = s["layers"]
    assert floor["shape"] == "rect" and (floor["fill"], floor["stroke"]) == ("floor", "wall")
    # Each copy's own obstacles, in its own panel; the objects move (rows of the frame's objects).
    w: object = patrol.world
    assert obstacles["count"] == sum(len(o) for o in w.obstacles) and sorted(set(obstacles["copy"])) == list(range(6))  # type: ignore[attr-defined]
    assert objects["moving"] == 0 and objects["count"] == 18 and objects["copy"] == [c for c in range(6) for _ in "hib"]
    assert objects["mark"][:3] == ["square", "disc", "disc"] and objects["stroke"][0] == "home"
    assert objects["fill"][1:3] == ["intruder", "boss"] and objects["value"] == "present"
    assert objects["labels"] is None  # six copies: the objects are not named
    assert views["shape"] == "views" and len(views["fov"]) == 6 and robots["shape"] == "agents"


def test_decode_refuses_what_is_not_a_frame() -> None:
    with pytest.raises(ValueError, match="expected a frame starting with b'HTF1', got b'JSON'"):
        decode_frame(b"JSON{}")


def test_the_web_modules_public_names_are_pinned() -> None:
    import importlib

    expected = {
        "hitab.web.server": ["Guard", "ServerThread", "Trainer", "create_app", "is_loopback",
                             "loopback_hosts"],
        "hitab.web.protocol": ["COMMANDS", "DRIVER_COMMANDS", "MAX_MESSAGE_BYTES", "PROTOCOL_VERSION", "Command",
                               "Peer", "Phase", "ProtocolError", "TRANSPORT_MAX_BYTES", "error_reply", "parse"],
        "hitab.web.guard": ["Guard", "is_loopback", "loopback_hosts"],
        "hitab.web.trainer": ["Trainer"],
        "hitab.web.views": ["LEVEL_KEY", "examples_doc", "finite", "hfa_doc", "library_doc", "remember_level",
                            "rules_doc", "team_doc", "untaught_hfas", "why_doc"],
        "hitab.web.testing": ["ServerThread"],
        "hitab.web.frames": ["FLAG_BUMPED", "FLAG_CARRYING", "MAGIC", "OBJECT_COLUMNS", "ROBOT_COLUMNS",
                             "decode_frame", "encode_frame", "labels", "naive_frame", "page_facts", "scene"],
        "hitab.web.launch": ["DEFAULT_SCENARIO", "default_project_path", "open_trainer", "scenario_names"],
    }
    for name, names in expected.items():
        mod = importlib.import_module(name)
        assert sorted(mod.__all__) == sorted(names), name
        for n in names:
            assert hasattr(mod, n), f"{name}.{n}"

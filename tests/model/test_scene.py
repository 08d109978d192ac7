"""The scene vocabulary: shapes check what they are given and turn into the JSON the page paints."""

from __future__ import annotations

import json

import numpy as np
import pytest

from hitab.errors import WorldError
from hitab.model.scene import PALETTE, SHAPES, Agents, Marks, Picture, Rect, Scene, Segments, Views


def test_a_scene_is_json_with_one_entry_per_shape_in_order() -> None:
    scene = Scene(10.0, 5.0, (
        Rect(0, 0, 10, 5, fill="floor", stroke="wall", line=2),
        Segments([(0, 1, 10, 1)]),
        Marks(2, x=np.array([1.0, 2.0]), y=[3.0, 4.123456], r=[0.5, 0.25], fill=["ball", "#123456"], labels=["a", "b"]),
        Marks(3, moving=0, r=0.4, mark="square", stroke="home", value="present"),
        Views(np.array([1.0, 2.0]), 3.0),
        Agents(np.array([0.2, 0.3]), lift=np.array([22, 36])),
    ), copies=2, per_copy=1)
    doc = scene.to_json()
    assert json.loads(json.dumps(doc, allow_nan=False)) == doc
    assert [layer["shape"] for layer in doc["layers"]] == ["rect", "segments", "marks", "marks", "views", "agents"]
    fixed, moving = doc["layers"][2], doc["layers"][3]
    assert fixed["x"] == [1.0, 2.0] and fixed["y"] == [3.0, 4.123] and fixed["fill"] == ["ball", "#123456"]
    assert fixed["moving"] is None and moving["moving"] == 0 and moving["x"] == [] and moving["mark"] == "square"
    assert doc["layers"][5]["lift"] == [22.0, 36.0] and doc["copies"] == 2 and doc["per_copy"] == 1
    assert scene.things() == 3 and not scene.picture
    assert Scene(layers=(Picture(),)).picture


def test_every_shape_has_its_own_name_on_the_page() -> None:
    names = [s.shape for s in SHAPES]
    assert len(set(names)) == len(names) == 6 and "" not in names


@pytest.mark.parametrize(
    ("make", "message"),
    [
        (lambda: Rect(0, 0, 1, 1, fill="chartreuse"), "a Rect's fill must be '#rrggbb' or one of the palette's names"),
        (lambda: Marks(2, x=[1.0], y=[1.0, 2.0]), "fixed Marks need x and y for each of their 2 marks"),
        (lambda: Marks(2, moving=0, x=[1.0, 2.0]), "moving Marks take their places from the poses' things"),
        (lambda: Marks(2, x=[1, 2], y=[1, 2], r=[1, 2, 3]), "Marks' r gives 3 values for 2 items"),
        (lambda: Marks(1, x=[1], y=[1], mark="star"), "a mark is one of"),
        (lambda: Marks(1, x=[1], y=[1], value="half"), "Marks' value is one of"),
        (lambda: Marks(1, x=[1], y=[1], fill=["#12345"]), "a mark's fill must be"),
        (lambda: Agents(mark="triangle"), "Agents' mark is one of"),
        (lambda: Scene(0, 1), "width and height must be positive"),
        (lambda: Scene(layers=("floor",)), r"a scene's layers are shapes of hitab.model.scene .* Got \['str'\]"),
    ],
)
def test_shapes_refuse_what_they_cannot_draw(make: object, message: str) -> None:
    with pytest.raises(WorldError, match=message):
        make()  # type: ignore[operator]


def test_the_palette_names_colours_as_hex() -> None:
    assert all(len(c) == 7 and c.startswith("#") for c in PALETTE.values())
    assert {"floor", "wall", "obstacle", "view", "agent", "carrying", "bumped", "other"} <= set(PALETTE)

"""Every world draws itself: the page's frames and the pictures paint any world's scene, with no code of their own
for it."""

from __future__ import annotations

import numpy as np
import pytest

from hitab.model.runtime import Runtime
from hitab.model.scene import Agents, Marks, Poses, Rect, Scene
from hitab.model.world import LineWorld, line_basics, world_api_test
from hitab.web.frames import decode_frame, encode_frame, scene
from hitab.world.render import draw, snapshot
from hitab.world.swarm import SwarmField


class Pond(LineWorld):
    """A world hitab has never seen: agents on a line, drawn across a pond with two lily pads drifting by."""

    def scene(self) -> Scene:
        return Scene(self.length, self.length, (
            Rect(0, 0, self.length, self.length, fill="#3399ff"),
            Marks(2, moving=0, r=1.0, fill="#22aa22", value="present"),
            Agents(0.5, px=1, mark="square", heading=False, outline=False, labels=0),
        ))

    def poses(self) -> Poses:
        pads = np.array([[2.0 + self.tick, 8.0, 1.0], [8.0, 2.0, 0.0]])  # the second pad has sunk
        return Poses(self.pos, np.full(self.n_agents, 5.0), things=pads)


def test_a_new_world_is_drawn_by_the_page_and_the_pictures_without_touching_them() -> None:
    w = Pond(2, start=[3.0, 7.0])
    world_api_test(w)
    w.reset(0)
    rt = Runtime(line_basics(), w, behaviour="right")
    rt.step()
    doc = scene(w)
    assert [layer["shape"] for layer in doc["layers"]] == ["rect", "marks", "agents"] and doc["n"] == 2
    f = decode_frame(encode_frame(w, rt))
    np.testing.assert_allclose(f["robots"][:, :2], [[4.0, 5.0], [8.0, 5.0]])
    np.testing.assert_allclose(f["objects"], [[3.0, 8.0, 1.0], [8.0, 2.0, 0.0]])
    img = draw(snapshot(w, rt), size=220)
    scale = 200 / 10

    def at(x: float, y: float) -> tuple[int, int, int]:
        return img.getpixel((round(10 + x * scale), round(10 + (10 - y) * scale)))  # type: ignore[return-value]

    assert at(3.0, 8.0) == (0x22, 0xAA, 0x22)  # the pad afloat
    assert at(8.0, 2.0) == (0x33, 0x99, 0xFF)  # the sunk pad is not drawn: water
    assert at(4.0, 5.0) == (40, 90, 200)  # an agent, in the pictures' one agent colour


def test_the_line_world_and_the_swarm_field_are_pictured_too() -> None:
    line = LineWorld(3, start=[1.0, 5.0, 9.0])
    img = draw(snapshot(line, Runtime(line_basics(), line, behaviour="left")), size=420)
    assert img.size == (420, round(10 * 40 / 4) + 20 + 16)
    assert img.getpixel((10 + 2 * 40, 10 + 50)) == (60, 170, 80)  # the beacon at 2, a bar across the line
    assert img.getpixel((10 + 5 * 40 - 4, 10 + 50 - 36)) == (40, 90, 200)  # agent 1, lifted above the line (22 + 14 px)
    field = SwarmField(1, size=100.0, boxes=[2, 3], seed=1, start="anywhere")
    pic = draw(snapshot(field), size=240)
    scale = 220 / 100
    home = (round(10 + 50 * scale), round(10 + (100 - 50 - field.home_radius) * scale))
    assert pic.getpixel(home) == (60, 170, 80)  # the home base's ring
    box = (round(10 + field.bx[0] * scale), round(10 + (100 - field.by[0]) * scale))
    assert pic.getpixel(box) == (0xE8, 0xD9, 0xC2)  # a box no one holds


def test_an_environment_that_renders_itself_gives_its_own_picture() -> None:
    pytest.importorskip("pygame")
    from hitab.adapters.worlds import GymWorld

    w = GymWorld("MountainCar-v0", render=True)
    world_api_test(w)
    assert scene(w)["layers"] == [{"shape": "picture"}]
    img = draw(snapshot(w))
    assert img.size == (600, 400)
    np.testing.assert_array_equal(np.asarray(img), w.picture())
    assert GymWorld("MountainCar-v0").scene().layers == ()

"""Pictures of a world: a ``Frame`` is a snapshot, ``draw`` turns it into an image; writing files is separate.

``snapshot(world, runtime)`` copies one panel of what the world draws (its
scene and its poses, ``hitab.model.scene``) into a ``Frame``;
``draw(frame)`` is a pure function from a frame to a PIL image; ``record``
steps a runtime and collects frames; ``render_png`` and ``render_gif`` write
files. Any world with a scene can be drawn, and a world that draws itself
(a ``Picture``) gives its own picture.

The pictures draw the same shapes as the trainer's page, more plainly: the
agents all in one colour with their states written beside them (up to 20),
no names beside the marks, the floor in the picture's background colour.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from hitab.model.scene import (
    CARRYING,
    PALETTE,
    Agents,
    Marks,
    Picture,
    Poses,
    Rect,
    Scene,
    Segments,
    Views,
)
from hitab.model.world import World

if TYPE_CHECKING:
    from hitab.model.runtime import Runtime

__all__ = ["BACKGROUND", "KIND_COLOURS", "OTHER_KIND", "Frame", "draw", "record", "render_gif", "render_png", "snapshot"]


def _rgb(hex_colour: str) -> tuple[int, int, int]:
    return int(hex_colour[1:3], 16), int(hex_colour[3:5], 16), int(hex_colour[5:7], 16)


BACKGROUND = (246, 244, 238)
KIND_COLOURS = {k: _rgb(PALETTE[k]) for k in ("ball", "intruder", "boss", "home", "box")}
"""The colours of objects by kind (the palette's, which the trainer's page shares)."""
OTHER_KIND = _rgb(PALETTE["other"])
# The pictures' own floor, obstacles, fields of view and agents; every other name as the page paints it.
_COLOURS = {**{k: _rgb(v) for k, v in PALETTE.items()}, "floor": BACKGROUND, "obstacle": (150, 150, 150),
            "view": (40, 90, 200), "agent": (40, 90, 200)}
_EDGE = (20, 20, 20)
_MAX_LABELS = 20


def _colour(c: str | None) -> tuple[int, int, int] | None:
    if c is None:
        return None
    return _COLOURS[c] if c in _COLOURS else _rgb(c)


@dataclass(frozen=True)
class Frame:
    """What one picture shows: one panel of a world's scene, its poses at one tick, each agent's states."""

    scene: Scene
    poses: Poses
    """Copies of the world's poses at ``tick``."""
    tick: int
    labels: tuple[str, ...] = ()
    """The states of each agent of the panel (``agents``), when a runtime was given."""
    copy: int = 0
    agents: tuple[int, ...] = ()
    """The agents of the panel."""
    picture: np.ndarray | None = None
    """The world's own picture, for a scene with a ``Picture``."""


def _label(runtime: Runtime, agent: int) -> str:
    # The innermost few states say what the robot does; the top HFA's name is the same for all.
    parts = [state for _, state in runtime.stack(agent)]
    return "/".join(parts[-3:])


def _copied(p: Poses) -> Poses:
    def c(a: np.ndarray | None) -> np.ndarray | None:
        return None if a is None else np.array(a, dtype=float)

    return Poses(np.array(p.x, dtype=float), np.array(p.y, dtype=float), c(p.heading), c(p.flags), c(p.things))


def snapshot(world: World, runtime: Runtime | None = None, *, copy: int = 0, scene: Scene | None = None) -> Frame:
    """A frame of panel ``copy`` of ``world``, labelled with each agent's states when ``runtime`` is given.

    ``scene`` saves asking the world again within an episode.
    """
    scene = world.scene() if scene is None else scene
    everyone = np.arange(world.n_agents)
    who = everyone[everyone // scene.per_copy == copy] if scene.per_copy else (everyone if copy == 0 else everyone[:0])
    return Frame(
        scene=scene,
        poses=_copied(world.poses()),
        tick=int(world.tick),
        labels=tuple(_label(runtime, int(a)) for a in who) if runtime is not None else (),
        copy=copy,
        agents=tuple(int(a) for a in who),
        picture=np.array(world.picture(), dtype=np.uint8) if scene.picture else None,
    )


def _each(v: object, i: int) -> object:
    return v[i] if isinstance(v, tuple) else v


def draw(frame: Frame, *, size: int = 480, labels: bool = True) -> Image.Image:
    """The frame as an RGB image whose longer side is ``size`` pixels (plus a strip for the tick).

    A world that draws itself gives its own picture, as it is.
    """
    if frame.picture is not None:
        return Image.fromarray(frame.picture).convert("RGB")
    s = frame.scene
    scale = (size - 20) / max(s.width, s.height)
    W = round(s.width * scale) + 20
    H = round(s.height * scale) + 20
    img = Image.new("RGBA", (W, H + 16), (*BACKGROUND, 255))
    overlay = Image.new("RGBA", img.size, (0, 0, 0, 0))
    d = ImageDraw.Draw(img)
    o = ImageDraw.Draw(overlay)
    font = ImageFont.load_default()
    p = frame.poses
    here = list(frame.agents)
    heading = p.heading if p.heading is not None else np.zeros(len(p.x))
    things = p.things if p.things is not None else np.zeros((0, 3))

    def px(x: float, y: float) -> tuple[float, float]:
        # y grows upward in the world, downward on screen
        return 10 + x * scale, 10 + (s.height - y) * scale

    def disc(drawer: ImageDraw.ImageDraw, x: float, y: float, rr: float, **kw: object) -> None:
        cx, cy = px(x, y)
        drawer.ellipse([cx - rr, cy - rr, cx + rr, cy + rr], **kw)  # type: ignore[arg-type]

    def mine(copy: object) -> bool:
        return copy is None or copy == frame.copy

    def marks(m: Marks) -> None:
        for i in range(m.count):
            if not mine(_each(m.copy, i)):
                continue
            if m.moving is None:
                x, y, v = m.x[i], m.y[i], 1.0
            else:
                if m.moving + i >= len(things):
                    continue
                x, y, v = (float(t) for t in things[m.moving + i])
            if m.value == "present" and v <= 0:
                continue
            fill, stroke = _colour(_each(m.fill, i)), _colour(_each(m.stroke, i))  # type: ignore[arg-type]
            halo = float(_each(m.halo, i))  # type: ignore[arg-type]
            if halo > 0:
                c = fill or stroke or OTHER_KIND
                disc(o, x, y, max(halo * scale, 1.5), fill=(*c, 35), outline=(*c, 160))
            rr = max(float(_each(m.r, i)) * scale, m.px)  # type: ignore[arg-type]
            cx, cy = px(x, y)
            if _each(m.mark, i) == "square":
                d.rectangle([cx - rr, cy - rr * m.aspect, cx + rr, cy + rr * m.aspect], fill=fill, outline=stroke,
                            width=round(m.line) if stroke else 0)
            else:
                disc(d, x, y, max(rr, 1.5), fill=fill, outline=stroke, width=round(m.line) if stroke else 0)
            if m.value == "share" and v > 0:
                d.pieslice([cx - rr, cy - rr, cx + rr, cy + rr], -90, -90 + 360 * min(v, 1.0), fill=_colour(m.share))

    def views(v: Views) -> None:
        c = _colour(v.colour) or _COLOURS["view"]
        for a in here:
            cx, cy = px(p.x[a], p.y[a])
            R = float(_each(v.range, a)) * scale  # type: ignore[arg-type]
            fov = float(_each(v.fov, a))  # type: ignore[arg-type]
            # PIL measures angles clockwise from +x on screen: negate the world's counter-clockwise heading.
            a0 = math.degrees(-heading[a] - fov / 2)
            a1 = math.degrees(-heading[a] + fov / 2)
            o.pieslice([cx - R, cy - R, cx + R, cy + R], a0, a1, fill=(*c, 40))

    def agents(g: Agents) -> None:
        body = _COLOURS["agent"]
        show = labels and len(here) <= min(g.labels, _MAX_LABELS)
        for j, a in enumerate(here):
            x, y = float(p.x[a]), float(p.y[a])
            rr = max(float(_each(g.r, a)) * scale, g.px, 1.5)  # type: ignore[arg-type]
            if g.max_px is not None:
                rr = min(rr, g.max_px)
            cx, cy = px(x, y)
            cy -= g.lift[a] if g.lift else 0.0
            carrying = p.flags is not None and int(p.flags[a]) & CARRYING
            edge = (_COLOURS["carrying"] if carrying else _EDGE) if g.outline else None
            box = [cx - rr, cy - rr, cx + rr, cy + rr]
            if g.mark == "square":
                d.rectangle(box, fill=body, outline=edge, width=2 if edge else 0)
            else:
                d.ellipse(box, fill=body, outline=edge, width=2 if edge else 0)
            if g.heading:
                h = float(heading[a])
                d.line([cx, cy, cx + 1.6 * rr * math.cos(h), cy - 1.6 * rr * math.sin(h)], fill=(255, 255, 255), width=2)
            if show and j < len(frame.labels):
                text = frame.labels[j]
                tw = d.textlength(text, font=font)
                tx = cx + rr + 3
                if tx + tw > W - 2:  # near the right wall: write it on the robot's left
                    tx = max(2.0, cx - rr - 3 - tw)
                d.text((tx, cy - 6), text, fill=(0, 0, 0), font=font)

    def composite() -> None:
        # Fields of view and halos are faint, over the floor and what lies on it, and end at the walls.
        nonlocal img, d
        inside = Image.new("L", img.size, 0)
        ImageDraw.Draw(inside).rectangle([10, 10, W - 10, H - 10], fill=255)
        clear = Image.new("RGBA", img.size, (0, 0, 0, 0))
        img = Image.alpha_composite(img, Image.composite(overlay, clear, inside))
        d = ImageDraw.Draw(img)

    composited = False
    for layer in s.layers:
        if isinstance(layer, Rect) and mine(layer.copy):
            (x0, y0), (x1, y1) = px(layer.x0, layer.y1), px(layer.x1, layer.y0)
            d.rectangle([x0, y0, x1, y1], fill=_colour(layer.fill), outline=_colour(layer.stroke),
                        width=round(layer.line) if layer.stroke else 0)
        elif isinstance(layer, Segments) and mine(layer.copy):
            for x0, y0, x1, y1 in layer.lines:
                d.line([*px(x0, y0), *px(x1, y1)], fill=_colour(layer.stroke), width=round(layer.line))
        elif isinstance(layer, Marks):
            marks(layer)
        elif isinstance(layer, Views):
            views(layer)
        elif isinstance(layer, Agents):
            if not composited:
                composite()
                composited = True
            agents(layer)
        elif isinstance(layer, Picture):  # pragma: no cover - a Picture's frame carries the picture
            pass
    if not composited:
        composite()
    d.text((10, H - 2), f"tick {frame.tick}", fill=(0, 0, 0), font=font)
    return img.convert("RGB")


def record(runtime: Runtime, ticks: int, *, every: int = 1, copy: int = 0) -> list[Frame]:
    """Step ``runtime`` for ``ticks`` ticks and return a frame before the first and after every ``every``-th."""
    world = runtime.world
    scene = world.scene()
    frames = [snapshot(world, runtime, copy=copy, scene=scene)]
    for t in range(1, ticks + 1):
        runtime.step()
        if t % every == 0:
            frames.append(snapshot(world, runtime, copy=copy, scene=scene))
    return frames


def render_png(frame: Frame, path: str | Path, *, size: int = 480) -> Path:
    """Write ``frame`` as a PNG file."""
    p = Path(path)
    draw(frame, size=size).save(p, format="PNG")
    return p


def render_gif(frames: Sequence[Frame], path: str | Path, *, size: int = 480, fps: float = 10.0) -> Path:
    """Write ``frames`` as an animated GIF playing at ``fps`` frames per second, looping."""
    if not frames:
        raise ValueError("render_gif needs at least one frame")
    p = Path(path)
    images = [draw(f, size=size) for f in frames]
    images[0].save(
        p, format="GIF", save_all=True, append_images=images[1:], duration=max(20, round(1000 / fps)), loop=0
    )
    return p

"""What the page's canvas needs: a scene (what the world draws for the episode, JSON) and compact live frames (binary).

``scene(world)`` is the world's own ``scene()`` (``hitab.model.scene``: its
shapes, as data) as JSON, sent when a page says hello and whenever the
episode or the world changes. The page has one painter per shape, so
nothing here or there asks which world it is.

``encode_frame`` packs one tick (the world's ``poses()``) into a binary
WebSocket message::

    b"HTF1" | u32 header length | header JSON (space-padded to 4 bytes)
    | float32 robots[n, 5]    x, y, heading, label index, flags
    | float32 objects[m, 3]   x, y, value   (the poses' things: the scene's moving marks)

The header carries the tick, the table of state labels the robots index
into, and what the trained agent is doing (its stack and features). JSON for
a hundred robots was several times slower to build and three times bigger;
the float32 body is one ``tobytes`` (``benchmarks/web.py`` measures it).
``decode_frame`` is the inverse, for tests and benchmarks.
"""

from __future__ import annotations

import json
import struct
from collections.abc import Mapping
from typing import Any

import numpy as np

from hitab.model.runtime import Runtime
from hitab.model.scene import BUMPED, CARRYING, PALETTE
from hitab.model.world import World
from hitab.team.command import commanded

__all__ = [
    "FLAG_BUMPED",
    "FLAG_CARRYING",
    "MAGIC",
    "OBJECT_COLUMNS",
    "ROBOT_COLUMNS",
    "decode_frame",
    "encode_frame",
    "labels",
    "naive_frame",
    "page_facts",
    "scene",
]

MAGIC = b"HTF1"
ROBOT_COLUMNS = ("x", "y", "heading", "label", "flags")
OBJECT_COLUMNS = ("x", "y", "value")
FLAG_CARRYING = CARRYING
FLAG_BUMPED = BUMPED


def page_facts() -> dict[str, Any]:
    """What the page must know as Python defines it: the flag behaviours, the scene's colours, the frame layout.

    Sent in the welcome message, so the page never keeps its own copy.
    """
    from hitab.model.behaviours import FLAG_BEHAVIOURS

    return {
        "flags": list(FLAG_BEHAVIOURS),
        "palette": dict(PALETTE),
        "frame": {
            "magic": MAGIC.decode("ascii"),
            "robot_columns": list(ROBOT_COLUMNS),
            "object_columns": list(OBJECT_COLUMNS),
            "flag_carrying": FLAG_CARRYING,
            "flag_bumped": FLAG_BUMPED,
        },
    }


def scene(world: World) -> dict[str, Any]:
    """What the world draws for the episode under way, as JSON for the page, with its number of agents."""
    return {**world.scene().to_json(), "n": int(world.n_agents)}


def _shown(hfa: str, state: str) -> str:
    """What one level of an agent's stack is called on the page.

    A child commanded by its coordinator runs behaviour B inside a one-state
    wrapper HFA (``hitab.team.command``); the page says B, not the wrapper's
    state.
    """
    inner = commanded(hfa)
    return state if inner is None else inner


def labels(runtime: Runtime, depth: int = 3) -> tuple[list[str], np.ndarray]:
    """Each agent's current states (innermost ``depth`` levels, joined by '/') as a table and an index per agent.

    Agents in the same states share one entry; the table is small even for
    a large swarm.
    """
    n = runtime.n
    node, state = runtime.node, runtime.state
    key = np.concatenate([node, state], axis=0).T  # (n, 2 * levels)
    first, inverse = _distinct_rows(key)
    table = []
    for a in first:
        parts = [_shown(h, s) for h, s in runtime.stack(int(a))]
        table.append("/".join(parts[-depth:]))
    return table, np.asarray(inverse, dtype=np.int64).reshape(n)


def _distinct_rows(key: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique(key, axis=0)``'s first index of each distinct row and each row's place among them.

    Rows of small non-negative numbers (ids from -1) are packed into one int64 each, first column
    highest, which keeps ``np.unique``'s order; a row too wide for 63 bits falls back to it. For a swarm's
    thousands of agents the packed form is several times faster (a frame is made for every tick drawn).
    """
    key = np.asarray(key, dtype=np.int64)
    if key.size and key.min() >= -1:
        widths = [int(c.max()) + 1 for c in key.T]  # values from -1, shifted to start at 0
        bits = [max(1, w.bit_length()) for w in widths]
        if sum(bits) <= 63:
            packed = np.zeros(key.shape[0], dtype=np.int64)
            for col, b in zip(key.T, bits, strict=True):
                packed = (packed << b) | (col + 1)
            _, first, inverse = np.unique(packed, return_index=True, return_inverse=True)
            return first, np.asarray(inverse).reshape(-1)
    _, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    return first, np.asarray(inverse).reshape(-1)


def _tables(world: World, label_index: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The frame's two tables from the world's poses: one row per agent, one per moving thing."""
    p = world.poses()
    out = np.zeros((world.n_agents, len(ROBOT_COLUMNS)), dtype=np.float32)
    out[:, 0] = p.x
    out[:, 1] = p.y
    if p.heading is not None:
        out[:, 2] = p.heading
    out[:, 3] = label_index
    if p.flags is not None:
        out[:, 4] = p.flags
    if p.things is None:
        return out, np.zeros((0, len(OBJECT_COLUMNS)), dtype=np.float32)
    return out, np.asarray(p.things, dtype=np.float32).reshape(-1, len(OBJECT_COLUMNS))


def encode_frame(world: World, runtime: Runtime, header: Mapping[str, Any] | None = None) -> bytes:
    """One binary frame of ``world`` with the agents of ``runtime`` labelled by their states.

    ``header`` adds fields to the JSON header (the session's mode, the
    trained agent's stack and features, …).
    """
    table, index = labels(runtime)
    robots, objects = _tables(world, index)
    head = {"tick": int(world.tick), "n": int(robots.shape[0]), "m": int(objects.shape[0]), "labels": table,
            **(header or {})}
    text = json.dumps(head, separators=(",", ":"), allow_nan=False).encode("utf-8")
    text += b" " * (-len(text) % 4)
    return b"".join([MAGIC, struct.pack("<I", len(text)), text, robots.tobytes(), objects.tobytes()])


def decode_frame(data: bytes) -> dict[str, Any]:
    """The header of a frame with ``robots`` and ``objects`` as NumPy arrays."""
    if data[:4] != MAGIC:
        raise ValueError(f"expected a frame starting with {MAGIC!r}, got {data[:4]!r}")
    (size,) = struct.unpack_from("<I", data, 4)
    head: dict[str, Any] = json.loads(data[8 : 8 + size])
    body = np.frombuffer(data, dtype="<f4", offset=8 + size)
    n, m = head["n"], head["m"]
    cols = len(ROBOT_COLUMNS)
    head["robots"] = body[: n * cols].reshape(n, cols)
    head["objects"] = body[n * cols : n * cols + m * len(OBJECT_COLUMNS)].reshape(m, len(OBJECT_COLUMNS))
    return head


def naive_frame(world: World, runtime: Runtime, header: Mapping[str, Any] | None = None) -> str:
    """The obvious encoding: a JSON list of per-agent dicts. The baseline ``benchmarks/web.py`` compares against."""
    p = world.poses()
    x, y = p.x, p.y
    h = p.heading if p.heading is not None else np.zeros(world.n_agents)
    robots = [
        {"x": float(x[a]), "y": float(y[a]), "heading": float(h[a]),
         "state": "/".join(s for _, s in runtime.stack(a)[-3:])}
        for a in range(world.n_agents)
    ]
    return json.dumps({"tick": int(world.tick), "robots": robots, **(header or {})})

"""What an arena looks like (``hitab.model.scene``): each copy's floor and obstacles, the robots' fields of
view, the objects by kind, the robots."""

from __future__ import annotations

import numpy as np

from hitab.model.scene import BUMPED, CARRYING, PALETTE, Agents, Marks, Poses, Rect, Scene, Views
from hitab.world._arena.state import ArenaState

FEW = 24
"""With at most this many robots the page names their states and the objects, and draws walls thicker."""


class ArenaDrawing(ArenaState):
    """The arena's scene and poses."""

    def scene(self) -> Scene:
        few = self.n_agents <= FEW
        k = len(self.object_specs)
        kinds = [o.kind if o.kind in PALETTE else "other" for o in self.object_specs]
        home = [o.kind == "home" for o in self.object_specs]
        obstacles = [(c, row) for c in range(self.copies) for row in np.asarray(self.obstacles[c]).reshape(-1, 3)]
        copies = range(self.copies)
        layers = [
            Rect(0.0, 0.0, self.width, self.height, fill="floor", stroke="wall", line=2 if few else 1),
            Marks(len(obstacles), x=[o[0] for _, o in obstacles], y=[o[1] for _, o in obstacles],
                  r=[o[2] for _, o in obstacles], fill="obstacle", copy=tuple(c for c, _ in obstacles)),
            Views(self.fov, self.camera_range),
        ]
        if k:
            # A home base is an outlined square; every other object a disc of its kind's colour.
            layers.append(Marks(
                self.copies * k, moving=0, r=tuple(o.radius for _ in copies for o in self.object_specs), px=2.5,
                mark=tuple("square" if h else "disc" for _ in copies for h in home),
                fill=tuple(None if h else c for _ in copies for c, h in zip(kinds, home, strict=True)),
                stroke=tuple(c if h else None for _ in copies for c, h in zip(kinds, home, strict=True)), line=3,
                halo=tuple(o.reach for _ in copies for o in self.object_specs), value="present",
                labels=tuple(self.object_names) if few and self.copies == 1 else None,
                copy=tuple(c for c in copies for _ in range(k)),
            ))
        layers.append(Agents(self.radius, px=3, labels=FEW))
        return Scene(self.width, self.height, tuple(layers), copies=self.copies, per_copy=self.per_copy)

    def poses(self) -> Poses:
        flags = np.where(self.carrying > 0, CARRYING, 0) + np.where(self.bumped != 0, BUMPED, 0)
        m = self.obj_pos.shape[0] * self.obj_pos.shape[1]
        things = np.empty((m, 3))
        things[:, :2] = self.obj_pos.reshape(m, 2)
        things[:, 2] = self.present.reshape(m)
        return Poses(self.x, self.y, self.heading, flags, things)

"""Plane geometry for the arena, vectorised over robots: angles and clipping (loops over obstacles: ``_kernels``)."""

from __future__ import annotations

import math

import numpy as np

from hitab.world._arena._kernels import BIG

__all__ = ["BIG", "CONTACT", "TAU", "Circles", "clip", "cos_sin", "wrap_angle"]

TAU = 2.0 * math.pi
CONTACT = 0.05
"""Bodies closer than this (surface to surface, metres) touch."""

# Hot loops keep every array one-dimensional over robots (or copies) and loop in
# Python over the few obstacles, rays and objects: NumPy reduces short trailing
# axes (N, 3) tens of times slower than it combines three length-N vectors. For
# the same reason they choose with minimum/maximum, masks multiplied in, or
# index subsets rather than np.where or boolean indexing, which are several
# times slower than arithmetic on long vectors. Values stay finite (BIG, not
# inf) so that a mask times a value is never 0 * inf.
# BIG is defined with the compiled loops, which read it too.

# np.clip's own ufunc, without the Python wrapper that costs more than clipping a few robots.
clip: np.ufunc = (getattr(np, "_core", None) or np.core).umath.clip


def wrap_angle(a: np.ndarray | float) -> np.ndarray:
    """Angles wrapped into ``(-pi, pi]``."""
    a = np.asarray(a, dtype=float)
    return a - TAU * np.ceil((a - math.pi) / TAU)


def cos_sin(a: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
    """cos and sin of ``a`` through the half-angle tangent.

    Accurate to a few ulps and several times faster than ``np.cos`` plus
    ``np.sin`` in float64 on NumPy builds without vectorised double trig.
    """
    t = np.tan(0.5 * np.asarray(a, dtype=float))
    t2 = t * t
    d = 1.0 / (1.0 + t2)
    return (1.0 - t2) * d, 2.0 * t * d



Circles = list[tuple[np.ndarray, np.ndarray, np.ndarray]]
"""Obstacles as columns: for each obstacle, its x, y and radius aligned with a batch."""

"""Compiled geometry of the world: distances to walls, the nearest wall point.

Walls and the outer boundary are line segments ``(ax, ay, bx, by)`` in an
``(n, 4)`` float array, so any map made of straight walls needs no kernel change.
"""

from __future__ import annotations

import math

from .jit import jit_inline


@jit_inline
def nearest_wall(x, y, segments):
    """Distance from (x, y) to the nearest wall point, and that point.

    Returns:
        (distance, px, py); distance is ``inf`` for a world without walls.
    """
    best = math.inf
    bx = x
    by = y
    for k in range(segments.shape[0]):
        ax = segments[k, 0]
        ay = segments[k, 1]
        ex = segments[k, 2] - ax
        ey = segments[k, 3] - ay
        ll = ex * ex + ey * ey
        t = 0.0
        if ll > 0.0:
            t = ((x - ax) * ex + (y - ay) * ey) / ll
            if t < 0.0:
                t = 0.0
            elif t > 1.0:
                t = 1.0
        px = ax + t * ex
        py = ay + t * ey
        d2 = (x - px) * (x - px) + (y - py) * (y - py)
        if d2 < best:
            best = d2
            bx = px
            by = py
    best = math.sqrt(best)
    return best, bx, by


@jit_inline
def distance(ax, ay, bx, by):
    """Euclidean distance, computed the same way everywhere (sqrt is exact-rounded)."""
    return math.sqrt((ax - bx) * (ax - bx) + (ay - by) * (ay - by))

"""Maps as data: walls, outer boundary, starts, goals and initial headings.

A :class:`World` is what the kernel reads. ``straightway`` and ``crossroad`` build
the paper's two maps (Fig. 6); any other map of straight walls is a ``World`` too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import SettingsError, WorldSettings
from .geometry import wall_distance


@dataclass(frozen=True)
class World:
    """A map. Lengths in mm, headings in degrees (counter-clockwise from +x).

    Attributes:
        name: map name.
        size: (width along x, height along y) of the outer boundary; the boundary
            is the rectangle [0, size[0]] x [0, size[1]].
        blocks: solid wall rectangles (x0, y0, x1, y1), shape (k, 4), for drawing.
        segments: every wall edge and boundary edge, shape (n, 4), for the kernel.
        starts: start point of each robot, shape (2, 2).
        goals: goal point of each robot, shape (2, 2).
        headings: initial heading of each robot, degrees, shape (2,).
    """

    name: str
    size: tuple[float, float]
    blocks: np.ndarray
    segments: np.ndarray
    starts: np.ndarray
    goals: np.ndarray
    headings: np.ndarray

    def check(self, radius: float) -> World:
        """Refuse a map where a robot of ``radius`` collides at its start."""
        for i, (x, y) in enumerate(self.starts):
            if not (0 <= x <= self.size[0] and 0 <= y <= self.size[1]):
                raise SettingsError(f"world {self.name}: start of robot {i} is outside the map")
            d = wall_distance(float(x), float(y), self.segments)
            if d < radius:
                raise SettingsError(
                    f"world {self.name}: robot {i} starts {d:g} mm from a wall, "
                    f"less than its radius {radius:g} mm"
                )
            for bx0, by0, bx1, by1 in self.blocks:
                if bx0 < x < bx1 and by0 < y < by1:
                    raise SettingsError(f"world {self.name}: robot {i} starts inside a wall")
        gap = float(np.hypot(*(self.starts[0] - self.starts[1])))
        if gap < 2 * radius:
            raise SettingsError(
                f"world {self.name}: the robots start {gap:g} mm apart, closer than a "
                f"diameter ({2 * radius:g} mm); use a smaller world.start_offset"
            )
        for i, (x, y) in enumerate(self.goals):
            if not (0 <= x <= self.size[0] and 0 <= y <= self.size[1]):
                raise SettingsError(f"world {self.name}: goal of robot {i} is outside the map")
        return self


def _rect_edges(x0: float, y0: float, x1: float, y1: float) -> list[tuple[float, ...]]:
    return [(x0, y0, x1, y0), (x1, y0, x1, y1), (x1, y1, x0, y1), (x0, y1, x0, y0)]


def _face_to_face(length: float, offset: float, y: float) -> tuple[np.ndarray, ...]:
    starts = np.array([[offset, y], [length - offset, y]], dtype=np.float64)
    return starts, starts[::-1].copy(), np.array([0.0, 180.0])


def straightway(width: float, length: float = 3000.0, start_offset: float = 500.0) -> World:
    """A straight road of ``width`` (y) and ``length`` (x); robots on the centre line."""
    starts, goals, headings = _face_to_face(length, start_offset, width / 2)
    return World(
        name="straightway",
        size=(float(length), float(width)),
        blocks=np.zeros((0, 4)),
        segments=np.array(_rect_edges(0.0, 0.0, length, width), dtype=np.float64),
        starts=starts,
        goals=goals,
        headings=headings,
    )


def crossroad(width: float, length: float = 3000.0, start_offset: float = 500.0) -> World:
    """Two roads of ``width`` crossing at the centre of a ``length`` square.

    The four corner blocks ((length - width) / 2 square) are walls. Both robots start
    on the horizontal road, facing each other. At ``width == length`` the map is the
    open square, the same as ``straightway(length, length)``.
    """
    if width > length:
        raise SettingsError(f"world.width = {width!r} is not allowed: <= world.length ({length:g})")
    c = (length - width) / 2
    blocks = []
    if c > 0:
        for x0, y0 in ((0.0, 0.0), (length - c, 0.0), (0.0, length - c), (length - c, length - c)):
            blocks.append((x0, y0, x0 + c, y0 + c))
    if c > 0:
        # only the surfaces a robot on the roads can reach: each block's two inner
        # edges and the four open road ends on the outer boundary
        lo, hi = c, length - c
        segs = [
            (0.0, lo, lo, lo), (lo, lo, lo, 0.0),
            (hi, 0.0, hi, lo), (hi, lo, length, lo),
            (0.0, hi, lo, hi), (lo, hi, lo, length),
            (hi, length, hi, hi), (hi, hi, length, hi),
            (0.0, lo, 0.0, hi), (length, lo, length, hi),
            (lo, 0.0, hi, 0.0), (lo, length, hi, length),
        ]  # fmt: skip
    else:
        segs = _rect_edges(0.0, 0.0, length, length)
    starts, goals, headings = _face_to_face(length, start_offset, length / 2)
    return World(
        name="crossroad",
        size=(float(length), float(length)),
        blocks=np.array(blocks, dtype=np.float64).reshape(-1, 4),
        segments=np.array(segs, dtype=np.float64),
        starts=starts,
        goals=goals,
        headings=headings,
    )


MAPS = {"straightway": straightway, "crossroad": crossroad}


def build(ws: WorldSettings, radius: float) -> World:
    """The world described by ``ws``, checked for a robot of ``radius``."""
    return MAPS[ws.name](ws.width, ws.length, ws.start_offset).check(radius)

"""Maps as data: walls, outer boundary, solid blocks, and each robot's start, goal and
initial heading.

A :class:`World` is what the kernel reads; :mod:`bodyexp.model.world.scenario` makes one from a
scenario file (the paper's straightway and crossroad are shipped ones). Any map of
straight walls and any number of robots (2 to ``MAX_ROBOTS``) runs without kernel changes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import SettingsError
from .geometry import wall_distance

#: Most robots a world may hold.
MAX_ROBOTS = 16


@dataclass(frozen=True)
class World:
    """A map. Lengths in mm, headings in degrees (counter-clockwise from +x).

    Attributes:
        name: map name.
        size: (width along x, height along y) of the bounds [0, size[0]] x [0, size[1]].
        blocks: solid wall rectangles (x0, y0, x1, y1), shape (k, 4).
        segments: every wall edge the robots can meet, shape (m, 4), for the kernel.
        starts: start point of each robot, shape (n, 2).
        goals: goal point of each robot, shape (n, 2).
        headings: initial heading of each robot, degrees, shape (n,).
        polygons: solid wall polygons, each an (v, 2) array of vertices.
    """

    name: str
    size: tuple[float, float]
    blocks: np.ndarray
    segments: np.ndarray
    starts: np.ndarray
    goals: np.ndarray
    headings: np.ndarray
    polygons: tuple[np.ndarray, ...] = field(default=())

    @property
    def robots(self) -> int:
        return len(self.starts)

    def inside_wall(self, x: float, y: float) -> bool:
        """Whether (x, y) lies inside a solid block or polygon."""
        for bx0, by0, bx1, by1 in self.blocks:
            if min(bx0, bx1) < x < max(bx0, bx1) and min(by0, by1) < y < max(by0, by1):
                return True
        return any(_in_polygon(x, y, poly) for poly in self.polygons)

    def check(self, radius: float) -> World:
        """Refuse a map its robots cannot use, naming the problem: a robot count out of
        range; a start or goal outside the bounds, inside a wall or closer to a wall
        than the radius; robots that overlap at the start; a goal closer than a diameter
        to another robot's start (unless exactly at it, as when robots swap places) or
        to another robot's goal (an arrived robot stays an obstacle)."""
        n = self.robots
        if not 2 <= n <= MAX_ROBOTS:
            raise SettingsError(
                f"world {self.name}: {n} robots is not allowed: 2 to {MAX_ROBOTS} robots"
            )
        if self.goals.shape != (n, 2) or self.headings.shape != (n,):
            raise SettingsError(f"world {self.name}: every robot needs a start, a goal, a heading")
        for what, points in (("start", self.starts), ("goal", self.goals)):
            for i, (x, y) in enumerate(points):
                x, y = float(x), float(y)
                if not (math.isfinite(x) and math.isfinite(y)):
                    raise SettingsError(f"world {self.name}: the {what} of robot {i} is not finite")
                if not (0 <= x <= self.size[0] and 0 <= y <= self.size[1]):
                    raise SettingsError(
                        f"world {self.name}: the {what} of robot {i} ({x:g}, {y:g}) is outside "
                        f"the bounds [0, {self.size[0]:g}] x [0, {self.size[1]:g}]"
                    )
                if self.inside_wall(x, y):
                    raise SettingsError(
                        f"world {self.name}: the {what} of robot {i} ({x:g}, {y:g}) is inside "
                        "a wall"
                    )
                d = wall_distance(x, y, self.segments)
                if d < radius:
                    raise SettingsError(
                        f"world {self.name}: the {what} of robot {i} ({x:g}, {y:g}) is {d:g} mm "
                        f"from a wall, less than the robot radius {radius:g} mm"
                    )
        diameter = 2 * radius
        for i in range(n):
            for j in range(n):
                if j == i:
                    continue
                if j > i:
                    gap = _dist(self.starts[i], self.starts[j])
                    if gap < diameter:
                        raise SettingsError(
                            f"world {self.name}: robots {i} and {j} overlap at the start "
                            f"({gap:g} mm apart, less than a diameter, {diameter:g} mm)"
                        )
                    gap = _dist(self.goals[i], self.goals[j])
                    if gap < diameter:
                        raise SettingsError(
                            f"world {self.name}: the goals of robots {i} and {j} are {gap:g} mm "
                            f"apart, less than a diameter ({diameter:g} mm): an arrived robot "
                            "stays an obstacle, the other could never reach its goal"
                        )
                gap = _dist(self.goals[i], self.starts[j])
                if 0 < gap < diameter:
                    raise SettingsError(
                        f"world {self.name}: the goal of robot {i} is {gap:g} mm from the start "
                        f"of robot {j}, less than a diameter ({diameter:g} mm); a goal is "
                        "another robot's start exactly, or a diameter away from it"
                    )
        return self


def _dist(a, b) -> float:
    return math.hypot(float(a[0]) - float(b[0]), float(a[1]) - float(b[1]))


def _in_polygon(x: float, y: float, poly: np.ndarray) -> bool:
    """Whether (x, y) is strictly inside ``poly`` (even-odd rule; the edge is not inside)."""
    inside = False
    m = len(poly)
    for k in range(m):
        (ax, ay), (bx, by) = poly[k], poly[(k + 1) % m]
        if (ay > y) != (by > y):
            xc = ax + (y - ay) * (bx - ax) / (by - ay)
            if x == xc:
                return False
            if x < xc:
                inside = not inside
    return inside

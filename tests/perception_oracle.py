"""An independent, exact implementation of the perception of Table 2.

Written from the model's definition (``docs/model.md``), not from the kernel: every
position is taken as the exact rational number its float stands for, every comparison is
made in exact arithmetic (``fractions`` and numbers of the form a + b * sqrt(3)), and
directions are classified by exact angular order rather than by sign tests against
boundary vectors. It supports sector boundaries at multiples of 15 degrees (headings at
multiples of 15 or 45 degrees with 4, 6, 8, 12 or 24 sectors, centred or not).

Also: generators of random and boundary states for the paper's maps, used by the test
suite (``tests/test_perception_exact.py``) and by ``benchmarks/perception_vs_oracle.py``.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction as F
from functools import lru_cache

import numpy as np


# --- numbers a + b sqrt(3) ------------------------------------------------------------
@dataclass(frozen=True)
class Q3:
    """a + b * sqrt(3) with integer (or rational) a, b."""

    a: int
    b: int = 0

    def __add__(self, o: Q3) -> Q3:
        return Q3(self.a + o.a, self.b + o.b)

    def __sub__(self, o: Q3) -> Q3:
        return Q3(self.a - o.a, self.b - o.b)

    def __mul__(self, o: Q3) -> Q3:
        if o.b == 0:
            return Q3(self.a * o.a, self.b * o.a)
        if self.b == 0:
            return Q3(self.a * o.a, self.a * o.b)
        return Q3(self.a * o.a + 3 * self.b * o.b, self.a * o.b + self.b * o.a)

    def __neg__(self) -> Q3:
        return Q3(-self.a, -self.b)

    def sign(self) -> int:
        sa = (self.a > 0) - (self.a < 0)
        sb = (self.b > 0) - (self.b < 0)
        if sa == 0 or sb == 0 or sa == sb:
            return sa or sb
        # opposite signs: compare a^2 with 3 b^2
        d = self.a * self.a - 3 * self.b * self.b
        return sa * ((d > 0) - (d < 0))


ONE, ZERO = Q3(1, 0), Q3(0, 0)
R3 = Q3(0, 1)
TWO_MINUS_R3 = Q3(2, -1)
#: Directions (up to a positive factor) at 0, 15, ..., 75 degrees.
_FIRST_QUADRANT = [(ONE, ZERO), (ONE, TWO_MINUS_R3), (R3, ONE), (ONE, ONE), (ONE, R3),
                   (TWO_MINUS_R3, ONE)]  # fmt: skip


@lru_cache(maxsize=4096)
def ray(degrees: F) -> tuple[Q3, Q3]:
    """A vector (up to a positive factor) pointing at ``degrees`` (a multiple of 15)."""
    m = degrees / 15
    if m.denominator != 1:
        raise ValueError(f"the oracle needs boundaries at multiples of 15 degrees, not {degrees}")
    m = int(m) % 24
    x, y = _FIRST_QUADRANT[m % 6]
    for _ in range(m // 6):
        x, y = -y, x  # turn by 90 degrees
    return x, y


def _cross(u, v) -> int:
    return (u[0] * v[1] - u[1] * v[0]).sign()


def _dot(u, v) -> int:
    return (u[0] * v[0] + u[1] * v[1]).sign()


def _half(ref, v) -> int:
    """0 when v is at an angle in [0, 180) counter-clockwise from ref, else 1."""
    c = _cross(ref, v)
    return 0 if c > 0 or (c == 0 and _dot(ref, v) > 0) else 1


def sector(w: tuple, heading: F, n: int, centred: bool) -> int:
    """The sector of the exact vector w seen from ``heading`` (degrees): sector k covers
    relative angles [k * 360/n, (k+1) * 360/n), less half a sector when centred.

    The angle of w is ordered exactly against each boundary's: first by half turn
    (counted from boundary 0), then by the sign of their cross product.
    """
    if w[0] == 0 and w[1] == 0:
        return 0
    den = F(w[0]).denominator * F(w[1]).denominator  # a positive factor: same direction
    wq = (Q3(int(w[0] * den)), Q3(int(w[1] * den)))
    start = heading - (F(180, n) if centred else 0)
    ref = ray(start)
    hw = _half(ref, wq)
    k = 0
    for j in range(1, n):
        hb = 0 if 2 * j < n else 1  # boundary j is j * 360/n from boundary 0
        before = hw < hb if hw != hb else _cross(wq, ray(start + F(360 * j, n))) > 0
        if not before:
            k = j
    return k


# --- the state of Table 2 -------------------------------------------------------------
@dataclass(frozen=True)
class Perception:
    """The settings perception depends on (the model's defaults)."""

    near: float = 1000.0
    wall_range: float = 500.0
    fast: float = 25.0
    other_sectors: int = 6
    goal_sectors: int = 6
    wall_sectors: int = 4
    centred: bool = True
    turn_step: float = 45.0


def _integers(values) -> tuple[int, list[int]]:
    """A common power-of-two denominator of floats, and each float times it."""
    fr = [float(v).as_integer_ratio() for v in values]
    den = max(d for _, d in fr)
    return den, [n * (den // d) for n, d in fr]


def nearest_wall_points(x: float, y: float, segments):
    """The exact nearest wall points of (x, y): (squared distance, [offsets]), each
    offset the exact vector from (x, y) to a nearest point; (None, []) without walls."""
    flat = [v for seg in segments for v in seg]
    den, ints = _integers([x, y, *flat])
    px, py = ints[0], ints[1]
    cands = []
    for k in range(len(segments)):
        ax, ay, bx, by = ints[2 + 4 * k : 6 + 4 * k]
        ex, ey = bx - ax, by - ay
        ll = ex * ex + ey * ey
        num = (px - ax) * ex + (py - ay) * ey
        if ll == 0 or num <= 0:
            num, ll = 0, 1
        elif num >= ll:
            num = ll
        # the nearest point is a + (num / ll) e; its offset from (x, y), times ll:
        ox, oy = (ax - px) * ll + num * ex, (ay - py) * ll + num * ey
        cands.append((F(ox * ox + oy * oy, ll * ll), ox, oy, ll))
    if not cands:
        return None, []
    best = min(c[0] for c in cands)
    offsets = [(F(ox, ll * den), F(oy, ll * den)) for d2, ox, oy, ll in cands if d2 == best]
    return best / (den * den), offsets


def state(i: int, pos, headings, speeds, goals, segments, signal: int, case: str,
          cfg: Perception = Perception()) -> tuple[int, ...]:  # fmt: skip
    """Components (size, other, goal, wall, message, fast) of robot i's state, for two
    robots at ``pos`` (2 x 2 floats) with heading indices ``headings``."""
    j = 1 - i
    heading = F(cfg.turn_step) * int(headings[i])
    _, v = _integers([pos[i][0], pos[i][1], pos[j][0], pos[j][1], goals[i][0], goals[i][1],
                      cfg.near])  # fmt: skip
    x, y, xo, yo, gx, gy, near = v
    ox, oy = xo - x, yo - y
    size = 1 if ox * ox + oy * oy < near * near else 0
    other = sector((ox, oy), heading, cfg.other_sectors, cfg.centred)
    goal = sector((gx - x, gy - y), heading, cfg.goal_sectors, cfg.centred)
    d2, offsets = nearest_wall_points(pos[i][0], pos[i][1], segments)
    wall = cfg.wall_sectors
    if d2 is not None and d2 <= F(cfg.wall_range) ** 2:
        wall = min(sector(o, heading, cfg.wall_sectors, cfg.centred) for o in offsets)
    comm = 0 if case == "C" else (signal if signal >= 0 else 5)
    fast = 1 if F(speeds[i]) >= F(cfg.fast) else 0
    return size, other, goal, wall, comm, fast


# --- states to check -------------------------------------------------------------------
def random_states(world, n: int, rng: np.random.Generator, margin: float = 100.0):
    """``n`` states of two robots anywhere on the roads of ``world`` (a
    :class:`bodyexp.World`), at any heading, half of them snapped to a 10 mm grid (which
    puts many directions exactly on sector boundaries and many walls at equal distances),
    some with the robots on the centre line of a road."""
    w, h = world.size
    out = []
    while len(out) < n:
        pos = rng.uniform([margin, margin], [w - margin, h - margin], size=(2, 2))
        kind = rng.integers(0, 4)
        if kind == 1:
            pos = np.round(pos / 10.0) * 10.0
        elif kind == 2:  # on a centre line, where walls tie
            pos[:, 1] = world.starts[0, 1]
            pos[:, 0] = np.round(pos[:, 0])
        if any(_inside_block(world, px, py) for px, py in pos):
            continue
        heads = rng.integers(0, 8, size=2)
        speeds = rng.choice([10.0, 24.0, 25.0, 40.0], size=2)
        out.append((pos, heads, speeds))
    return out


def boundary_states(world, width: float):
    """States built to lie exactly on sector boundaries: every heading at exact
    distances from each wall (a diagonal heading puts an axis-aligned wall exactly on a
    boundary), on the centre line between two equally near walls, at the centre of the
    junction between equally near corners, with the goal or the other robot exactly
    perpendicular or diagonal to the heading."""
    w, h = world.size
    cy = float(world.starts[0, 1])
    cx = w / 2
    lo, hi = cy - width / 2, cy + width / 2
    gx = [float(g[0]) for g in world.goals]
    places = [(cx, cy), (500.0, cy), (2500.0, cy)]
    for d in (150.0, 200.0, 333.0, 499.0, 500.0, 501.0):
        places += [(cx, lo + d), (cx, hi - d), (d, cy), (w - d, cy)]
        places += [(g, cy + d) for g in gx] + [(g + d, cy + d) for g in gx]
        if world.blocks.size:  # the junction of the crossroad
            places += [(lo + d, lo + d), (hi - d, lo + d), (cx, lo + d), (lo + d, cy)]
    offsets = [(300.0, 300.0), (-300.0, 300.0), (0.0, 700.0), (700.0, 0.0), (1000.0, 0.0),
               (707.0, -707.0), (0.0, -1000.0)]  # fmt: skip
    out = []
    for x, y in places:
        for dx, dy in offsets:
            pos = np.array([[x, y], [x + dx, y + dy]], dtype=float)
            if not all(0 <= px <= w and 0 <= py <= h for px, py in pos):
                continue
            if any(_inside_block(world, px, py) for px, py in pos):
                continue
            for head in range(8):
                out.append((pos, np.array([head, (head + 3) % 8]), np.array([40.0, 25.0])))
    return out


def near_boundary_states(world, width: float, n: int, rng: np.random.Generator):
    """States within a few rounding units of a boundary, where computing a difference
    or a distance in floating point would decide the sector: the other robot or the
    goal almost exactly diagonal or perpendicular, far enough away that the float
    difference of the coordinates is rounded; a robot a few units in the last place off
    the centre line, where the two walls are almost equally near."""
    w, h = world.size
    cy = float(world.starts[0, 1])
    out = []
    while len(out) < n:
        kind = rng.integers(0, 3)
        x0 = float(rng.uniform(150, 700))
        y0 = cy + float(rng.uniform(-width / 2 + 150, width / 2 - 150))
        if kind == 0:  # the other robot about diagonal, or straight across
            d = float(rng.uniform(800, 2000))
            tilt = float(rng.choice([-3, -1, 0, 1, 3])) * 1e-16 * d
            dx, dy = [(d, d + tilt), (-d, d + tilt), (tilt, d), (d, tilt)][rng.integers(0, 4)]
            x1, y1 = x0 + dx, y0 + dy
        elif kind == 1:  # the goal straight across or diagonal
            gx = float(world.goals[0, 0])
            d = float(rng.uniform(0.01, 400))
            x0 = gx + float(rng.choice([0.0, d])) + float(rng.choice([-1, 0, 1])) * 1e-13
            y0 = cy + d * float(rng.choice([-1, 1]))
            x1, y1 = 2500.0, cy
        else:  # a few ulps off the centre line
            y0 = float(np.nextafter(cy, cy + rng.choice([-1, 1]) * 1e9))
            for _ in range(int(rng.integers(0, 3))):
                y0 = float(np.nextafter(y0, y0 + rng.choice([-1, 1])))
            x1, y1 = 2500.0, cy
        pos = np.array([[x0, y0], [x1, y1]])
        if not all(0 <= px <= w and 0 <= py <= h for px, py in pos):
            continue
        if any(_inside_block(world, px, py) for px, py in pos):
            continue
        out.append((pos, rng.integers(0, 8, size=2), np.array([40.0, 10.0])))
    return out


def _inside_block(world, x: float, y: float) -> bool:
    return any(x0 < x < x1 and y0 < y < y1 for x0, y0, x1, y1 in world.blocks)

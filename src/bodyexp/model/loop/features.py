"""The richer observation of a learner that generalises (``deep.observation = "rich"``).

Table 2's state is a handful of sectors and thresholds; a network can take more. Beside
the one-hot Table 2 state (which keeps the message a robot perceives), a robot's rich
observation is, in its own frame (x ahead, y to its left, turned by its heading):

- its goal: the vector to it, per :data:`SCALE` mm (2 numbers);
- its speed, per ``robot.speed_max`` (1);
- the ``deep.neighbours`` nearest other robots, nearest first (of equally near ones, the
  first counterclockwise from ahead): the vector to each (per
  :data:`SCALE`), its velocity relative to the robot's own (per ``robot.speed_max``),
  and 1 (5 numbers each; zeros and 0 where there are fewer robots). A robot at its goal
  stays an obstacle at rest and is seen as one;
- the nearest points of the ``deep.walls`` nearest walls, nearest first (ties as for the
  robots): the vector to each (per :data:`SCALE`) and 1 (3 numbers each; zeros and 0
  where there are fewer).

Positions, headings and speeds are the trial loop's own (``rf``, ``ri``), the heading
tables the model's, and the walls' nearest points those of
:func:`bodyexp.model.world.geometry.segment_point`, the function the robots' wall sensing
uses.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import jit, jit_inline, unmanaged
from ..world.geometry import segment_distance, segment_point
from .layout import HEAD, SPEED, VMAX, X, Y

#: Length that the vectors are measured in, mm.
SCALE = 1000.0
#: Numbers per neighbour robot and per wall.
PER_ROBOT, PER_WALL = 5, 3


def feature_size(neighbours: int, walls: int) -> int:
    """Numbers in a robot's rich observation (beside its Table 2 state)."""
    return 3 + PER_ROBOT * neighbours + PER_WALL * walls


@jit_inline
def _turn(dx, dy, c, s):
    """(dx, dy) in the frame of a robot heading (c, s)."""
    return c * dx + s * dy, c * dy - s * dx


@jit_inline
def _angle(fx, fy):
    """Direction of (fx, fy) in the robot's frame, counterclockwise from ahead, [0, 2 pi)."""
    a = math.atan2(fy, fx)
    return a + 2.0 * math.pi if a < 0.0 else a


@jit_inline
def _insert(order, dist, angle, m, item, d, a):
    """Insert ``item`` at distance ``d`` and direction ``a`` into the first ``m`` entries,
    kept nearest first; of equally near ones the first counterclockwise from ahead (ahead,
    left, behind, right: a rotated situation sees the same order, as Table 2's wall
    sectors do). Returns m + 1."""
    k = m
    while k > 0 and (dist[k - 1] > d or (dist[k - 1] == d and angle[k - 1] > a)):
        dist[k] = dist[k - 1]
        angle[k] = angle[k - 1]
        order[k] = order[k - 1]
        k -= 1
    dist[k] = d
    angle[k] = a
    order[k] = item
    return m + 1


@jit_inline
def robot_features(i, rf, ri, goals, segments, cos_t, sin_t, p, neighbours, walls, order,
                   dist, angle, out):  # fmt: skip
    """Robot ``i``'s rich observation into ``out`` (``order``, ``dist`` and ``angle``
    scratch space of at least max(robots, walls) entries)."""
    n = rf.shape[0]
    h = ri[i, HEAD]
    c = cos_t[h]
    s = sin_t[h]
    x = rf[i, X]
    y = rf[i, Y]
    vmax = p[VMAX]
    gx, gy = _turn(goals[i, 0] - x, goals[i, 1] - y, c, s)
    out[0] = gx / SCALE
    out[1] = gy / SCALE
    out[2] = rf[i, SPEED] / vmax
    vx = rf[i, SPEED] * cos_t[h]
    vy = rf[i, SPEED] * sin_t[h]
    m = 0
    for j in range(n):  # the other robots by distance (insertion: n is small)
        if j == i:
            continue
        rx, ry = _turn(rf[j, X] - x, rf[j, Y] - y, c, s)
        m = _insert(order, dist, angle, m, j, rx * rx + ry * ry, _angle(rx, ry))
    base = 3
    for k in range(neighbours):
        o = base + PER_ROBOT * k
        if k < m:
            j = order[k]
            hj = ri[j, HEAD]
            rx, ry = _turn(rf[j, X] - x, rf[j, Y] - y, c, s)
            ux, uy = _turn(rf[j, SPEED] * cos_t[hj] - vx, rf[j, SPEED] * sin_t[hj] - vy, c, s)
            out[o] = rx / SCALE
            out[o + 1] = ry / SCALE
            out[o + 2] = ux / vmax
            out[o + 3] = uy / vmax
            out[o + 4] = 1.0
        else:
            for q in range(PER_ROBOT):
                out[o + q] = 0.0
    m = 0
    for w in range(segments.shape[0]):  # the walls by distance
        d2, off, wp, wq, wr, ws = segment_point(x, y, segments[w, 0], segments[w, 1],
                                                segments[w, 2], segments[w, 3])  # fmt: skip
        fx, fy = _turn(wp - wq, wr - ws, c, s)
        m = _insert(order, dist, angle, m, w, segment_distance(d2, off, wp, wq, wr, ws),
                    _angle(fx, fy))  # fmt: skip
    base = 3 + PER_ROBOT * neighbours
    for k in range(walls):
        o = base + PER_WALL * k
        if k < m:
            w = order[k]
            d2, off, wp, wq, wr, ws = segment_point(x, y, segments[w, 0], segments[w, 1],
                                                    segments[w, 2], segments[w, 3])  # fmt: skip
            dx = wp - wq
            dy = wr - ws
            norm = math.sqrt(dx * dx + dy * dy)
            d = dist[k]
            if norm > 0.0:
                dx *= d / norm
                dy *= d / norm
            fx, fy = _turn(dx, dy, c, s)
            out[o] = fx / SCALE
            out[o + 1] = fy / SCALE
            out[o + 2] = 1.0
        else:
            for q in range(PER_WALL):
                out[o + q] = 0.0


@jit
def batch_features(rf, ri, goals, segments, cos_t, sin_t, p, neighbours, walls, out):
    """Every robot's rich observation in B worlds: ``rf``, ``ri`` (B, n, ...) -> ``out``
    (B, n, :func:`feature_size`)."""
    nb, n = rf.shape[0], rf.shape[1]
    # views that numba does not reference-count (bodyexp.model.jit.unmanaged): each robot's
    # call is passed them; the caller holds the arrays
    rf, ri, goals, segments = unmanaged(rf), unmanaged(ri), unmanaged(goals), unmanaged(segments)
    cos_t, sin_t, p, out = unmanaged(cos_t), unmanaged(sin_t), unmanaged(p), unmanaged(out)
    size = max(n, segments.shape[0]) + 1
    order = np.zeros(size, dtype=np.int64)
    dist = np.zeros(size)
    angle = np.zeros(size)
    for b in range(nb):
        for i in range(n):
            robot_features(i, rf[b], ri[b], goals, segments, cos_t, sin_t, p, neighbours,
                           walls, order, dist, angle, out[b, i])  # fmt: skip

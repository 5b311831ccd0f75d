"""The discrete, egocentric state of Table 2, computed the same way everywhere.

Components, in the order of the flat index: size of the other robot (2: far, near),
direction of the other robot (``other_sectors``), direction of the goal
(``goal_sectors``), direction of the nearest wall (``wall_sectors`` + none), the
other robot's message (5 + none in cases A and B; absent in case C), own speed
(2: slow, fast). "None" is always the last value of a component.
"""

from __future__ import annotations

import math

from .geometry import distance, nearest_wall
from .jit import jit
from .layout import (
    CENTRED,
    FAST,
    HEAD,
    N_COMM,
    N_GOAL,
    N_OTHER,
    N_WALL,
    NEAR,
    SIGNAL,
    SPEED,
    WALL_RANGE,
    X,
    Y,
)


@jit
def sector(dx, dy, c, s, n, centred):
    """Sector (0..n-1, counter-clockwise) of vector (dx, dy) seen from a heading with
    cosine ``c`` and sine ``s``; sector 0 is centred on the heading if ``centred``,
    else it starts at the heading. Sectors are half-open: [start, end)."""
    u = dx * c + dy * s
    v = dy * c - dx * s
    ang = math.atan2(v, u)
    width = 2.0 * math.pi / n
    if centred:
        ang += 0.5 * width
    k = int(math.floor(ang / width)) % n
    return k


@jit
def encode(size, other, goal, wall, comm, fast, p):
    """Flat state index from the components."""
    n_o = int(p[N_OTHER])
    n_g = int(p[N_GOAL])
    n_w = int(p[N_WALL]) + 1
    n_c = int(p[N_COMM])
    return ((((size * n_o + other) * n_g + goal) * n_w + wall) * n_c + comm) * 2 + fast


@jit
def decode(state, p, out):
    """Components of a flat state index, written into ``out`` (length 6)."""
    n_o = int(p[N_OTHER])
    n_g = int(p[N_GOAL])
    n_w = int(p[N_WALL]) + 1
    n_c = int(p[N_COMM])
    out[5] = state % 2
    state //= 2
    out[4] = state % n_c
    state //= n_c
    out[3] = state % n_w
    state //= n_w
    out[2] = state % n_g
    state //= n_g
    out[1] = state % n_o
    out[0] = state // n_o


@jit
def observe(i, rf, ri, segments, goals, p, cos_t, sin_t):
    """The discrete state of robot ``i`` (the other robot is ``1 - i``)."""
    j = 1 - i
    x = rf[i, X]
    y = rf[i, Y]
    c = cos_t[ri[i, HEAD]]
    s = sin_t[ri[i, HEAD]]
    centred = p[CENTRED] > 0.5
    ox = rf[j, X] - x
    oy = rf[j, Y] - y
    size = 1 if distance(rf[j, X], rf[j, Y], x, y) < p[NEAR] else 0
    other = sector(ox, oy, c, s, int(p[N_OTHER]), centred)
    goal = sector(goals[i, 0] - x, goals[i, 1] - y, c, s, int(p[N_GOAL]), centred)
    n_w = int(p[N_WALL])
    d, wx, wy = nearest_wall(x, y, segments)
    wall = n_w
    if d <= p[WALL_RANGE]:
        wall = sector(wx - x, wy - y, c, s, n_w, centred)
    comm = 0
    n_c = int(p[N_COMM])
    if n_c > 1:
        sig = ri[j, SIGNAL]
        comm = sig if sig >= 0 else n_c - 1
    fast = 1 if rf[i, SPEED] >= p[FAST] else 0
    return encode(size, other, goal, wall, comm, fast, p)

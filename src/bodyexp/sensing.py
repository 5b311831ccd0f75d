"""The discrete, egocentric state of Table 2, computed the same way everywhere.

Components, in the order of the flat index: size of the other robot (2: far, near),
direction of the other robot (``other_sectors``), direction of the goal
(``goal_sectors``), direction of the nearest wall (``wall_sectors`` + none), the
other robot's message (5 + none in cases A and B; absent in case C), own speed
(2: slow, fast). "None" is always the last value of a component.
"""

from __future__ import annotations

from .jit import jit, jit_inline
from .layout import (
    B_GOAL,
    B_OTHER,
    B_WALL,
    FAST,
    HEAD,
    N_COMM,
    N_GOAL,
    N_OTHER,
    N_WALL,
    NEAR,
    SIGNAL,
    SPEED,
    WALL_D,
    WALL_RANGE,
    WALL_X,
    WALL_Y,
    X,
    Y,
)


@jit_inline
def sector(dx, dy, c, s, table, start, n):
    """Sector (0..n-1, counter-clockwise) of vector (dx, dy) seen from a heading with
    cosine ``c`` and sine ``s``. ``table[start:start + 2n]`` holds the unit vectors of
    the sector boundaries in the robot's frame (``layout.sector_table``); sector k lies
    between boundary k (included) and boundary k + 1 (excluded). Only products and
    comparisons: no transcendental function per step."""
    u = dx * c + dy * s
    v = dy * c - dx * s
    for k in range(n):
        j = start + 2 * k
        nxt = start + 2 * (k + 1) if k + 1 < n else start
        if table[j] * v - table[j + 1] * u >= 0.0 and table[nxt] * v - table[nxt + 1] * u < 0.0:
            return k
    return 0


@jit_inline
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


@jit_inline
def observe(i, rf, ri, goals, p, cos_t, sin_t):
    """The discrete state of robot ``i`` (the other robot is ``1 - i``); the nearest
    wall point is the one :func:`bodyexp.kernel.advance` stored in ``rf``."""
    j = 1 - i
    x = rf[i, X]
    y = rf[i, Y]
    c = cos_t[ri[i, HEAD]]
    s = sin_t[ri[i, HEAD]]
    ox = rf[j, X] - x
    oy = rf[j, Y] - y
    size = 1 if ox * ox + oy * oy < p[NEAR] * p[NEAR] else 0
    other = sector(ox, oy, c, s, p, int(p[B_OTHER]), int(p[N_OTHER]))
    goal = sector(goals[i, 0] - x, goals[i, 1] - y, c, s, p, int(p[B_GOAL]), int(p[N_GOAL]))
    n_w = int(p[N_WALL])
    wall = n_w
    if rf[i, WALL_D] <= p[WALL_RANGE]:
        wall = sector(rf[i, WALL_X] - x, rf[i, WALL_Y] - y, c, s, p, int(p[B_WALL]), n_w)
    comm = 0
    n_c = int(p[N_COMM])
    if n_c > 1:
        sig = ri[j, SIGNAL]
        comm = sig if sig >= 0 else n_c - 1
    fast = 1 if rf[i, SPEED] >= p[FAST] else 0
    return encode(size, other, goal, wall, comm, fast, p)

"""Compiled geometry of the world: the nearest point of a wall, distances.

Walls and the outer boundary are line segments ``(ax, ay, bx, by)`` in an
``(n, 4)`` float array, so any map made of straight walls needs no kernel change.

The nearest point of a segment is returned with an exact description of the direction
from the robot to it, as four floats ``(p, q, r, s)`` meaning ``(p - q, r - s)`` (see
:mod:`bodyexp.model.world.predicates`): for an end point or the foot on an axis-aligned wall this
is the offset itself (the foot on a horizontal wall is straight above or below the
robot, so ``p - q`` is exactly 0, never a rounding unit off); for the foot on an
oblique wall it is the wall's normal, which is exactly the direction of the foot.
"""

from __future__ import annotations

import math

import numpy as np

from ..jit import jit, jit_inline
from .predicates import EPS, FILTER, sign_sum4, two_prod, two_sum


@jit_inline
def segment_point(x, y, ax, ay, bx, by):
    """The point of segment a-b nearest to (x, y).

    Returns:
        (d2, offset, p, q, r, s): d2 the squared distance (floating point); the
        direction ``(p - q, r - s)`` from (x, y) to the point, exact; ``offset`` True
        when that direction is the offset itself (its length is the distance).
    """
    ex = bx - ax
    ey = by - ay
    if ey == 0.0 and ex != 0.0:  # horizontal
        lo = min(ax, bx)
        hi = max(ax, bx)
        if lo <= x <= hi:
            dy = ay - y
            return dy * dy, True, x, x, ay, y
        px = lo if x < lo else hi
        return _point(x, y, px, ay)
    if ex == 0.0 and ey != 0.0:  # vertical
        lo = min(ay, by)
        hi = max(ay, by)
        if lo <= y <= hi:
            dx = ax - x
            return dx * dx, True, ax, x, y, y
        py = lo if y < lo else hi
        return _point(x, y, ax, py)
    ll = ex * ex + ey * ey
    t = (x - ax) * ex + (y - ay) * ey
    if ll == 0.0 or t <= 0.0:
        return _point(x, y, ax, ay)
    if t >= ll:
        return _point(x, y, bx, by)
    cr = ex * (y - ay) - ey * (x - ax)
    d2 = cr * cr / ll
    if cr > 0.0:  # the robot is left of a->b: the foot lies along (ey, -ex)
        return d2, False, by, ay, ax, bx
    if cr < 0.0:
        return d2, False, ay, by, bx, ax
    return 0.0, True, x, x, y, y


@jit_inline
def _point(x, y, px, py):
    dx = px - x
    dy = py - y
    return dx * dx + dy * dy, True, px, x, py, y


@jit_inline
def nearer(d2a, offa, pa, qa, ra, sa, d2b, offb, pb, qb, rb, sb):
    """Compare two candidates of :func:`segment_point`: -1 when a is nearer, 1 when b
    is, 0 when they are equally near.

    Squared distances that differ by more than their rounding decide at once; closer
    than that, :func:`nearer_exact` decides. An oblique wall's foot is compared in
    floating point.
    """
    if d2a < d2b * (1.0 - FILTER):
        return -1
    if d2b < d2a * (1.0 - FILTER):
        return 1
    if not (offa and offb):
        return -1 if d2a < d2b else (1 if d2b < d2a else 0)
    return nearer_exact(pa, qa, ra, sa, pb, qb, rb, sb)


@jit
def nearer_exact(pa, qa, ra, sa, pb, qb, rb, sb):
    """sign(|(pa - qa, ra - sa)|^2 - |(pb - qb, rb - sb)|^2), exactly.

    A call of its own, of numbers only (cheap, and rarely made): axis-aligned offsets
    and mirror images decide by comparing differences; otherwise double-double lengths
    decide unless the two agree to 1e-31; then an exact sum of 24 floats does.
    """
    if pa == qa and pb == qb:  # both straight up or down: compare |r - s| exactly
        return _compare_abs(ra, sa, rb, sb)
    if ra == sa and rb == sb:
        return _compare_abs(pa, qa, pb, qb)
    # the four differences exactly, as (high, low) pairs
    xa, xal = _abs_pair(pa, qa)
    ya, yal = _abs_pair(ra, sa)
    xb, xbl = _abs_pair(pb, qb)
    yb, ybl = _abs_pair(rb, sb)
    if (xa == xb and xal == xbl and ya == yb and yal == ybl) or (
        xa == yb and xal == ybl and ya == xb and yal == xbl
    ):
        return 0  # the same lengths (mirror images): equally near
    ah, al = _norm2_dd(xa, xal, ya, yal)
    bh, bl = _norm2_dd(xb, xbl, yb, ybl)
    dh, dl = two_sum(ah, -bh)
    d = dh + (dl + (al - bl))
    if abs(d) > 16.0 * EPS * EPS * (ah + bh):
        return -1 if d < 0.0 else 1
    buf = np.empty(48)
    n = _squares(pa, qa, 1.0, buf, 0)
    n = _squares(ra, sa, 1.0, buf, n)
    n = _squares(pb, qb, -1.0, buf, n)
    n = _squares(rb, sb, -1.0, buf, n)
    return sign_of_sum(buf, n)


@jit_inline
def _norm2_dd(x, xl, y, yl):
    """(x + xl)**2 + (y + yl)**2 in double-double (the squares of the low parts,
    below 1e-32 of the whole, left out)."""
    p1, e1 = two_prod(x, x)
    p2, e2 = two_prod(y, y)
    h, lo = two_sum(p1, p2)
    return two_sum(h, lo + e1 + e2 + 2.0 * (x * xl + y * yl))


@jit_inline
def _abs_pair(a, b):
    """|a - b| exactly, as (high, low) with high = fl(|a - b|)."""
    h, lo = two_sum(a, -b)
    return (h, lo) if h >= 0.0 else (-h, -lo)


@jit_inline
def _compare_abs(a, b, c, d):
    """sign(|a - b| - |c - d|), exactly."""
    u = 1.0 if a - b >= 0.0 else -1.0
    v = 1.0 if c - d >= 0.0 else -1.0
    return sign_sum4(u * a, -u * b, -v * c, v * d)


@jit_inline
def _squares(a, b, sign, buf, n):
    """Append the six floats whose sum is exactly sign * (a - b)**2 to ``buf[n:]``."""
    h, lo = two_sum(a, -b)
    p1, e1 = two_prod(h, h)
    p2, e2 = two_prod(2.0 * h, lo)
    p3, e3 = two_prod(lo, lo)
    buf[n] = sign * p1
    buf[n + 1] = sign * e1
    buf[n + 2] = sign * p2
    buf[n + 3] = sign * e2
    buf[n + 4] = sign * p3
    buf[n + 5] = sign * e3
    return n + 6


@jit_inline
def sign_of_sum(buf, n):
    """The exact sign of ``buf[0] + ... + buf[n-1]``; ``buf`` must have room for 2n.

    The terms are accumulated into nonoverlapping partial sums (Shewchuk's algorithm,
    as in Python's ``math.fsum``), kept in ``buf[n:]``; the largest nonzero partial has
    the sign of the whole sum.
    """
    m = 0
    for i in range(n):
        x = buf[i]
        if x == 0.0:
            continue
        j = 0
        for k in range(m):
            y = buf[n + k]
            if abs(x) < abs(y):
                x, y = y, x
            hi = x + y
            lo = y - (hi - x)
            if lo != 0.0:
                buf[n + j] = lo
                j += 1
            x = hi
        buf[n + j] = x
        m = j + 1
    for k in range(m - 1, -1, -1):
        v = buf[n + k]
        if v != 0.0:
            return 1 if v > 0.0 else -1
    return 0


@jit_inline
def segment_distance(d2, off, p, q, r, s):
    """The distance of a :func:`segment_point` candidate: for an axis-aligned foot the
    correctly rounded |difference|, else the square root of d2."""
    if off and p == q:
        return abs(r - s)
    if off and r == s:
        return abs(p - q)
    return math.sqrt(d2)


@jit_inline
def wall_distance(x, y, segments):
    """Distance from (x, y) to the nearest wall point (``inf`` without walls)."""
    best = math.inf
    for k in range(segments.shape[0]):
        d2, off, p, q, r, s = segment_point(
            x, y, segments[k, 0], segments[k, 1], segments[k, 2], segments[k, 3]
        )
        d = segment_distance(d2, off, p, q, r, s)
        if d < best:
            best = d
    return best


@jit_inline
def distance(ax, ay, bx, by):
    """Euclidean distance, computed the same way everywhere (sqrt is exact-rounded)."""
    return math.sqrt((ax - bx) * (ax - bx) + (ay - by) * (ay - by))

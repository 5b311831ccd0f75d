"""Exact sign tests on floating-point inputs (compiled).

Perception classifies directions into sectors, and a direction exactly on a sector
boundary must land in the sector the documented half-open rule names, whatever the
rounding. Every test here decides the sign of an expression of float inputs as if it
were evaluated in exact arithmetic: a fast floating-point evaluation with a proven error
bound, and an exact (or, for irrational directions, double-double) evaluation only when
the fast one cannot decide. The techniques are the classic error-free transformations
(Knuth's two-sum, Dekker's product, Shewchuk's expansions).

A vector is passed as four floats ``(p, q, r, s)`` meaning ``(p - q, r - s)``, so that
the difference of two points is never rounded before its sign is known.
"""

from __future__ import annotations

from ..jit import jit, jit_inline

#: 2**-52, the spacing of doubles at 1.
EPS = 2.220446049250313e-16
#: A fast evaluation is trusted when its magnitude exceeds this many EPS times the
#: vector's 1-norm (the proven error is below 2 EPS; see ``side``).
FILTER = 4.0 * EPS
#: Dekker's splitter for doubles, 2**27 + 1.
SPLITTER = 134217729.0


@jit_inline
def two_sum(a, b):
    """(s, e) with s = fl(a + b) and a + b = s + e exactly."""
    s = a + b
    bb = s - a
    e = (a - (s - bb)) + (b - bb)
    return s, e


@jit_inline
def two_prod(a, b):
    """(p, e) with p = fl(a * b) and a * b = p + e exactly (Dekker, no FMA needed)."""
    p = a * b
    c = SPLITTER * a
    ah = c - (c - a)
    al = a - ah
    c = SPLITTER * b
    bh = c - (c - b)
    bl = b - bh
    e = ((ah * bh - p) + ah * bl + al * bh) + al * bl
    return p, e


@jit_inline
def _sign(x):
    return 1 if x > 0.0 else (-1 if x < 0.0 else 0)


@jit_inline
def sign_sum4(a, b, c, d):
    """The exact sign of a + b + c + d.

    The four terms are summed into a nonoverlapping expansion (Shewchuk's
    grow-expansion, every step a two-sum), whose sign is that of its largest component.
    """
    s1, e1 = two_sum(a, b)
    s2, e2 = two_sum(c, d)
    q, h0 = two_sum(s2, e1)
    q, h1 = two_sum(q, s1)
    q2, g0 = two_sum(e2, h0)
    q2, g1 = two_sum(q2, h1)
    q2, g2 = two_sum(q2, q)
    if q2 != 0.0:
        return _sign(q2)
    if g2 != 0.0:
        return _sign(g2)
    if g1 != 0.0:
        return _sign(g1)
    return _sign(g0)


@jit_inline
def side(bx, by, bxl, byl, exact, p, q, r, s, wx, wy, bound):
    """The sign of cross(b, w) = bx * wy - by * wx for w = (p - q, r - s), exactly.

    ``b`` is a boundary direction: when ``exact`` it is one of the eight directions at
    multiples of 45 degrees, given with components in {-1, 0, 1}; otherwise a unit vector
    ``(bx + bxl, by + byl)`` in double-double. ``wx``, ``wy`` are fl(p - q), fl(r - s)
    and ``bound`` is FILTER * (|wx| + |wy|), computed once by the caller.

    A vector between float points can lie exactly on a boundary only at a multiple of
    45 degrees (a rational direction; every other boundary of a rational angle in
    degrees has an irrational slope, by Niven's theorem). Those are decided exactly; the
    others never tie, and are evaluated in double-double when the fast test is unsure.
    """
    v = bx * wy - by * wx
    if v > bound:
        return 1
    if v < -bound:
        return -1
    return side_exact(bx, by, bxl, byl, exact, p, q, r, s)


@jit
def side_exact(bx, by, bxl, byl, exact, p, q, r, s):
    """The slow path of :func:`side` (a call of its own: it is rarely taken)."""
    if exact:
        # bx, by in {-1, 0, 1}: every product is exact, the sum of four floats is decided
        return sign_sum4(bx * r, -bx * s, by * q, -by * p)
    wxh, wxl = two_sum(p, -q)
    wyh, wyl = two_sum(r, -s)
    t1, t1l = two_prod(bx, wyh)
    t1l += bx * wyl + bxl * wyh
    t2, t2l = two_prod(by, wxh)
    t2l += by * wxl + byl * wxh
    h, low = two_sum(t1, -t2)
    return _sign(h + (low + (t1l - t2l)))

"""The discrete, egocentric state of Table 2, computed the same way everywhere.

Components, in the order of the flat index: size of the other robot (2: far, near),
direction of the other robot (``other_sectors``), direction of the goal
(``goal_sectors``), direction of the nearest wall (``wall_sectors`` + none), the
other robot's message (5 + none in cases A and B; absent in case C), own speed
(2: slow, fast). "None" is always the last value of a component. With more than two
robots, "the other robot" is the one :func:`perceive` picks.
"""

from __future__ import annotations

import math

from ..jit import jit, jit_inline
from ..world.geometry import distance, nearer, segment_distance, segment_point
from ..world.predicates import FILTER, side
from .layout import (
    ANSWER,
    ANSWER_ONCE,
    ANSWERED,
    B_GOAL,
    B_HEAD,
    B_OTHER,
    B_WALL,
    CH_RANGE,
    DELAY,
    DIR_STRIDE,
    FAST,
    GUESS_GOAL,
    GUESS_OTHER,
    GUESS_WALL,
    HEAD,
    HEAR_ADDRESSEE,
    HEAR_RANGE,
    HEAR_WITHIN,
    HEARD,
    HEARD_BY,
    IMPERFECT,
    LOST,
    MESSAGE,
    MESSAGE_MOVE,
    MESSAGE_REQUEST,
    MESSAGE_SYMBOL,
    N_ANSWER,
    N_COMM,
    N_GOAL,
    N_OTHER,
    N_ROBOTS,
    N_WALL,
    NEAR,
    PERCEIVE,
    PERCEIVE_AHEAD,
    PERCEIVED,
    SEEN,
    SENDER,
    SIG_AGE,
    SIGNAL,
    SPEED,
    SPOKEN,
    TARGET,
    WALL_D,
    WALL_P,
    WALL_Q,
    WALL_R,
    WALL_RANGE,
    WALL_S,
    X,
    Y,
)


@jit_inline
def sector(p, q, r, s, h, table, base, n):
    """Sector (0..n-1, counter-clockwise) of the vector ``(p - q, r - s)`` seen from
    heading index ``h``, decided exactly (see :mod:`bodyexp.model.world.predicates`).

    ``table[base:]`` holds the world-frame directions of the n boundaries for every
    heading (``layout.boundary_table``); sector k lies between boundary k (included)
    and boundary k + 1 (excluded). The zero vector is in sector 0.

    The boundaries are tested in floating point; a test that its error bound cannot
    decide (a vector on or within rounding of a boundary) hands the whole decision to
    :func:`sector_exact`.
    """
    if n <= 2:
        return sector_exact(p, q, r, s, h, table, base, n)
    wx = p - q
    wy = r - s
    bound = FILTER * (abs(wx) + abs(wy))
    e = base + h * n * DIR_STRIDE
    v = table[e] * wy - table[e + 1] * wx
    if abs(v) <= bound:
        return sector_exact(p, q, r, s, h, table, base, n)
    first = v > 0.0
    prev = first
    for k in range(n):
        if k + 1 < n:
            j = e + (k + 1) * DIR_STRIDE
            v = table[j] * wy - table[j + 1] * wx
            if abs(v) <= bound:
                return sector_exact(p, q, r, s, h, table, base, n)
            nxt = v > 0.0
        else:
            nxt = first
        if prev and not nxt:
            return k
        prev = nxt
    return 0


@jit_inline
def sector_from(p, q, r, s, h, table, base, n, guess):
    """:func:`sector`, testing sector ``guess`` (0..n-1) first: the vector is in it when
    it is on the left of its first boundary and on the right of the next, both decided by
    the float filter (with n > 2 sectors each is narrower than 180 degrees, so these two
    tests alone place it). Otherwise the whole :func:`sector`; the result never depends
    on the guess."""
    if n > 2:
        wx = p - q
        wy = r - s
        bound = FILTER * (abs(wx) + abs(wy))
        j = base + (h * n + guess) * DIR_STRIDE
        if table[j] * wy - table[j + 1] * wx > bound:
            j = j + DIR_STRIDE if guess + 1 < n else base + h * n * DIR_STRIDE
            if table[j] * wy - table[j + 1] * wx < -bound:
                return guess
    return sector(p, q, r, s, h, table, base, n)


@jit
def sector_exact(p, q, r, s, h, table, base, n):
    """:func:`sector` with every boundary decided by the exact test."""
    if n == 1:
        return 0
    wx = p - q
    wy = r - s
    bound = FILTER * (abs(wx) + abs(wy))
    e = base + h * n * DIR_STRIDE
    first = _side(table, e, p, q, r, s, wx, wy, bound)
    if n == 2:
        if first != 0:
            return 0 if first > 0 else 1
        # on the boundary line: along boundary 0 (or the zero vector) is sector 0; the
        # dot product with boundary 0 is the cross product with it turned by -90 degrees
        d = side(table[e + 1], -table[e], table[e + 3], -table[e + 2], table[e + 4] > 0.5,
                 p, q, r, s, wx, wy, bound)  # fmt: skip
        return 0 if d >= 0 else 1
    prev = first >= 0
    for k in range(n):
        nxt = (_side(table, e + (k + 1) * DIR_STRIDE, p, q, r, s, wx, wy, bound) >= 0
               if k + 1 < n else first >= 0)  # fmt: skip
        if prev and not nxt:
            return k
        prev = nxt
    return 0


@jit_inline
def _side(table, j, p, q, r, s, wx, wy, bound):
    return side(table[j], table[j + 1], table[j + 2], table[j + 3], table[j + 4] > 0.5,
                p, q, r, s, wx, wy, bound)  # fmt: skip


@jit_inline
def sense_wall(x, y, h, segments, p):
    """The nearest wall point of a robot at (x, y) with heading index ``h``.

    Among equally near points within the sensing range the one in the lowest wall
    sector (front, left, back, right) is taken, so that situations that are rotations
    of each other see the same wall. Returns (distance, p, q, r, s): the exact
    direction ``(p - q, r - s)`` to the point (see :mod:`bodyexp.model.world.geometry`); distance
    ``inf`` without walls.
    """
    best = math.inf
    second = math.inf
    b_off = True
    bp = x
    bq = x
    br = y
    bs = y
    for k in range(segments.shape[0]):
        d2, off, cp, cq, cr, cs = segment_point(
            x, y, segments[k, 0], segments[k, 1], segments[k, 2], segments[k, 3]
        )
        if d2 < best:
            second = best
            best, b_off, bp, bq, br, bs = d2, off, cp, cq, cr, cs
        elif d2 < second:
            second = d2
    if best == math.inf:
        return math.inf, bp, bq, br, bs
    d = segment_distance(best, b_off, bp, bq, br, bs)
    if second <= best * (1.0 + FILTER) and d <= p[WALL_RANGE] * (1.0 + FILTER):
        # another wall point is about as near, and the choice is seen: decide exactly
        return sense_wall_exact(x, y, h, segments, p)
    return d, bp, bq, br, bs


@jit
def sense_wall_exact(x, y, h, segments, p):
    """:func:`sense_wall` with nearness decided exactly and ties broken by sector."""
    best = math.inf
    b_off = True
    bp = x
    bq = x
    br = y
    bs = y
    n_w = int(p[N_WALL])
    base = int(p[B_WALL])
    for k in range(segments.shape[0]):
        d2, off, cp, cq, cr, cs = segment_point(
            x, y, segments[k, 0], segments[k, 1], segments[k, 2], segments[k, 3]
        )
        if best == math.inf:
            c = -1
        else:
            c = nearer(d2, off, cp, cq, cr, cs, best, b_off, bp, bq, br, bs)
            if c == 0 and sector(cp, cq, cr, cs, h, p, base, n_w) < sector(
                bp, bq, br, bs, h, p, base, n_w
            ):
                c = -1
        if c < 0:
            best, b_off, bp, bq, br, bs = d2, off, cp, cq, cr, cs
    return segment_distance(best, b_off, bp, bq, br, bs), bp, bq, br, bs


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
def perceive(i, rf, ri, p):
    """Which robot robot ``i`` perceives, and the message it sees; into ``ri[i]``.

    The other robot of Table 2 is the nearest other one (``sensing.perceive =
    nearest``; equally near: the lower number), or the nearest one less than 90 degrees
    off the heading (``nearest-ahead``; the nearest one when none is). The message, as
    the scheme's kind (bodyexp.model.schemes): a request, the one robot ``i`` hears from
    the robot it perceives, else the one from the nearest robot it hears a request from
    (:func:`_hears_request`); a move, the latest move of the robot it perceives where it
    hears it (:func:`_within`); -1 for none. With two robots this is simply the other one.
    """
    if int(p[N_ROBOTS]) > 2:
        perceive_among(i, rf, ri, p)
        return
    j = 1 - i
    ri[i, PERCEIVED] = j
    msg = -1
    message = int(p[MESSAGE])
    if (_broadcast(message) and _within(j, i, rf, p) and _audible(j, i, rf, ri, p)) or (
            message == MESSAGE_REQUEST and _hears_request(j, i, rf, ri, p)):  # fmt: skip
        msg = ri[j, SIGNAL]
    ri[i, SEEN] = msg
    ri[i, SENDER] = j if msg >= 0 else -1


@jit_inline
def perceive_among(i, rf, ri, p):
    """:func:`perceive` with more than two robots (a call of its own: the two-robot
    case, the paper's, stays small)."""
    n = int(p[N_ROBOTS])
    x = rf[i, X]
    y = rf[i, Y]
    ahead = int(p[PERCEIVE]) == PERCEIVE_AHEAD
    e = int(p[B_HEAD]) + ri[i, HEAD] * DIR_STRIDE
    best = math.inf
    best_ahead = math.inf
    j = -1
    ja = -1
    for k in range(n):
        if k == i:
            continue
        d2 = (rf[k, X] - x) * (rf[k, X] - x) + (rf[k, Y] - y) * (rf[k, Y] - y)
        if j < 0 or _closer(d2, k, best, j, rf, x, y):
            best = d2
            j = k
        if (
            ahead
            and _is_ahead(rf[k, X], x, rf[k, Y], y, p, e)
            and (ja < 0 or _closer(d2, k, best_ahead, ja, rf, x, y))
        ):
            best_ahead = d2
            ja = k
    if ja >= 0:
        j = ja
    ri[i, PERCEIVED] = j
    msg = -1
    sender = -1
    message = int(p[MESSAGE])
    if _broadcast(message):
        if _within(j, i, rf, p) and _audible(j, i, rf, ri, p):
            msg = ri[j, SIGNAL]
            sender = j
    elif message == MESSAGE_REQUEST:
        if _hears_request(j, i, rf, ri, p):
            msg = ri[j, SIGNAL]
            sender = j
        else:
            best = math.inf
            for k in range(n):
                if k == i or not _hears_request(k, i, rf, ri, p):
                    continue
                d2 = (rf[k, X] - x) * (rf[k, X] - x) + (rf[k, Y] - y) * (rf[k, Y] - y)
                if sender < 0 or _closer(d2, k, best, sender, rf, x, y):
                    best = d2
                    sender = k
            if sender >= 0:
                msg = ri[sender, SIGNAL]
    ri[i, SEEN] = msg
    ri[i, SENDER] = sender if msg >= 0 else -1


@jit_inline
def _hears_request(j, i, rf, ri, p):
    """Whether robot i hears a request of robot j that it may still answer: j's request
    stands, i is among its hearers (the scheme's ``hearers``: its addressee, within
    ``case.hearing_range`` of j, or any robot), with ``case.request_answer = once`` i has
    not answered it yet, and it crossed the channel (:func:`_audible`)."""
    if ri[j, SIGNAL] < 0:
        return False
    by = int(p[HEARD_BY])
    if by == HEAR_ADDRESSEE:
        if ri[j, TARGET] != i:
            return False
    elif by == HEAR_WITHIN and not _in_range(j, i, rf, p):
        return False
    if int(p[ANSWER]) == ANSWER_ONCE and ri[i, ANSWERED + j] == ri[j, SPOKEN]:
        return False
    # the channel last: on the paper's a single test (the hot path of many robots)
    return p[IMPERFECT] == 0.0 or _reaches(j, i, rf, ri, p)


@jit_inline
def _broadcast(message):
    """Whether a scheme's messages are seen by the robot perceiving the speaker, as
    information (a move, or a symbol), not answered."""
    return message == MESSAGE_MOVE or message == MESSAGE_SYMBOL


@jit_inline
def _audible(j, i, rf, ri, p):
    """Whether robot j's message reaches robot i over the channel: one stands, it was not
    lost (``channel.loss``), it has been underway longer than ``channel.delay`` cycles,
    and, where the scheme sets no range of its own, i is within ``channel.range`` of j
    (0: any distance)."""
    if ri[j, SIGNAL] < 0:
        return False
    if p[IMPERFECT] == 0.0:  # the paper's channel: every message standing is heard
        return True
    return _reaches(j, i, rf, ri, p)


@jit
def _reaches(j, i, rf, ri, p):
    """:func:`_audible` on a channel that is not the paper's (a call of its own, out of
    the trial loop's hot path)."""
    if ri[j, LOST] != 0:
        return False
    delay = int(p[DELAY])
    if delay > 0 and ri[j, SIG_AGE] <= delay:  # heard ``delay`` cycles later than at once
        return False
    r = p[CH_RANGE]
    if r > 0.0 and int(p[HEARD_BY]) != HEAR_WITHIN:
        return distance(rf[j, X], rf[j, Y], rf[i, X], rf[i, Y]) <= r
    return True


@jit_inline
def _within(j, i, rf, p):
    """Whether robot i is within hearing of robot j: always, but where the scheme's
    messages are heard within ``case.hearing_range`` (the distance of the two centres at
    most that)."""
    return int(p[HEARD_BY]) != HEAR_WITHIN or _in_range(j, i, rf, p)


@jit_inline
def _in_range(j, i, rf, p):
    """Whether the centres of robots i and j are at most ``case.hearing_range`` apart."""
    return distance(rf[j, X], rf[j, Y], rf[i, X], rf[i, Y]) <= p[HEAR_RANGE]


@jit_inline
def _closer(d2, k, best, b, rf, x, y):
    """Whether robot k (squared distance d2) is nearer to (x, y) than robot b (best),
    exactly; equally near, the lower number wins."""
    if d2 < best * (1.0 - FILTER):
        return True
    if d2 > best * (1.0 + FILTER):
        return False
    c = nearer(d2, True, rf[k, X], x, rf[k, Y], y, best, True, rf[b, X], x, rf[b, Y], y)
    return c < 0 or (c == 0 and k < b)


@jit_inline
def _is_ahead(p1, q1, r1, s1, p, e):
    """Whether (p1 - q1, r1 - s1) is less than 90 degrees off the heading whose
    direction is at ``p[e:]``: its dot product with it is positive, exactly."""
    wx = p1 - q1
    wy = r1 - s1
    bound = FILTER * (abs(wx) + abs(wy))
    # the dot product with (hx, hy) is the cross product with (hy, -hx)
    return side(p[e + 1], -p[e], p[e + 3], -p[e + 2], p[e + 4] > 0.5, p1, q1, r1, s1,
                wx, wy, bound) > 0  # fmt: skip


@jit_inline
def observe(i, rf, ri, goals, p):
    """The discrete state of robot ``i``: :func:`perceive` decides the other robot and
    the message; the nearest wall point is the one :func:`sense_wall` found at the
    last move."""
    perceive(i, rf, ri, p)
    j = ri[i, PERCEIVED]
    x = rf[i, X]
    y = rf[i, Y]
    h = ri[i, HEAD]
    ox = rf[j, X] - x
    oy = rf[j, Y] - y
    size = 1 if ox * ox + oy * oy < p[NEAR] * p[NEAR] else 0
    other = sector_from(rf[j, X], x, rf[j, Y], y, h, p, int(p[B_OTHER]), int(p[N_OTHER]),
                        ri[i, GUESS_OTHER])  # fmt: skip
    ri[i, GUESS_OTHER] = other
    goal = sector_from(goals[i, 0], x, goals[i, 1], y, h, p, int(p[B_GOAL]), int(p[N_GOAL]),
                       ri[i, GUESS_GOAL])  # fmt: skip
    ri[i, GUESS_GOAL] = goal
    n_w = int(p[N_WALL])
    wall = n_w
    if rf[i, WALL_D] <= p[WALL_RANGE]:
        wall = sector_from(rf[i, WALL_P], rf[i, WALL_Q], rf[i, WALL_R], rf[i, WALL_S], h, p,
                           int(p[B_WALL]), n_w, ri[i, GUESS_WALL])  # fmt: skip
        ri[i, GUESS_WALL] = wall
    comm = 0
    n_c = int(p[N_COMM])
    if n_c > 1:
        # the message seen (a move, or none: the last value), times the answer to the
        # robot's own latest request where its scheme perceives it
        n_a = int(p[N_ANSWER])
        sig = ri[i, SEEN]
        comm = sig if sig >= 0 else n_c // n_a - 1
        if n_a > 1:
            comm = comm * n_a + ri[i, HEARD]
    fast = 1 if rf[i, SPEED] >= p[FAST] else 0
    return encode(size, other, goal, wall, comm, fast, p)

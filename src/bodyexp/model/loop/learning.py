"""SMDP Q-learning (Eq. 1-2), Boltzmann selection (Eq. 3), the action adjustment.

Each function works on Q-table ``q[t]`` (``q`` is tables x states x actions: one table
per robot, or one shared by all; indexing it in place, rather than passing the view
``q[t]``, keeps the compiled loop free of reference counting) and draws its random
numbers from a generator state ``rng`` (see :mod:`bodyexp.model.loop.rng`). Robot ``i``'s
transition in progress is row ``i`` of ``li`` / ``lf``.
"""

from __future__ import annotations

import math

from ..jit import jit, jit_inline, unmanaged
from ..words import N_MOVES
from .layout import (
    ALPHA,
    GAMMA,
    GPOW,
    L_ACTION,
    L_PENDING,
    L_STATE,
    N_ACTIONS,
    RSUM,
    RULE,
    RULE_ALWAYS,
    RULE_BOLTZMANN,
    RULE_BOTH,
    RULE_GREEDY,
    RULE_JOINT,
    SELECT_FLAT,
    SELECTION,
    TEMP,
)
from .rng import uniform


@jit_inline
def weights_within(q, t, s, lo, hi, temperature, w):
    """exp((Q(s,a) - max Q(s,.)) / T) for actions ``lo`` .. ``hi - 1``, into ``w``;
    returns their sum. Subtracting the maximum keeps every value finite (Eq. 3)."""
    m = q[t, s, lo]
    for a in range(lo + 1, hi):
        if q[t, s, a] > m:
            m = q[t, s, a]
    total = 0.0
    for a in range(lo, hi):
        e = math.exp((q[t, s, a] - m) / temperature)
        w[a] = e
        total += e
    return total


@jit_inline
def boltzmann_within(q, t, s, lo, hi, temperature, rng, w):
    """An action drawn from Eq. 3 over actions ``lo`` .. ``hi - 1`` of state ``s``."""
    total = weights_within(q, t, s, lo, hi, temperature, w)
    target = uniform(rng) * total
    acc = 0.0
    for a in range(lo, hi - 1):
        acc += w[a]
        if target < acc:
            return a
    return hi - 1


@jit_inline
def boltzmann_weights(q, t, s, n, temperature, w):
    """:func:`weights_within` for the first ``n`` actions."""
    return weights_within(q, t, s, 0, n, temperature, w)


@jit
def boltzmann_probabilities(q, t, s, n, temperature, out):
    """p(a|s) of Eq. 3 for the first ``n`` actions, into ``out``."""
    total = boltzmann_weights(q, t, s, n, temperature, out)
    for a in range(n):
        out[a] /= total


@jit_inline
def boltzmann(q, t, s, n, temperature, rng, w):
    """An action drawn from Eq. 3 over the first ``n`` actions of state ``s``;
    ``w`` is scratch space of length >= n."""
    return boltzmann_within(q, t, s, 0, n, temperature, rng, w)


@jit_inline
def select(q, t, s, n, p, rng, w):
    """The robot's own (selfish) action in state ``s`` among its ``n`` actions:
    :func:`boltzmann` over all of them, or (``learning.selection = move-or-speak``, with
    speech acts) :func:`select_grouped`."""
    if int(p[SELECTION]) == SELECT_FLAT or n <= N_MOVES:
        return boltzmann(q, t, s, n, p[TEMP], rng, w)
    return select_grouped(q, t, s, n, p[TEMP], rng, w)


@jit
def select_grouped(q, t, s, n, temperature, rng, w):
    """First moving or speaking, by Boltzmann selection over the best Q-value of the
    moves and that of the speech acts, then Eq. 3 within the group (a call of its own:
    the trial loop stays small where the reading is not chosen)."""
    best_move = q[t, s, 0]
    for a in range(1, N_MOVES):
        best_move = max(best_move, q[t, s, a])
    best_speech = q[t, s, N_MOVES]
    for a in range(N_MOVES + 1, n):
        best_speech = max(best_speech, q[t, s, a])
    lo, hi = (N_MOVES, n) if _pair_draw(best_move, best_speech, temperature, rng) else (0, N_MOVES)
    return boltzmann_within(q, t, s, lo, hi, temperature, rng, w)


@jit_inline
def _pair_draw(qs, qr, temperature, rng):
    """Eq. 3 between two actions of values ``qs`` and ``qr``: whether the second is drawn.
    The larger value's weight is exp(0) = 1, the other's exp(difference / T)."""
    if qs > qr:
        ws = 1.0
        wr = math.exp((qr - qs) / temperature)
    else:
        ws = math.exp((qs - qr) / temperature)
        wr = 1.0
    return uniform(rng) * (ws + wr) < wr


@jit_inline
def adjust(q, t, s, selfish, request, rule, temperature, rng):
    """The action adjustment function: the selfish action or the request ``request``.

    Rules: boltzmann (Eq. 3 over the two actions' Q-values), greedy (accept iff
    Q(s, request) >= Q(s, selfish)), always, never. Returns the action to execute.
    """
    if request < 0 or request == selfish:
        return selfish
    if rule == RULE_ALWAYS:
        return request
    qs = q[t, s, selfish]
    qr = q[t, s, request]
    if rule == RULE_GREEDY:
        return request if qr >= qs else selfish
    if rule == RULE_BOLTZMANN:
        return request if _pair_draw(qs, qr, temperature, rng) else selfish
    return selfish


@jit_inline
def answer(q, t, s, selfish, request, bonus, p, rng):
    """The action adjustment of ``adjustment.rule`` (:func:`adjust`, :func:`answer_joint`,
    or for ``both`` the request accepted iff ``bonus``, the speaker's gain that the
    request carries (:func:`message_value`), and the receiver's own, Q(s, request) -
    Q(s, selfish), are both >= 0)."""
    rule = int(p[RULE])
    if request < 0 or request == selfish or (rule != RULE_JOINT and rule != RULE_BOTH):
        return adjust(q, t, s, selfish, request, rule, p[TEMP], rng)
    if rule == RULE_BOTH:
        return request if bonus >= 0.0 and q[t, s, request] >= q[t, s, selfish] else selfish
    return answer_joint(q, t, s, selfish, request, bonus, p[TEMP], rng)


@jit_inline
def carries_value(p) -> bool:
    """Does a request carry a value of its speaker's (``adjustment.rule`` joint or both)?"""
    rule = int(p[RULE])
    return rule == RULE_JOINT or rule == RULE_BOTH


@jit_inline
def carried_value(values, a, p):
    """The value a request carries, from its speaker's Q-values ``values`` (one state's
    row) and its speech act ``a``: for ``joint`` Q(a); for ``both`` its gain, Q(a) less
    the speaker's best move's value (>= 0: the speaker's situation seems to improve if
    the request is obeyed)."""
    if int(p[RULE]) != RULE_BOTH:
        return values[a]
    best = values[0]
    for m in range(1, N_MOVES):
        if values[m] > best:
            best = values[m]
    return values[a] - best


@jit_inline
def message_value(q, t, k, li, p):
    """The value robot ``k``'s request carries (table ``t``, the state and action of its
    option in progress: :func:`carried_value`); 0 where it has no option pending."""
    if li[k, L_PENDING] == 0:
        return 0.0
    return carried_value(q[t, li[k, L_STATE]], li[k, L_ACTION], p)


@jit
def carried_values(values, actions, p, out):
    """:func:`carried_value` of each row of ``values`` (m x actions) with ``actions[k]``,
    into ``out`` (for learners whose values come from a network)."""
    for k in range(values.shape[0]):
        out[k] = carried_value(values[k], actions[k], p)


@jit
def answer_joint(q, t, s, selfish, request, bonus, temperature, rng):
    """``adjustment.rule = joint``: the request carries the speaker's Q-value of it,
    ``bonus``, added to the receiver's value of the requested move before the Boltzmann
    choice between the two (a call of its own, as :func:`select_grouped`)."""
    qs = q[t, s, selfish]
    qr = q[t, s, request] + bonus
    return request if _pair_draw(qs, qr, temperature, rng) else selfish


@jit_inline
def speaker_value(q, t, k, li):
    """Robot ``k``'s Q-value (table ``t``) of its option in progress: of its standing
    request, the speech act it decided (0 when it has none pending)."""
    if li[k, L_PENDING] == 0:
        return 0.0
    return q[t, li[k, L_STATE], li[k, L_ACTION]]


@jit_inline
def smdp_update(q, t, s, a, rsum, gpow, s_next, n, alpha, terminal):
    """Eq. 2: Q(s,a) <- (1-alpha) Q(s,a) + alpha (R + gamma^N max_a' Q(s',a')).

    ``rsum`` is Eq. 1's discounted sum, ``gpow`` is gamma^N; on a terminal
    transition (goal, collision) the bootstrap term is 0.
    """
    target = rsum
    if not terminal:
        m = q[t, s_next, 0]
        for b in range(1, n):
            if q[t, s_next, b] > m:
                m = q[t, s_next, b]
        target += gpow * m
    q[t, s, a] = (1.0 - alpha) * q[t, s, a] + alpha * target


@jit_inline
def reset_learner(i, li, lf):
    """No transition pending for robot ``i`` (the start of a trial)."""
    li[i, L_STATE] = -1
    li[i, L_ACTION] = -1
    li[i, L_PENDING] = 0
    lf[i, RSUM] = 0.0
    lf[i, GPOW] = 1.0


@jit_inline
def choose(q, t, i, s, seen, li, lf, p, rng, w, bonus=0.0):
    """Robot ``i``'s decision with Q-table ``t`` in its new state ``s``, having seen
    request ``seen`` (carrying the speaker's value ``bonus``, for ``adjustment.rule =
    joint``: :func:`speaker_value`).

    Closes the pending SMDP transition with ``s`` as s' (Eq. 2), draws the selfish
    action (Eq. 3), and lets the action adjustment answer the request (-1: none). The
    new transition starts with the action to execute. ``w`` is scratch space.
    Returns (action to execute, selfish action).
    """
    n_act = int(p[N_ACTIONS])
    if li[i, L_PENDING] == 1:
        smdp_update(q, t, li[i, L_STATE], li[i, L_ACTION], lf[i, RSUM], lf[i, GPOW], s, n_act,
                    p[ALPHA], False)  # fmt: skip
    selfish = select(q, t, s, n_act, p, rng, w)
    a = answer(q, t, s, selfish, seen, bonus, p, rng)
    li[i, L_STATE] = s
    li[i, L_ACTION] = a
    li[i, L_PENDING] = 1
    lf[i, RSUM] = 0.0
    lf[i, GPOW] = 1.0
    return a, selfish


@jit_inline
def credit(q, t, i, r, terminal, li, lf, p):
    """Robot ``i`` (Q-table ``t``) receives reward ``r`` for a step: Eq. 1's sum grows
    by gamma^N r.

    ``terminal`` (its own goal or collision) closes the transition with no bootstrap
    term; a transition the end of the trial cuts short (another robot's collision, the
    step limit) is closed by :func:`close` once the state it bootstraps from is known.
    """
    if li[i, L_PENDING] == 0:
        return
    accumulate(i, r, li, lf, p)
    if terminal:
        close(q, t, i, 0, True, li, lf, p)


@jit_inline
def accumulate(i, r, li, lf, p):
    """Eq. 1: robot ``i``'s discounted sum of its option grows by gamma^N r."""
    lf[i, RSUM] += lf[i, GPOW] * r
    lf[i, GPOW] *= p[GAMMA]


@jit_inline
def close(q, t, i, s_next, terminal, li, lf, p):
    """Close robot ``i``'s pending transition (Eq. 2), bootstrapping from ``s_next``
    unless ``terminal``."""
    if li[i, L_PENDING] == 0:
        return
    smdp_update(q, t, li[i, L_STATE], li[i, L_ACTION], lf[i, RSUM], lf[i, GPOW], s_next,
                int(p[N_ACTIONS]), p[ALPHA], terminal)  # fmt: skip
    li[i, L_PENDING] = 0


# --- many robots at once, with Q-values from elsewhere (a network) ------------------------


@jit
def choose_many(qv, seen, bonus, p, rng, w, actions, selfish):
    """The decisions of ``m`` robots from their Q-values ``qv`` (m x 1 x actions: a table
    of one state per robot, such as a network's outputs), robot k having seen request
    ``seen[k]`` (-1 none) carrying the speaker's value ``bonus[k]``: Eq. 3's selfish
    action and the action adjustment function, drawn as :func:`choose` draws them, into
    ``actions`` and ``selfish``."""
    n_act = int(p[N_ACTIONS])
    # views that numba does not reference-count (bodyexp.model.jit.unmanaged), as in the
    # trial loop; the caller holds the arrays
    qv, seen, bonus, p, rng = unmanaged(qv), unmanaged(seen), unmanaged(bonus), unmanaged(p), \
        unmanaged(rng)  # fmt: skip
    w, actions, selfish = unmanaged(w), unmanaged(actions), unmanaged(selfish)
    for k in range(qv.shape[0]):
        sf = select(qv, k, 0, n_act, p, rng, w)
        actions[k] = answer(qv, k, 0, sf, seen[k], bonus[k], p, rng)
        selfish[k] = sf


@jit
def begin_options(decide, state, action, li, lf, out_s, out_a, out_r, out_g, out_next, out_end):
    """Robots ``k`` with ``decide[k]`` begin an option (state, action), as :func:`choose`
    does; the option each had pending ends, bootstrapping from its state now, and is
    written as a transition (s, a, R, gamma^N, s', ended = False) into ``out_*``.
    Returns the number of transitions written."""
    m = 0
    for k in range(decide.shape[0]):
        if not decide[k]:
            continue
        if li[k, L_PENDING] == 1:
            out_s[m] = li[k, L_STATE]
            out_a[m] = li[k, L_ACTION]
            out_r[m] = lf[k, RSUM]
            out_g[m] = lf[k, GPOW]
            out_next[m] = state[k]
            out_end[m] = False
            m += 1
        li[k, L_STATE] = state[k]
        li[k, L_ACTION] = action[k]
        li[k, L_PENDING] = 1
        lf[k, RSUM] = 0.0
        lf[k, GPOW] = 1.0
    return m


@jit
def credit_options(active, reward, terminal, cut, state, li, lf, p, out_s, out_a, out_r, out_g,
                   out_next, out_end):  # fmt: skip
    """Robots ``k`` that were ``active`` receive ``reward[k]`` (:func:`accumulate`); an
    option ends with no bootstrap term where ``terminal[k]`` (the robot's goal or
    collision), or bootstrapping from ``state[k]`` where ``cut[k]`` (its trial ended for
    another reason), as :func:`credit` and :func:`close` end it. Each ended option is
    written as a transition into ``out_*``; returns their number."""
    li, lf, p = unmanaged(li), unmanaged(lf), unmanaged(p)
    m = 0
    for k in range(active.shape[0]):
        if not active[k] or li[k, L_PENDING] == 0:
            continue
        accumulate(k, reward[k], li, lf, p)
        if terminal[k] or cut[k]:
            out_s[m] = li[k, L_STATE]
            out_a[m] = li[k, L_ACTION]
            out_r[m] = lf[k, RSUM]
            out_g[m] = lf[k, GPOW]
            out_next[m] = state[k]
            out_end[m] = terminal[k]
            m += 1
            li[k, L_PENDING] = 0
    return m

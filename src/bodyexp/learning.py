"""SMDP Q-learning (Eq. 1-2), Boltzmann selection (Eq. 3), the action adjustment.

Each function works on one robot's Q-table ``q`` (states x actions) and draws its
random numbers from a generator state ``rng`` (see :mod:`bodyexp.rng`).
"""

from __future__ import annotations

import math

from .jit import jit
from .layout import RULE_ALWAYS, RULE_BOLTZMANN, RULE_GREEDY
from .rng import uniform


@jit
def boltzmann_probabilities(q, s, n, temperature, out):
    """p(a|s) of Eq. 3 for the first ``n`` actions, into ``out``; the maximum is
    subtracted before ``exp`` so that no value overflows."""
    m = q[s, 0]
    for a in range(1, n):
        if q[s, a] > m:
            m = q[s, a]
    total = 0.0
    for a in range(n):
        w = math.exp((q[s, a] - m) / temperature)
        out[a] = w
        total += w
    for a in range(n):
        out[a] /= total


@jit
def boltzmann(q, s, n, temperature, rng, w):
    """An action drawn from Eq. 3 over the first ``n`` actions of state ``s``;
    ``w`` is scratch space of length >= n."""
    m = q[s, 0]
    for a in range(1, n):
        if q[s, a] > m:
            m = q[s, a]
    total = 0.0
    for a in range(n):
        e = math.exp((q[s, a] - m) / temperature)
        w[a] = e
        total += e
    target = uniform(rng) * total
    acc = 0.0
    for a in range(n - 1):
        acc += w[a]
        if target < acc:
            return a
    return n - 1


@jit
def adjust(q, s, selfish, request, rule, temperature, rng):
    """The action adjustment function: the selfish action or the request ``request``.

    Rules: boltzmann (Eq. 3 over the two actions' Q-values), greedy (accept iff
    Q(s, request) >= Q(s, selfish)), always, never. Returns the action to execute.
    """
    if request < 0 or request == selfish:
        return selfish
    if rule == RULE_ALWAYS:
        return request
    qs = q[s, selfish]
    qr = q[s, request]
    if rule == RULE_GREEDY:
        return request if qr >= qs else selfish
    if rule == RULE_BOLTZMANN:
        m = qs if qs > qr else qr
        ws = math.exp((qs - m) / temperature)
        wr = math.exp((qr - m) / temperature)
        return request if uniform(rng) * (ws + wr) < wr else selfish
    return selfish


@jit
def smdp_update(q, s, a, rsum, gpow, s_next, n, alpha, terminal):
    """Eq. 2: Q(s,a) <- (1-alpha) Q(s,a) + alpha (R + gamma^N max_a' Q(s',a')).

    ``rsum`` is Eq. 1's discounted sum, ``gpow`` is gamma^N; on a terminal
    transition (goal, collision) the bootstrap term is 0.
    """
    target = rsum
    if not terminal:
        m = q[s_next, 0]
        for b in range(1, n):
            if q[s_next, b] > m:
                m = q[s_next, b]
        target += gpow * m
    q[s, a] = (1.0 - alpha) * q[s, a] + alpha * target

"""Whether two shares of runs differ beyond chance: Fisher's exact test of a 2 x 2 table
(runs that solve and that do not, in two groups), computed exactly from the
hypergeometric distribution."""

from __future__ import annotations

import math


def fisher_exact(a: int, n1: int, c: int, n2: int) -> float:
    """The two-sided p-value of ``a`` of ``n1`` against ``c`` of ``n2``: the probability,
    given the margins, of a table at most as likely as the one seen (a relative tolerance
    of 1e-9 counts ties of likelihood as ties)."""
    if not (0 <= a <= n1 and 0 <= c <= n2) or n1 + n2 == 0:
        raise ValueError(f"a = {a} of n1 = {n1}, c = {c} of n2 = {n2}: need 0 <= a <= n1, "
                         "0 <= c <= n2 and some runs")  # fmt: skip
    k = a + c
    total = math.comb(n1 + n2, k)

    def p(x: int) -> float:
        return math.comb(n1, x) * math.comb(n2, k - x) / total

    seen = p(a)
    lo, hi = max(0, k - n2), min(k, n1)
    return min(1.0, sum(v for x in range(lo, hi + 1) if (v := p(x)) <= seen * (1 + 1e-9)))

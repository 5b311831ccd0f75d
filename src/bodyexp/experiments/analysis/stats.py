"""The statistics of a comparison of two shares of runs, as a reviewer asks for them.

Two groups of runs (a case and the case it is compared with), each run a success or not
(it solves the scene, or it converges): the difference of the two rates with Newcombe's
hybrid score interval (his method 10, from Wilson's interval of each rate), the
probability of improvement (the chance that a run of the first group does better than one
of the second, ties counting half, as in rliable) with a bootstrap interval, the p-value
of a one-sided Fisher exact test, Holm's step-down correction of a study's p-values, and
the power of that test: exactly, by summing over every outcome of both groups, and so the
smallest difference a number of runs detects, or the runs a difference needs.

References: R. G. Newcombe (1998), Interval estimation for the difference between
independent proportions, Statistics in Medicine 17, 873-890; S. Holm (1979), A simple
sequentially rejective multiple test procedure, Scand. J. Statist. 6, 65-70; R. Agarwal
et al. (2021), Deep reinforcement learning at the edge of the statistical precipice
(rliable), NeurIPS.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from statistics import NormalDist

import numpy as np

#: The level of every interval (95%) and of every test (5%) unless one says otherwise.
LEVEL = 0.95
ALPHA = 0.05
#: Bootstrap resamples of the probability of improvement's interval.
RESAMPLES = 2000


def _z(level: float) -> float:
    return NormalDist().inv_cdf(0.5 + level / 2)


def wilson(k: int, n: int, level: float = LEVEL) -> tuple[float, float]:
    """Wilson's score interval of the rate ``k`` of ``n``."""
    _counts(k, n)
    if n == 0:
        return 0.0, 1.0
    z = _z(level)
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (0.0 if k == 0 else max(0.0, centre - half)), (
        1.0 if k == n else min(1.0, centre + half)
    )


def newcombe(k1: int, n1: int, k2: int, n2: int,
             level: float = LEVEL) -> tuple[float, float, float]:  # fmt: skip
    """The difference of rates ``k1/n1 - k2/n2`` and Newcombe's hybrid score interval of
    it (method 10): (difference, low, high)."""
    _counts(k1, n1)
    _counts(k2, n2)
    if n1 == 0 or n2 == 0:
        raise ValueError("each group needs at least one run")
    p1, p2 = k1 / n1, k2 / n2
    l1, u1 = wilson(k1, n1, level)
    l2, u2 = wilson(k2, n2, level)
    d = p1 - p2
    low = d - math.sqrt((p1 - l1) ** 2 + (u2 - p2) ** 2)
    high = d + math.sqrt((u1 - p1) ** 2 + (p2 - l2) ** 2)
    return d, max(-1.0, low), min(1.0, high)


def _counts(k: int, n: int) -> None:
    if isinstance(k, bool) or isinstance(n, bool) or not 0 <= k <= n:
        raise ValueError(f"{k} of {n}: need 0 <= k <= n")


def improvement(x: np.ndarray, y: np.ndarray) -> float:
    """The probability of improvement of runs ``x`` over runs ``y`` (scores, higher
    better): P(X > Y) + P(X = Y) / 2 over every pair (the Mann-Whitney statistic over the
    number of pairs, rliable's measure for one task)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if len(x) == 0 or len(y) == 0:
        raise ValueError("each group needs at least one run")
    greater = (x[:, None] > y[None, :]).sum()
    ties = (x[:, None] == y[None, :]).sum()
    return float((greater + 0.5 * ties) / (len(x) * len(y)))


def improvement_interval(
    x: np.ndarray, y: np.ndarray, level: float = LEVEL, resamples: int = RESAMPLES, seed: int = 0
) -> tuple[float, float, float]:
    """The probability of improvement of ``x`` over ``y`` and its percentile bootstrap
    interval (each group's runs resampled with replacement; seeded: the same numbers
    every time)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    point = improvement(x, y)
    rng = np.random.default_rng(seed)
    ix = rng.integers(0, len(x), size=(resamples, len(x)))
    iy = rng.integers(0, len(y), size=(resamples, len(y)))
    boots = [improvement(x[a], y[b]) for a, b in zip(ix, iy, strict=True)]
    lo, hi = np.percentile(boots, [50 * (1 - level), 50 * (1 + level)])
    return point, float(lo), float(hi)


def holm(pvalues: list[float | None]) -> list[float | None]:
    """Holm's step-down adjusted p-values (None stays None and does not count): the
    i-th smallest of m is min(1, max over j <= i of (m - j + 1) p_(j)); a hypothesis is
    rejected at level alpha when its adjusted p-value is at most alpha."""
    given = [(p, k) for k, p in enumerate(pvalues) if p is not None]
    m = len(given)
    out: list[float | None] = [None] * len(pvalues)
    running = 0.0
    for rank, (p, k) in enumerate(sorted(given)):
        running = max(running, min(1.0, (m - rank) * p))
        out[k] = running
    return out


@functools.lru_cache(maxsize=1 << 16)
def _log_comb(n: int, k: int) -> float:
    return math.lgamma(n + 1) - math.lgamma(k + 1) - math.lgamma(n - k + 1)


def fisher_greater(k1: int, n1: int, k2: int, n2: int) -> float:
    """The one-sided p-value of Fisher's exact test that the first group's rate is the
    greater: P(X >= k1) for X hypergeometric with the table's margins."""
    _counts(k1, n1)
    _counts(k2, n2)
    k = k1 + k2
    total = _log_comb(n1 + n2, k)
    hi = min(k, n1)
    return min(1.0, sum(math.exp(_log_comb(n1, x) + _log_comb(n2, k - x) - total)
                        for x in range(k1, hi + 1)))  # fmt: skip


def fisher_less(k1: int, n1: int, k2: int, n2: int) -> float:
    """The one-sided p-value that the first group's rate is the smaller."""
    return fisher_greater(k2, n2, k1, n1)


@functools.lru_cache(maxsize=4096)
def _critical(n1: int, n2: int, alpha: float) -> tuple[int, ...]:
    """For each total of successes k, the least k1 whose one-sided p-value is at most
    ``alpha`` (n1 + 1 where none is)."""
    out = []
    for k in range(n1 + n2 + 1):
        lo, hi = max(0, k - n2), min(k, n1)
        c = hi + 1
        for k1 in range(hi, lo - 1, -1):
            if fisher_greater(k1, n1, k - k1, n2) <= alpha:
                c = k1
            else:
                break
        out.append(c)
    return tuple(out)


def power(n1: int, n2: int, p1: float, p2: float, alpha: float = ALPHA) -> float:
    """The power of the one-sided Fisher test at level ``alpha`` that the first group's
    rate is the greater, with ``n1`` and ``n2`` runs of true rates ``p1`` and ``p2``:
    exact, summed over every outcome of both groups."""
    crit = _critical(n1, n2, alpha)
    b1 = [math.comb(n1, k) * p1**k * (1 - p1) ** (n1 - k) for k in range(n1 + 1)]
    b2 = [math.comb(n2, k) * p2**k * (1 - p2) ** (n2 - k) for k in range(n2 + 1)]
    return float(sum(b1[k1] * b2[k2] for k1 in range(n1 + 1) for k2 in range(n2 + 1)
                     if k1 >= crit[k1 + k2]))  # fmt: skip


def detectable(
    n: int, base: float, alpha: float = ALPHA, target: float = 0.8, step: float = 0.01
) -> float | None:
    """The smallest rise over a rate ``base`` (to ``base + d``) that ``n`` runs a group
    detect with the one-sided Fisher test at level ``alpha`` with power ``target``; None
    where not even a rise to 1 is detected so."""
    d = step
    while base + d <= 1.0 + 1e-12:
        if power(n, n, min(1.0, base + d), base, alpha) >= target:
            return round(d, 10)
        d += step
    return None


def runs_needed(
    effect: float, base: float, alpha: float = ALPHA, target: float = 0.8, most: int = 512
) -> int | None:
    """The fewest runs a group (both groups alike) with which the one-sided Fisher test
    at level ``alpha`` detects a rise from ``base`` to ``base + effect`` with power
    ``target``; None where ``most`` runs are not enough."""
    if not 0 < effect <= 1 - base:
        raise ValueError(f"effect = {effect}: need 0 < effect <= 1 - base ({1 - base:g})")
    lo, hi = 1, most
    if power(hi, hi, base + effect, base, alpha) < target:
        return None
    while lo < hi:  # the power grows with n, up to the test's discreteness: search upward
        mid = (lo + hi) // 2
        if power(mid, mid, base + effect, base, alpha) >= target:
            hi = mid
        else:
            lo = mid + 1
    return lo


@dataclass(frozen=True)
class Comparison:
    """A comparison of two groups of runs, each run a success or not: the counts, the
    difference with its interval, the probability of improvement with its interval, and
    the one-sided p-value in the stated direction ('greater' or 'less')."""

    k1: int
    n1: int
    k2: int
    n2: int
    direction: str
    difference: float
    low: float
    high: float
    improvement: float
    improvement_low: float
    improvement_high: float
    p: float

    @classmethod
    def of(cls, x: np.ndarray, y: np.ndarray, direction: str = "greater",
           seed: int = 0) -> Comparison:  # fmt: skip
        """The comparison of successes ``x`` (booleans, one per run) with ``y``."""
        x, y = np.asarray(x, dtype=bool), np.asarray(y, dtype=bool)
        k1, n1, k2, n2 = int(x.sum()), len(x), int(y.sum()), len(y)
        d, lo, hi = newcombe(k1, n1, k2, n2)
        poi = improvement_interval(x.astype(float), y.astype(float), seed=seed)
        if direction == "greater":
            p = fisher_greater(k1, n1, k2, n2)
        elif direction == "less":
            p = fisher_less(k1, n1, k2, n2)
        else:
            raise ValueError(f"direction = {direction!r}: 'greater' or 'less'")
        return cls(k1, n1, k2, n2, direction, d, lo, hi, *poi, p)

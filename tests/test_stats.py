"""The statistics of a comparison against values computed by hand or published: Wilson's
and Newcombe's intervals (Newcombe 1998, Table II, method 10), Holm's adjustment, the
one-sided Fisher test, the probability of improvement and the exact power."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bodyexp.experiments.analysis.stats import (
    Comparison,
    detectable,
    fisher_greater,
    fisher_less,
    holm,
    improvement,
    improvement_interval,
    newcombe,
    power,
    runs_needed,
    wilson,
)


@pytest.mark.parametrize(("counts", "want"), [
    # Newcombe (1998), Statistics in Medicine 17, Table II: examples (a)-(h), method 10
    ((56, 70, 48, 80), (0.2000, 0.0524, 0.3339)),
    ((9, 10, 3, 10), (0.6000, 0.1705, 0.8090)),
    ((6, 7, 2, 7), (0.5714, 0.0582, 0.8062)),
    ((5, 56, 0, 29), (0.0893, -0.0381, 0.1926)),
    ((0, 10, 0, 20), (0.0, -0.1611, 0.2775)),
    ((0, 10, 0, 10), (0.0, -0.2775, 0.2775)),
    ((10, 10, 0, 20), (1.0, 0.6791, 1.0)),
    ((10, 10, 0, 10), (1.0, 0.6075, 1.0)),
])  # fmt: skip
def test_newcombe_s_interval_is_his_method_10(counts, want):
    assert newcombe(*counts) == pytest.approx(want, abs=5e-5)


def test_wilson_s_interval_by_hand():
    # 0 of 10: (0, z^2 / (n + z^2)) = (0, 0.2775); 5 of 10 symmetric about 0.5
    z = 1.959963984540054
    assert wilson(0, 10) == (0.0, pytest.approx(z * z / (10 + z * z)))
    lo, hi = wilson(5, 10)
    assert lo == pytest.approx(1 - hi) and lo == pytest.approx(0.2366, abs=5e-5)
    with pytest.raises(ValueError):
        wilson(11, 10)


def test_holm_by_hand():
    # sorted 0.005, 0.01, 0.03, 0.04 times 4, 3, 2, 1 -> 0.02, 0.03, 0.06, 0.04 -> running max
    assert holm([0.01, 0.04, 0.03, 0.005, None]) == pytest.approx([0.03, 0.06, 0.06, 0.02, None])
    assert holm([0.5, 0.9]) == [1.0, 1.0] and holm([]) == []


def test_one_sided_fisher_by_hand():
    # 3 of 4 against 1 of 4: P(X >= 3) = (C(4,3) C(4,1) + C(4,4) C(4,0)) / C(8,4) = 17/70
    assert fisher_greater(3, 4, 1, 4) == pytest.approx(17 / 70)
    assert fisher_less(1, 4, 3, 4) == pytest.approx(17 / 70)
    assert fisher_greater(1, 4, 3, 4) == pytest.approx(1 - 1 / 70)  # P(X >= 1)
    assert fisher_greater(0, 5, 0, 5) == 1.0


def test_probability_of_improvement_by_hand():
    # pairs (x, y): 1 > 0 twice, 1 = 1 twice, 0 = 0 once, 0 < 1 once of 2 x 3 = 6 pairs
    x, y = np.array([1.0, 0.0]), np.array([0.0, 1.0, 1.0])
    assert improvement(x, y) == pytest.approx((1 + 0.5 * 2 + 0.5 * 1) / 6)
    assert improvement(np.ones(4), np.zeros(4)) == 1.0
    p, lo, hi = improvement_interval(
        np.r_[np.ones(30), np.zeros(10)], np.r_[np.ones(10), np.zeros(30)]
    )
    assert lo < p < hi and p == pytest.approx(0.5 + 0.5 * (0.75 - 0.25))
    assert improvement_interval(x, y) == improvement_interval(x, y)  # seeded


def test_exact_power_by_hand_and_against_a_simulation():
    # 2 runs each, rates 1 and 0: the only table has one-sided p = 1/6
    assert power(2, 2, 1.0, 0.0, alpha=0.05) == 0.0
    assert power(2, 2, 1.0, 0.0, alpha=0.2) == pytest.approx(1.0)
    rng = np.random.default_rng(0)
    n, p1, p2 = 20, 0.7, 0.3
    sims = [fisher_greater(int(rng.binomial(n, p1)), n, int(rng.binomial(n, p2)), n) <= 0.05
            for _ in range(4000)]  # fmt: skip
    assert power(n, n, p1, p2) == pytest.approx(np.mean(sims), abs=0.025)


def test_the_smallest_detectable_effect_and_the_runs_an_effect_needs_agree():
    d = detectable(64, 0.25)
    assert 0 < d < 0.75
    assert power(64, 64, 0.25 + d, 0.25) >= 0.8 > power(64, 64, 0.25 + d - 0.01, 0.25)
    n = runs_needed(0.3, 0.25)
    assert power(n, n, 0.55, 0.25) >= 0.8 > power(n - 1, n - 1, 0.55, 0.25)
    assert runs_needed(0.01, 0.25, most=16) is None


def test_a_comparison_gathers_them():
    x = np.r_[np.ones(37, bool), np.zeros(27, bool)]
    y = np.r_[np.ones(8, bool), np.zeros(56, bool)]
    c = Comparison.of(x, y)
    assert (c.k1, c.n1, c.k2, c.n2) == (37, 64, 8, 64)
    assert (c.difference, c.low, c.high) == newcombe(37, 64, 8, 64)
    assert c.p == fisher_greater(37, 64, 8, 64) and c.p < 1e-6
    assert c.improvement_low < c.improvement < c.improvement_high
    assert math.isclose(Comparison.of(y, x, "less").p, c.p)

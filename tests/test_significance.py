"""Fisher's exact test of two shares of runs."""

import pytest


@pytest.mark.parametrize(("a", "n1", "c", "n2", "want"), [
    # two-sided p-values of Fisher's exact test, computed by hand from the hypergeometric
    # probabilities of every table with the same margins
    (3, 3, 0, 3, 0.1), (5, 5, 0, 5, 2 / 252), (2, 4, 2, 4, 1.0), (0, 5, 0, 5, 1.0),
    (1, 4, 3, 4, 34 / 70),
])  # fmt: skip
def test_fishers_exact_test_on_hand_made_tables(a, n1, c, n2, want):
    from bodyexp.experiments.analysis.significance import fisher_exact

    assert fisher_exact(a, n1, c, n2) == pytest.approx(want, rel=1e-12)
    assert fisher_exact(c, n2, a, n1) == pytest.approx(want, rel=1e-12)  # symmetric
    with pytest.raises(ValueError, match="need 0 <= a <= n1"):
        fisher_exact(n1 + 1, n1, c, n2)

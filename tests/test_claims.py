"""The paper's claims on hand-made points: ties count for no case (whatever the order of
the cases), a case missing or failing everywhere."""

import pytest

from bodyexp.experiments.analysis.claims import (
    HOLDS,
    NOT,
    claim_a_fewest_steps,
    claim_c_fastest_when_wide,
)
from bodyexp.experiments.analysis.points import Point


def _pt(case, width, trials=None, steps=None, drawn=True):
    conv = 4 if drawn else 0
    return Point(case, case, float(width), 4, conv, trials, steps, None, None, drawn)


@pytest.mark.parametrize("order", ["ABC", "CBA", "BCA"])
def test_a_tie_in_steps_counts_for_no_case_in_any_order(order):
    by = {"A": 60.0, "B": 60.0, "C": 70.0}
    pts = [_pt(c, w, 1000.0, by[c]) for w in (2000, 3000) for c in order]
    claim = claim_a_fewest_steps(pts)
    assert claim.verdict == NOT and "at 0 of 2 widths" in claim.evidence
    assert "a tie" in claim.evidence
    pts = [_pt(c, w, 1000.0, by[c] - (c == "A")) for w in (2000, 3000) for c in order]
    assert claim_a_fewest_steps(pts).verdict == HOLDS  # A alone fewest: it counts


@pytest.mark.parametrize("order", ["ABC", "CAB"])
def test_a_tie_in_trials_counts_for_no_case(order):
    trials = {"A": 500.0, "B": 900.0, "C": 500.0}
    pts = [_pt(c, w, trials[c], 60.0) for w in (800, 3000) for c in order]
    claim = claim_c_fastest_when_wide(pts)
    assert claim.verdict == NOT and "none (a tie)" in claim.evidence


def test_a_case_missing_or_failing_everywhere():
    only_a = [_pt("A", w, 1000.0, 60.0) for w in (2000, 3000)]
    assert claim_a_fewest_steps(only_a).verdict == NOT  # no other case to compare with
    failing = [_pt(c, w, drawn=False) for w in (2000, 3000) for c in "ABC"]
    assert claim_c_fastest_when_wide(failing).verdict == NOT
    assert claim_a_fewest_steps(failing).verdict == NOT

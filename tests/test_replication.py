"""The paper's statements as replication probabilities of a 4-run experiment."""

import math

import numpy as np
import pytest

from bodyexp.experiments.analysis.replication import (
    STATEMENTS,
    PointRuns,
    experiment,
    point_probability,
    replication,
)


def pr(case, width, converged, runs=16, trials=500.0, steps=60.0):
    conv = np.array([k < converged for k in range(runs)])
    return PointRuns(case, float(width), conv, np.where(conv, trials, np.nan),
                     np.where(conv, steps, np.nan))  # fmt: skip


@pytest.mark.parametrize(("runs", "converged", "need"),
                         [(16, 9, 3), (16, 9, 4), (16, 3, 3), (16, 16, 4), (20, 11, 3),
                          (16, 2, 3), (8, 6, 3)])  # fmt: skip
def test_one_point_is_the_hypergeometric_tail(runs, converged, need):
    exact = sum(math.comb(converged, x) * math.comb(runs - converged, 4 - x)
                for x in range(need, 5)) / math.comb(runs, 4)  # fmt: skip
    assert point_probability(runs, converged, need) == pytest.approx(exact, abs=1e-15)
    # and the experiments draw it so: a statement about this point alone
    rng = np.random.default_rng(1)
    point = pr("C", 800, converged, runs)
    hits = sum(experiment([point], rng, need)[0].drawn for _ in range(20_000))
    se = math.sqrt(exact * (1 - exact) / 20_000)
    assert abs(hits / 20_000 - exact) <= 4 * se + 1e-9


def test_a_statement_of_one_point_equals_its_hypergeometric_value():
    # claim3: C not drawn at 800 (Sim. 1); nothing else matters to it
    sim1 = [pr("A", 800, 16), pr("B", 800, 0), pr("C", 800, 7), pr("A", 900, 16),
            pr("B", 900, 0), pr("C", 900, 16)]  # fmt: skip
    got = replication(sim1, None, need=3, experiments=4000, seed=3)
    want = 1 - point_probability(16, 7, 3)
    assert abs(got["claim3"] - want) <= 4 * math.sqrt(want * (1 - want) / 4000)
    # claim2 from two independent points: B at 800 and at 900 both not drawn
    assert got["claim2"] == 1.0
    assert got["claim4-sim2"] is None and got["drawn-sim2"] is None


def test_the_papers_own_pattern_replicates_and_its_opposite_does_not():
    sim1, sim2 = [], []
    for w in (800, 900, 1500, 3000):
        sim1 += [
            pr("A", w, 16, trials=300, steps=50),
            pr("B", w, 0 if w < 1000 else 16, steps=60),
            pr("C", w, 0 if w == 800 else 16, trials=200 if w >= 2000 else 500, steps=55),
        ]
    for w in (600, 1400, 3000):
        sim2 += [
            pr("A", w, 16, trials=300, steps=50),
            pr("B", w, 16, steps=60),
            pr("C", w, 16, trials=200 if w >= 2000 else 500, steps=55),
        ]
    got = replication(sim1, sim2, experiments=300)
    assert {k: got[k] for k in STATEMENTS if k != "claim4-sim2"} == dict.fromkeys(
        [k for k in STATEMENTS if k != "claim4-sim2"], 1.0
    )
    assert got["claim4-sim2"] == 0.0  # every case drawn everywhere: A is never alone
    assert got["score"] == pytest.approx(7 / 8)
    flipped = [pr(p.case, p.width, 0 if p.case == "A" else 16) for p in sim1]
    bad = replication(flipped, None, experiments=300)
    assert bad["claim4-sim1"] == 0.0 and bad["claim2"] == 0.0 and bad["drawn-sim1"] == 0.0


def test_the_drawing_rule_is_a_setting():
    sim1 = [pr("A", 800, 13), pr("B", 800, 1), pr("C", 800, 5), pr("B", 900, 7), pr("A", 900, 16),
            pr("C", 900, 16)]  # fmt: skip
    three = replication(sim1, None, need=3, experiments=3000, seed=0)
    four = replication(sim1, None, need=4, experiments=3000, seed=0)
    assert four["claim2"] > three["claim2"]  # all 4 is harder to reach: B fails more often
    assert four["drawn-sim1"] < three["drawn-sim1"]


def test_the_same_seed_gives_the_same_numbers_and_too_few_runs_are_refused():
    sim1 = [pr("A", 800, 9), pr("B", 800, 3), pr("C", 800, 5)]
    assert replication(sim1, None, seed=5, experiments=200) == replication(
        sim1, None, seed=5, experiments=200
    )
    with pytest.raises(ValueError, match="has 3 runs"):
        replication([pr("A", 800, 2, runs=3)], None)

"""The paper's statements as it words them: satisfiable at once by the points its figures
and captions describe, each able to fail, ties counting for no case."""

import pytest

from bodyexp.experiments.analysis.points import Point
from bodyexp.experiments.analysis.replication import STRICT, replication
from bodyexp.experiments.analysis.statements import WORDED, relative_oscillation

SIM1_WIDTHS = (800, 900, 1000, 1500, 2000, 2500, 3000)
SIM2_WIDTHS = (600, 1000, 1400, 2000, 2600, 3000)


def pt(case, width, drawn=True, trials=500.0, steps=60.0, runs=4):
    k = runs if drawn else 0
    t, s = (trials, steps) if drawn else (None, None)
    return Point(case, case, float(width), runs, k, t, s, None, None, drawn)


def papers_points():
    """Sim. 1 and Sim. 2 as the paper's captions and text describe them."""
    sim1, sim2 = [], []
    for k, w in enumerate(SIM1_WIDTHS):
        wide = w >= 2000
        sim1 += [pt("A", w, trials=400, steps=50),
                 pt("B", w, drawn=w >= 1000, trials=(700 if k % 2 else 1300), steps=62),
                 pt("C", w, drawn=w >= 900, trials=200 if wide else 600, steps=56)]  # fmt: skip
    for k, w in enumerate(SIM2_WIDTHS):
        wide = w >= 2000
        sim2 += [pt("A", w, trials=400, steps=50),
                 pt("B", w, trials=(700 if k % 2 else 1300), steps=62),
                 pt("C", w, trials=200 if wide else 600, steps=56)]  # fmt: skip
    return sim1, sim2


def test_the_points_the_paper_describes_satisfy_every_worded_statement_at_once():
    sim1, sim2 = papers_points()
    got = {name: s(sim1, sim2) for name, s in WORDED.items()}
    assert got == dict.fromkeys(WORDED, True)


def test_the_strict_set_cannot_hold_at_once_where_the_crossroad_is_given():
    sim1, sim2 = papers_points()
    strict = {name: fn(sim1, sim2) for name, fn in STRICT.items()}
    assert strict["drawn-sim2"] and not strict["claim4-sim2"]  # every point drawn: A never alone


@pytest.mark.parametrize(
    ("name", "change"),
    [
        ("b-fails-narrow", lambda p: p.case == "B" and p.width == 900),
        ("c-fails-800", lambda p: p.case == "C" and p.width == 800),
        ("a-where-others-fail", lambda p: p.case == "C" and p.width == 800),
        ("a-better-than-b", lambda p: p.case == "B" and p.width in (800, 900)),
    ],
)
def test_each_caption_statement_fails_when_its_point_is_drawn(name, change):
    sim1, sim2 = papers_points()
    sim1 = [pt(p.case, p.width, trials=450, steps=70) if change(p) else p for p in sim1]
    assert WORDED[name](sim1, sim2) is False


def test_a_not_drawn_where_b_is_breaks_a_better_than_b():
    sim1, sim2 = papers_points()
    sim1 = [pt("A", 1500, drawn=False) if (p.case, p.width) == ("A", 1500) else p for p in sim1]
    assert WORDED["a-better-than-b"](sim1, sim2) is False
    assert WORDED["a-where-others-fail"](sim1, sim2) is True  # still alone at 800


def test_a_case_not_drawn_where_the_captions_do_not_say_so_breaks_the_drawn_statement():
    sim1, sim2 = papers_points()
    sim2 = [pt("C", 1400, drawn=False) if (p.case, p.width) == ("C", 1400) else p for p in sim2]
    assert WORDED["drawn-sim2"](sim1, sim2) is False
    assert WORDED["drawn-sim1"](sim1, sim2) is True


def test_b_superior_somewhere_and_ties():
    sim1, sim2 = papers_points()
    # B alone fewest steps at one crossroad width: superiority shown
    best = [pt("B", 1400, steps=40, trials=p.trials) if (p.case, p.width) == ("B", 1400) else p
            for p in sim2]  # fmt: skip
    assert WORDED["b-not-superior"](sim1, best) is False
    # B ties A for fewest steps there: a tie counts for no case
    tie = [pt("B", 1400, steps=50, trials=p.trials) if (p.case, p.width) == ("B", 1400) else p
           for p in sim2]  # fmt: skip
    assert WORDED["b-not-superior"](sim1, tie) is True
    assert WORDED["a-fewest-steps"](sim1, tie) is True  # 5 of 6 widths: 0.83 >= 0.75


def test_b_oscillation_is_relative_to_each_cases_mean():
    sim1, sim2 = papers_points()
    assert relative_oscillation(sim1, "B") > relative_oscillation(sim1, "C")
    # A swinging as much as B relative to its mean: B's oscillation is not the larger
    swing = []
    for k, w in enumerate(SIM2_WIDTHS):
        for p in sim2:
            if p.width == w:
                swing.append(pt("A", w, trials=(280 if k % 2 else 520), steps=50)
                             if p.case == "A" else p)  # fmt: skip
    assert relative_oscillation(swing, "A") == pytest.approx(relative_oscillation(swing, "B"))
    assert WORDED["b-oscillates"](sim1, swing) is False
    # with fewer than 3 drawn widths B shows no oscillation
    assert relative_oscillation([pt("B", 800), pt("B", 900)], "B") is None


def test_a_statement_of_a_simulation_not_given_is_none_and_not_scored():
    sim1, _ = papers_points()
    assert WORDED["drawn-sim2"](sim1, None) is None
    assert WORDED["c-fastest-wide"](sim1, None) is True  # "each simulation" given


def test_the_worded_set_scores_the_paper_pattern_one():
    import numpy as np

    from bodyexp.experiments.analysis.replication import PointRuns

    def runs(p):
        conv = np.array([p.drawn] * 16)
        return PointRuns(p.case, p.width, conv, np.where(conv, p.trials or 0, np.nan),
                         np.where(conv, p.steps or 0, np.nan))  # fmt: skip

    sim1, sim2 = papers_points()
    got = replication([runs(p) for p in sim1], [runs(p) for p in sim2], experiments=50,
                      statements=WORDED)  # fmt: skip
    assert got["all"] == 1.0 and got["score"] == 1.0
    strict = replication([runs(p) for p in sim1], [runs(p) for p in sim2], experiments=50)
    assert strict["all"] == 0.0
    only1 = replication([runs(p) for p in sim1], None, experiments=50, statements=WORDED)
    assert only1["drawn-sim2"] is None and only1["score"] == 1.0

"""The paper's statements as it words them (Sec. 5.2 and the captions of Figs. 7 and 8),
each a function of one experiment's points of both simulations.

A statement is True, False, or None where the simulation it speaks of is not given.
The set is satisfiable at once: the points the paper's captions and text describe (A
drawn everywhere, B not at 800 and 900 mm, C not at 800 mm in the straightway, every
point drawn in the crossroad, C fastest where the road is wide, B oscillating, A with
the fewest steps) satisfy every statement (a test checks it). Where a sentence is open,
the reading chosen is said with it. Ties count for no case: whole-number measures tie
often, and the order of the cases must not decide.

The older, stricter set (:data:`bodyexp.experiments.analysis.replication.STRICT`) adds to the
claim "A converges where the others do not" the clause "and at no width is B or C drawn
where A is not", and asks it of the crossroad too, where the paper draws every point:
that set cannot hold all at once.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ...model.schemes.registry import PAPER_CASES
from .claims import HOLDS, claim_a_fewest_steps, claim_c_fails_800, claim_c_fastest_when_wide
from .points import Point

SIM1, SIM2, BOTH = ("sim1",), ("sim2",), ("sim1", "sim2")
#: The straightway widths Figs. 7 and 8's captions name as failing, per case.
CAPTION_FAILS = {"B": (800.0, 900.0), "C": (800.0,)}


@dataclass(frozen=True)
class Statement:
    """One statement: its name, what is tested, the paper's sentence, the simulations it
    speaks of (a statement of both is tested on those given) and its test on (Sim. 1
    points, Sim. 2 points) of one experiment."""

    name: str
    tested: str
    quote: str
    sims: tuple[str, ...]
    test: Callable[[list[Point] | None, list[Point] | None], bool]

    def __call__(self, sim1: list[Point] | None, sim2: list[Point] | None) -> bool | None:
        given = {"sim1": sim1, "sim2": sim2}
        if not any(given[s] for s in self.sims):
            return None
        return bool(self.test(sim1, sim2))


def _drawn(points: list[Point], case: str) -> dict[float, Point]:
    return {p.width: p for p in points if p.case == case and p.drawn}


def _single_best(points: list[Point], width: float, attr: str) -> str | None:
    """The case with the least ``attr`` among the drawn points at ``width``; None where
    fewer than two are drawn or the least is shared."""
    here = [p for p in points if p.width == width and p.drawn and getattr(p, attr) is not None]
    if len(here) < 2:
        return None
    best = min(getattr(p, attr) for p in here)
    winners = [p.case for p in here if getattr(p, attr) == best]
    return winners[0] if len(winners) == 1 else None


def relative_oscillation(points: list[Point], case: str, attr: str = "trials") -> float | None:
    """The mean absolute change of ``attr`` between neighbouring drawn widths of ``case``,
    over its mean (None with fewer than 3 drawn widths)."""
    d = _drawn(points, case)
    values = np.array([getattr(d[w], attr) for w in sorted(d)], dtype=float)
    if len(values) < 3 or not np.isfinite(values).all() or values.mean() <= 0:
        return None
    return float(np.mean(np.abs(np.diff(values))) / values.mean())


def _each(fn: Callable[[list[Point]], bool]) -> Callable:
    def test(sim1, sim2):
        return all(fn(pts) for pts in (sim1, sim2) if pts)

    return test


def _b_oscillates(points: list[Point]) -> bool:
    b = relative_oscillation(points, "B")
    others = [relative_oscillation(points, c) for c in ("A", "C")]
    others = [v for v in others if v is not None]
    return b is not None and bool(others) and all(b > v for v in others)


def _b_never_superior(points: list[Point]) -> bool:
    widths = {p.width for p in points}
    return not any(_single_best(points, w, attr) == "B" for w in widths
                   for attr in ("trials", "steps"))  # fmt: skip


def _a_where_others_fail(sim1, _sim2) -> bool:
    a, b, c = (set(_drawn(sim1, k)) for k in ("A", "B", "C"))
    return bool(a - b - c)


def _a_better_than_b(sim1, _sim2) -> bool:
    a, b = set(_drawn(sim1, "A")), set(_drawn(sim1, "B"))
    return b <= a and len(a) > len(b)


def _fails(case: str, width: float) -> Callable:
    def test(sim1, _sim2):
        return not any(p.case == case and p.width == width and p.drawn for p in sim1)

    return test


def _b_fails_narrow(sim1, sim2) -> bool:
    return all(_fails("B", w)(sim1, sim2) for w in CAPTION_FAILS["B"])


def _drawn_sim1(sim1, _sim2) -> bool:
    return all(p.drawn for p in sim1 if p.case in PAPER_CASES
               and p.width not in CAPTION_FAILS.get(p.case, ()))  # fmt: skip


def drawn_sim2(_sim1, sim2) -> bool | None:
    """Sim. 2: every point of the paper's cases drawn (None without Sim. 2)."""
    return None if not sim2 else all(p.drawn for p in sim2 if p.case in PAPER_CASES)


def _claim(fn) -> Callable[[list[Point]], bool]:
    return lambda pts: fn(pts).verdict == HOLDS


WORDED: dict[str, Statement] = {s.name: s for s in (
    Statement("c-fastest-wide", "in each simulation, at the wide widths (at least 2/3 of the "
              "widest) where C and another case are drawn, C has the fewest trials at 75% or "
              "more of them", "When the width x was large enough [...] Case C achieved "
              "convergence faster than other cases.", BOTH,
              _each(_claim(claim_c_fastest_when_wide))),
    Statement("b-fails-narrow", "Sim. 1: B is not drawn at 800 nor at 900 mm",
              "Case B did not converge when x = 800, 900 (Figs. 7, 8)", SIM1, _b_fails_narrow),
    Statement("c-fails-800", "Sim. 1: C is not drawn at 800 mm",
              "Case C did not converge when x = 800 (Figs. 7, 8)", SIM1,
              lambda s1, s2: _claim(claim_c_fails_800)(s1)),
    Statement("a-where-others-fail", "Sim. 1: at some width A is drawn and neither B nor C is",
              "our approach solved the problem cooperatively even when the other approaches "
              "could not solve it", SIM1, _a_where_others_fail),
    Statement("a-better-than-b", "Sim. 1: A is drawn at every width where B is, and at more "
              "widths", "our proposed system worked better than usual usage of the "
              "communication such as information transmission", SIM1, _a_better_than_b),
    Statement("b-oscillates", "in each simulation, B's trials to convergence change between "
              "neighbouring drawn widths by more, relative to their mean, than A's and C's (the "
              "two graphs of Fig. 7)", "The result of Case B shows large oscillation in both "
              "graphs.", BOTH, _each(_b_oscillates)),
    Statement("b-not-superior", "at no width of either simulation does B alone have the fewest "
              "trials or the fewest steps of the drawn cases", "Communication as signal "
              "transmission does not show its superiority in any case of our experiments.",
              BOTH, _each(_b_never_superior)),
    Statement("a-fewest-steps", "in each simulation, at the widths where A and another case "
              "are drawn, A has the fewest steps at 75% or more of them", "Case A tends to "
              "generate better solutions than other methods", BOTH,
              _each(_claim(claim_a_fewest_steps))),
    Statement("drawn-sim1", "Sim. 1: every point the captions do not name as failing is drawn",
              "(Figs. 7, 8: the points drawn)", SIM1, _drawn_sim1),
    Statement("drawn-sim2", "Sim. 2: every point is drawn", "(Figs. 7, 8: the captions name "
              "no failure in the crossroad)", SIM2, drawn_sim2),
)}  # fmt: skip

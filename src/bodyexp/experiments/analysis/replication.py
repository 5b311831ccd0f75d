"""The paper's statements as replication probabilities of its own 4-run experiment.

The paper ran 4 runs per point and drew a point where "more than 3 out of 4" converged;
its figures are one 4-run sample. From N >= 16 stored runs per point, this module gives
the probability that a 4-run experiment (4 runs drawn without replacement at every point,
independently) shows each of the paper's statements (docs/readings.md states them, and
the score, before the numbers). The drawing rule (``need`` converged runs of 4) is a
setting of the test.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..spec import SweepSpec
from ..storage.store import Store
from .claims import (
    HOLDS,
    claim_a_fewest_steps,
    claim_a_where_others_fail,
    claim_b_fails_narrow,
    claim_c_fails_800,
    claim_c_fastest_when_wide,
)
from .points import Point, solution_steps
from .statements import drawn_sim2

#: Runs of one experiment per point (the paper's), and experiments drawn per estimate.
DRAW = 4
EXPERIMENTS = 2000


@dataclass(frozen=True)
class PointRuns:
    """The stored runs of one point: whether each converged, its trials to convergence
    and its steps (NaN where it did not converge)."""

    case: str
    width: float
    converged: np.ndarray
    trials: np.ndarray
    steps: np.ndarray

    @property
    def runs(self) -> int:
        return len(self.converged)

    @functools.cached_property
    def lists(self) -> tuple[list[bool], list[float], list[float]]:
        """The three arrays as Python lists (a 4-run experiment reads a few of each)."""
        return self.converged.tolist(), self.trials.tolist(), self.steps.tolist()


def point_probability(runs: int, converged: int, need: int = 3, draw: int = DRAW) -> float:
    """P(at least ``need`` of ``draw`` runs drawn without replacement from ``runs``, of
    which ``converged`` converged, converged): the hypergeometric tail, exactly."""
    if not 0 <= converged <= runs or not 1 <= draw <= runs:
        raise ValueError(f"runs = {runs}, converged = {converged}, draw = {draw}: need "
                         "0 <= converged <= runs and 1 <= draw <= runs")  # fmt: skip
    total = math.comb(runs, draw)
    hits = sum(math.comb(converged, x) * math.comb(runs - converged, draw - x)
               for x in range(need, draw + 1))  # fmt: skip
    return hits / total


def point_runs(store: Store, spec: SweepSpec) -> list[PointRuns]:
    """The runs the store holds for every point of ``spec`` (steps as the point's
    ``run.steps_measure`` reads them)."""
    out = []
    for settings in spec.points():
        keys = {(settings.hash, spec.seed + r) for r in range(spec.runs)}
        runs = sorted(store.runs(keys, against_records=True), key=lambda r: r["seed"])
        conv = np.array([bool(r["converged"]) for r in runs])
        trials = np.array([r["trials_to_convergence"] if r["converged"] else np.nan
                           for r in runs], dtype=float)  # fmt: skip
        measure = settings.run.steps_measure
        steps = np.array([solution_steps(store, r, measure) if r["converged"] else np.nan
                          for r in runs], dtype=float)  # fmt: skip
        out.append(PointRuns(settings.case.name, settings.world.width, conv, trials, steps))
    return out


def experiment(points: list[PointRuns], rng: np.random.Generator, need: int = 3,
               draw: int = DRAW) -> list[Point]:  # fmt: skip
    """One experiment of ``draw`` runs per point: the points as the paper would draw them."""
    out = []
    for p in points:
        conv, trials, steps = p.lists
        pick = [i for i in rng.choice(p.runs, size=draw, replace=False).tolist() if conv[i]]
        k = len(pick)
        out.append(Point(p.case, p.case, p.width, draw, k, _mean(trials, pick),
                         _mean(steps, pick), None, None, k >= need))  # fmt: skip
    return out


def _mean(values: list[float], pick: list[int]) -> float | None:
    """The mean of ``values`` at ``pick`` (None if empty), summed in order as NumPy's mean
    of fewer than 8 numbers is: the same float."""
    if not pick:
        return None
    total = 0.0
    for i in pick:
        total += values[i]
    return total / len(pick)


def _holds(fn, pts: list[Point] | None) -> bool | None:
    return None if not pts else fn(pts).verdict == HOLDS


def _every_sim(fn) -> Callable:
    def check(sim1, sim2):
        got = [_holds(fn, pts) for pts in (sim1, sim2) if pts]
        return None if not got else all(got)

    return check


def _drawn_sim1(sim1, _sim2) -> bool | None:
    """A at every width, B from 1000 mm, C from 900 mm (the points no caption names)."""
    if not sim1:
        return None
    first = {"A": 0.0, "B": 1000.0, "C": 900.0}
    return all(p.drawn for p in sim1 if p.case in first and p.width >= first[p.case])


#: The statements of docs/readings.md, each of (Sim. 1 points, Sim. 2 points): True,
#: False, or None when its simulation is not there. The strict set, whose numbers the
#: readings and search studies give: claim 4 adds "and at no width is B or C drawn where A
#: is not" and is asked of the crossroad too, where drawn-sim2 asks every point drawn, so
#: "all" is 0 by construction wherever the crossroad is given. The set as the paper words
#: it: :data:`bodyexp.experiments.analysis.statements.WORDED`.
STATEMENTS: dict[str, Callable] = {
    "claim1": _every_sim(claim_c_fastest_when_wide),
    "claim2": lambda s1, s2: _holds(claim_b_fails_narrow, s1),
    "claim3": lambda s1, s2: _holds(claim_c_fails_800, s1),
    "claim4-sim1": lambda s1, s2: _holds(claim_a_where_others_fail, s1),
    "claim4-sim2": lambda s1, s2: _holds(claim_a_where_others_fail, s2),
    "claim5": _every_sim(claim_a_fewest_steps),
    "drawn-sim1": _drawn_sim1,
    "drawn-sim2": drawn_sim2,
}
STRICT = STATEMENTS


def replication(sim1: list[PointRuns] | None, sim2: list[PointRuns] | None, need: int = 3,
                experiments: int = EXPERIMENTS, seed: int = 0,
                statements: dict[str, Callable] = STATEMENTS,
                ) -> dict[str, float | None]:  # fmt: skip
    """The replication probability of every statement (None where its simulation is not
    given), of all of them at once ("all"), and the score (their mean, "score"), for the
    strict set (the default) or ``statements=WORDED``."""
    for pts in (sim1, sim2):
        for p in pts or []:
            if p.runs < DRAW:
                raise ValueError(
                    f"case {p.case} at {p.width:g} mm has {p.runs} runs: a 4-run "
                    "experiment needs at least 4 (16 or more for a useful estimate)"
                )
    rng = np.random.default_rng(seed)
    counts = dict.fromkeys(statements, 0)
    together = 0
    for _ in range(experiments):
        e1 = experiment(sim1, rng, need) if sim1 else None
        e2 = experiment(sim2, rng, need) if sim2 else None
        seen = {name: fn(e1, e2) for name, fn in statements.items()}
        for name, ok in seen.items():
            counts[name] += bool(ok)
        together += all(v for v in seen.values() if v is not None)
    probs: dict[str, float | None] = {
        name: counts[name] / experiments if _present(name, fn, sim1, sim2) else None
        for name, fn in statements.items()
    }
    given = [v for v in probs.values() if v is not None]
    probs["all"] = together / experiments
    probs["score"] = float(np.mean(given)) if given else None
    return probs


def _present(name: str, fn, sim1, sim2) -> bool:
    """Whether the simulation(s) a statement speaks of are given."""
    sims = getattr(fn, "sims", None)  # a worded Statement says which
    if sims is not None:
        return any({"sim1": sim1, "sim2": sim2}[s] for s in sims)
    if name in ("claim2", "claim3", "claim4-sim1", "drawn-sim1"):
        return bool(sim1)
    if name in ("claim4-sim2", "drawn-sim2"):
        return bool(sim2)
    return bool(sim1) or bool(sim2)

"""The paper's statements judged on every held-out run at once: replication probabilities
pooled over all the runs of each point, a bootstrap interval over runs, the spread between
seed sets, and a verdict word from the interval by a rule fixed before the numbers.

The rule (:func:`verdict_word`): a statement **replicates** when the lower end of its 95%
interval is at least 0.5 (the paper's own 4-run experiment shows it more often than not,
beyond sampling doubt), **does not replicate** when the upper end is below 0.5, and is
**undecided** otherwise.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from statistics import NormalDist

import numpy as np

from .replication import EXPERIMENTS, PointRuns, replication

#: The verdict words, and the probability they are judged against.
REPLICATES, NOT_REPLICATED, UNDECIDED = "replicates", "does not replicate", "undecided"
THRESHOLD = 0.5
#: Bootstrap resamples of the runs, and 4-run experiments drawn per resample.
RESAMPLES = 100
RESAMPLE_EXPERIMENTS = 200


@dataclass(frozen=True)
class Pooled:
    """One statement on all the runs: its probability, 95% interval, the lowest and highest
    probability of a seed set, and its verdict word."""

    p: float
    lo: float
    hi: float
    set_min: float | None
    set_max: float | None
    verdict: str
    #: Bootstrap resamples, and the standard error of the probability among them.
    resamples: int = 0
    se: float = 0.0

    def p_value(self, claim: str) -> float:
        """The one-sided p-value of the claim ``replicates`` (the probability is above the
        threshold) or ``does not replicate`` (below it): the normal tail of the distance
        to the threshold in bootstrap standard errors (the bootstrap's standard error,
        Efron and Tibshirani 1993, ch. 6); where every resample gave one value, 0 on the
        claimed side and 1 otherwise."""
        if claim not in (REPLICATES, NOT_REPLICATED):
            raise ValueError(f"claim = {claim!r}: {REPLICATES!r} or {NOT_REPLICATED!r}")
        gap = self.p - THRESHOLD if claim == REPLICATES else THRESHOLD - self.p
        if self.se <= 0:
            return 0.0 if gap > 0 else 1.0
        return NormalDist().cdf(-gap / self.se)


def verdict_word(lo: float, hi: float, threshold: float = THRESHOLD) -> str:
    """The verdict of a statement from its interval (the module's rule)."""
    if lo >= threshold:
        return REPLICATES
    if hi < threshold:
        return NOT_REPLICATED
    return UNDECIDED


def _resampled(points: list[PointRuns] | None, rng: np.random.Generator) -> list[PointRuns] | None:
    """Each point's runs drawn again with replacement (as many as it has)."""
    if not points:
        return None
    out = []
    for p in points:
        pick = rng.integers(0, p.runs, size=p.runs)
        out.append(PointRuns(p.case, p.width, p.converged[pick], p.trials[pick], p.steps[pick]))
    return out


def _subset(points: list[PointRuns] | None, part: slice) -> list[PointRuns] | None:
    if not points:
        return None
    return [PointRuns(p.case, p.width, p.converged[part], p.trials[part], p.steps[part])
            for p in points]  # fmt: skip


def pooled(sim1: list[PointRuns] | None, sim2: list[PointRuns] | None,
           statements: dict[str, Callable], *, need: int = 3, sets: int = 1, seed: int = 0,
           resamples: int = RESAMPLES, experiments: int = EXPERIMENTS,
           ) -> dict[str, Pooled | None]:  # fmt: skip
    """Every statement (and "all", "score") on all the runs of each point: the replication
    probability from ``experiments`` 4-run experiments, its 95% bootstrap interval over
    the runs (``resamples`` resamples of each point's runs), and the lowest and highest
    probability among ``sets`` consecutive equal parts of the runs (the seed sets, for
    runs stored in seed order). None for a statement whose simulation is not given."""
    base = replication(sim1, sim2, need=need, experiments=experiments, seed=seed,
                       statements=statements)  # fmt: skip
    rng = np.random.default_rng(seed)
    boots: dict[str, list[float]] = {k: [] for k, v in base.items() if v is not None}
    for b in range(resamples):
        got = replication(_resampled(sim1, rng), _resampled(sim2, rng), need=need,
                          experiments=RESAMPLE_EXPERIMENTS, seed=seed + 1 + b,
                          statements=statements)  # fmt: skip
        for k in boots:
            boots[k].append(float(got[k]))
    per_set: dict[str, list[float]] = {k: [] for k in boots}
    runs = min(p.runs for pts in (sim1, sim2) if pts for p in pts)
    size = runs // sets if sets > 1 else 0
    if size >= 4:
        for k in range(sets):
            part = slice(k * size, (k + 1) * size)
            got = replication(_subset(sim1, part), _subset(sim2, part), need=need,
                              experiments=experiments, seed=seed,
                              statements=statements)  # fmt: skip
            for name in per_set:
                per_set[name].append(float(got[name]))
    out: dict[str, Pooled | None] = {}
    for name, p in base.items():
        if p is None:
            out[name] = None
            continue
        lo, hi = (float(v) for v in np.percentile(boots[name], [2.5, 97.5]))
        s = per_set[name]
        word = "" if name == "score" else verdict_word(lo, hi)  # a mean, not a statement
        out[name] = Pooled(float(p), lo, hi, min(s) if s else None, max(s) if s else None,
                           word, resamples, float(np.std(boots[name], ddof=1)))  # fmt: skip
    return out

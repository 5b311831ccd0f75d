"""The trials of a learner that trains on a batched world, recorded as any run's.

A learner on many worlds at once (:mod:`bodyexp.model.loop.batch`) plays many trials at a
time. :class:`TrialBook` counts what each world's robots do (decisions, requests sent,
accepted and refused, goals, returns) and, as trials end, writes their records in the
order they end (worlds ending at the same step in the order of their numbers), follows
the paper's convergence test (a streak of goal trials) and the trial budget, and makes
the run's :class:`~bodyexp.model.learners.results.RunResult`.
"""

from __future__ import annotations

import numpy as np

from ..loop.kernel import REACHED
from ..records import R_OUTCOME, R_STEPS, rec_float, rec_int
from ..words import GOAL, N_MOVES
from .results import RunResult, learned

#: The per-robot counts of a trial, in the order of their blocks of ``rec_int``.
COUNTS = ("dec", "sent", "acc", "ref", "reached")


class TrialBook:
    """The records of ``settings.run.trials`` trials of ``nb`` worlds of ``n`` robots."""

    def __init__(self, settings, nb: int, n: int):
        self.settings = settings
        self.n = n
        self.budget = settings.run.trials
        self.rec_i = np.zeros((self.budget, len(rec_int(n))), dtype=np.int64)
        self.rec_f = np.zeros((self.budget, len(rec_float(n))))
        self.req_types = np.zeros((N_MOVES, 3), dtype=np.int64)
        self.counts = {k: np.zeros((nb, n), np.int64) for k in COUNTS}
        self.returns = np.zeros((nb, n))
        self.done = 0
        self.streak = 0
        self.ttc: int | None = None
        self.stop = False

    @property
    def finished(self) -> bool:
        """The budget is played, or the run stops at convergence."""
        return self.done >= self.budget or self.stop

    def decided(self, idx: np.ndarray, actions: np.ndarray, seen: np.ndarray) -> None:
        """Robots ``idx`` (flat indices world * n + robot) decided ``actions``, having
        seen the requests ``seen`` (-1 none)."""
        self.counts["dec"].reshape(-1)[idx] += 1
        spoke = actions >= N_MOVES
        self.counts["sent"].reshape(-1)[idx[spoke]] += 1
        np.add.at(self.req_types[:, 0], actions[spoke] - N_MOVES, 1)
        got = seen >= 0
        ok = got & (actions == seen)
        self.counts["acc"].reshape(-1)[idx[ok]] += 1
        self.counts["ref"].reshape(-1)[idx[got & ~ok]] += 1
        np.add.at(self.req_types[:, 1], seen[got], 1)
        np.add.at(self.req_types[:, 2], seen[ok], 1)

    def rewarded(self, reward: np.ndarray, active: np.ndarray, event: np.ndarray) -> None:
        """A step's rewards (B x n) of the robots ``active`` before it, and its events."""
        self.returns += reward * active
        self.counts["reached"] |= (event == REACHED).astype(np.int64)

    def ended(self, ended: np.ndarray, status: np.ndarray, steps: np.ndarray) -> None:
        """The worlds ``ended`` (B booleans) ended their trials with ``status`` after
        ``steps``: their records are written (as long as the budget lasts) and their
        counts start again."""
        s = self.settings.run
        n = self.n
        for b in np.flatnonzero(ended):
            if self.finished:
                break
            row = self.rec_i[self.done]
            row[R_OUTCOME] = status[b]
            row[R_STEPS] = steps[b]
            for block, key in enumerate(COUNTS):
                row[2 + block * n : 2 + (block + 1) * n] = self.counts[key][b]
            self.rec_f[self.done, :n] = self.returns[b]
            self.done += 1
            self.streak = self.streak + 1 if status[b] == GOAL else 0
            if self.ttc is None and self.streak >= s.convergence_streak:
                self.ttc = self.done
                self.stop = s.stop_at_convergence
        for key in COUNTS:
            self.counts[key][ended] = 0
        self.returns[ended] = 0.0

    def result(self, seed: int, q: np.ndarray, seconds: float) -> RunResult:
        """The run's result, with the values ``q`` (an empty array: none)."""
        return learned(self.settings, seed, self.rec_i, self.rec_f, self.done, self.ttc, q,
                       seconds, self.req_types)  # fmt: skip

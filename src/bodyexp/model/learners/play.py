"""Learned values played in the compiled trial loop without learning: the evaluation of
any policy that is a table of Q-values over Table 2's states (the tables' own, or a
network's values of every state), ``run.evaluation_trials`` trials."""

from __future__ import annotations

import numpy as np

from ..loop.kernel import run_trials
from ..loop.layout import pack
from ..loop.spaces import n_tables
from ..records import N_TRAJ, R_STEPS, rec_float, rec_int
from ..words import N_MOVES
from .results import Evaluation, RunResult


def evaluate_values(model, result: RunResult, rng: np.ndarray) -> Evaluation:
    """The learner interface's ``evaluate``: ``run.evaluation_trials`` trials of
    :func:`play_values` with the run's final Q-values (``result.q``), summed up."""
    rec_i, _ = play_values(model, result.q, rng, model.settings.run.evaluation_trials)
    return Evaluation.of(rec_i)


def play_values(model, q: np.ndarray, rng: np.ndarray, trials: int, *, ablation: str = "",
                traced: bool = False):  # fmt: skip
    """``trials`` trials of the compiled loop with the Q-values ``q`` (copied: they stay
    as learned), no learning, and the temperature ``run.evaluation_temperature``;
    ``rng`` is the run's generator state (advanced). With ``ablation`` (``"dropped"``,
    ``"random"``: :data:`~bodyexp.model.loop.layout.ABLATIONS`) every message is lost, or
    carries a random content. Returns the trials' records (``rec_int`` and ``rec_float``
    columns), and with ``traced`` each trial's trajectory too (a list of arrays, rows =
    steps, :data:`~bodyexp.model.records.TRAJ_ROBOT` per robot)."""
    s = model.settings
    n = model.robots
    tables = n_tables(s, n)
    q = np.array(q, dtype=np.float64, order="C")
    if q.shape[0] == 1 and tables > 1:  # one set of values for every robot (a shared network)
        q = np.ascontiguousarray(np.repeat(q, tables, axis=0))
    p = pack(s, n, evaluation=True, ablation=ablation)
    rec_i = np.zeros((trials, len(rec_int(n))), dtype=np.int64)
    rec_f = np.zeros((trials, len(rec_float(n))))
    w = model.world
    args = (w.segments, w.starts, w.goals, model.head0, model.cos_t, model.sin_t, p, q, rng,
            np.zeros(2, np.int64), np.zeros((N_MOVES, 3), np.int64), rec_i, rec_f)  # fmt: skip
    if not traced:
        run_trials(*args, 0, trials, -1, np.zeros((0, n * N_TRAJ)))
        return rec_i, rec_f
    paths = []
    for k in range(trials):  # one call a trial, each recording its own trajectory
        traj = np.zeros((s.run.max_steps + 1, n * N_TRAJ))
        run_trials(*args, k, 1, k, traj)
        paths.append(traj[: int(rec_i[k, R_STEPS]) + 1].copy())
    return rec_i, rec_f, paths

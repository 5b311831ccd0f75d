"""A run's learned policy played without learning: its success rate.

The paper judges a run by its learning policy (Boltzmann selection at ``learning.
temperature``, 100 goal trials in a row). How well the values a learner ends with solve
the task is another question, asked here: the trial loop plays the run's final Q-values
(a table per robot, or one shared, as the network's values of every state of Table 2)
for ``run.evaluation_trials`` trials with ``alpha = 0`` and the temperature
``run.evaluation_temperature`` (0: greedy), and counts the trials in which every robot
reached its goal. The draws come from the run's own random generator, continuing where
learning left it, so an evaluation is a function of the run's settings and seed.
"""

from __future__ import annotations

import numpy as np

from ..learners.results import Evaluation
from ..loop.kernel import run_trials
from ..loop.layout import (
    ALPHA,
    GOAL,
    N_MOVES,
    N_TRAJ,
    R_OUTCOME,
    R_STEPS,
    STOP_AT_CONV,
    TEMP,
    n_tables,
    rec_float,
    rec_int,
)

#: The temperature that stands for 0 in the compiled code: exp((Q - max Q) / T) is then 1
#: for the highest values and 0 for every lower one, so Eq. 3 draws among the best.
GREEDY = 1e-300


def evaluate(model, q: np.ndarray, rng: np.ndarray) -> Evaluation:
    """``model.settings.run.evaluation_trials`` trials of :func:`play_values`, summed up."""
    rec_i, _ = play_values(model, q, rng, model.settings.run.evaluation_trials)
    goal = rec_i[:, R_OUTCOME] == GOAL
    steps = float(rec_i[goal, R_STEPS].mean()) if goal.any() else None
    return Evaluation(len(rec_i), int(goal.sum()), steps)


def play_values(model, q: np.ndarray, rng: np.ndarray,
                trials: int) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """``trials`` trials of the compiled loop with the Q-values ``q`` (copied: they stay
    as learned), no learning, and the temperature ``run.evaluation_temperature``;
    ``rng`` is the run's generator state (advanced). Returns the trials' records
    (``rec_int`` and ``rec_float`` columns)."""
    s = model.settings
    n = model.robots
    tables = n_tables(s, n)
    q = np.array(q, dtype=np.float64, order="C")
    if q.shape[0] == 1 and tables > 1:  # one set of values for every robot (a shared network)
        q = np.ascontiguousarray(np.repeat(q, tables, axis=0))
    p = model.p.copy()
    p[ALPHA] = 0.0
    p[TEMP] = s.run.evaluation_temperature or GREEDY
    p[STOP_AT_CONV] = 0.0
    rec_i = np.zeros((trials, len(rec_int(n))), dtype=np.int64)
    rec_f = np.zeros((trials, len(rec_float(n))))
    w = model.world
    run_trials(w.segments, w.starts, w.goals, model.head0, model.cos_t, model.sin_t, p, q, rng,
               np.zeros(2, np.int64), np.zeros((N_MOVES, 3), np.int64), rec_i, rec_f, 0, trials,
               -1, np.zeros((0, n * N_TRAJ)))  # fmt: skip
    return rec_i, rec_f

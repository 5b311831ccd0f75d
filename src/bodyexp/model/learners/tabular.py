"""SMDP Q-learning with tables (the paper's learner), in the compiled trial loop; its
tables played without learning (:mod:`.play`) are its evaluation."""

from __future__ import annotations

import time

import numpy as np

from ..loop.kernel import run_trials
from ..records import N_TRAJ, R_STEPS, rec_float, rec_int
from ..words import N_MOVES
from .base import Learner
from .play import evaluate_values
from .results import RunResult, learned, trajectory_table

#: Trials per call of the compiled loop between progress updates.
CHUNK = 1000


def run_tabular(model, seed: int, rng: np.ndarray, trajectory_of: int | None,
                progress) -> RunResult:  # fmt: skip
    """Trials of the compiled loop until convergence or the trial budget."""
    s = model.settings
    n = model.robots
    q = model.new_q()
    budget = s.run.trials
    ints, floats = rec_int(n), rec_float(n)
    rec_i = np.zeros((budget, len(ints)), dtype=np.int64)
    rec_f = np.zeros((budget, len(floats)), dtype=np.float64)
    conv = np.zeros(2, dtype=np.int64)
    req_types = np.zeros((N_MOVES, 3), dtype=np.int64)
    traj_trial = -1 if trajectory_of is None else trajectory_of - 1
    traj = np.zeros((s.run.max_steps + 1 if trajectory_of else 0, n * N_TRAJ))
    w = model.world
    done = 0
    args = (w.segments, w.starts, w.goals, model.head0, model.cos_t, model.sin_t, model.p, q, rng,
            conv, req_types, rec_i, rec_f)  # fmt: skip
    run_trials(*args, 0, 0, traj_trial, traj)  # compiles or loads the kernel outside the timing
    t0 = time.perf_counter()
    while done < budget:
        count = min(CHUNK, budget - done)
        played = run_trials(*args, done, count, traj_trial, traj)
        done += played
        if progress is not None:
            progress(done, budget, int(conv[0]))
        if played < count or (s.run.stop_at_convergence and conv[1]):
            break  # converged (at any trial of the chunk, its last one included)
    seconds = time.perf_counter() - t0
    result = learned(s, seed, rec_i, rec_f, done, int(conv[1]) or None, q, seconds, req_types)
    if trajectory_of is not None:
        rows = int(rec_i[traj_trial, R_STEPS]) + 1 if traj_trial < done else 0
        result.trajectory = trajectory_table(traj[:rows], n)  # type: ignore[attr-defined]
    return result


LEARNER = Learner(
    name="q-table",
    run=run_tabular,
    evaluate=evaluate_values,
)

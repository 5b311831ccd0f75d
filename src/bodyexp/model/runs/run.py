"""One learning run: settings + seed -> per-trial records, convergence, Q-tables."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from .. import readers as _readers
from ..config import Settings, SettingsError
from ..learners import learner_of
from ..learners.results import Records, RunResult, trajectory_table, write_records_csv
from ..loop.model import Model
from ..loop.rng import seed_state
from ..world.world import World
from .memory import check_memory

__all__ = ["Records", "RunResult", "run", "trajectory_table", "write_records_csv"]


def run(
    settings: Settings,
    seed: int,
    *,
    trajectory_of: int | None = None,
    progress: Callable[[int, int, int], None] | None = None,
    world: World | None = None,
) -> RunResult:
    """One learning run: trials until convergence or the trial budget.

    Args:
        settings: the model's settings.
        seed: the seed (integer >= 0); the run is a function of settings and seed.
        trajectory_of: a trial number (1-based) whose trajectory to record; it is then
            in ``result.trajectory`` (rows = steps, see :data:`TRAJ_ROBOT`).
        progress: called after each chunk as ``progress(trials_done, budget, streak)``.
        world: a map of one's own instead of the named one (see :class:`bodyexp.World`);
            the run is then a function of settings, seed and this map.
    """
    model = Model.build(settings, world)
    s = model.settings
    _readers.check_read(s, _readers.reading(s) if world is None else
                        dataclasses.replace(_readers.reading(s), parameters=None))  # fmt: skip
    rng = seed_state(seed)
    if trajectory_of is not None:
        if isinstance(trajectory_of, bool) or not isinstance(trajectory_of, (int, np.integer)):
            raise TypeError(f"trajectory_of must be a trial number, not {trajectory_of!r}")
        if not 1 <= trajectory_of <= s.run.trials:
            raise SettingsError(
                f"trajectory_of = {trajectory_of} is not allowed: a trial in 1..{s.run.trials}"
            )
    player = learner_of(s.case.name, s.learning.learner)
    if player.declared.tables:
        check_memory(s, trajectory=trajectory_of is not None, robots=model.robots)
    result = player.run(model, int(seed), rng, trajectory_of, progress)
    if s.run.evaluation_trials and player.evaluate is not None:
        result.evaluation = player.evaluate(model, result, rng)
        if player.sample is not None:
            result.sampled = player.sample(model, result, rng)
    return result

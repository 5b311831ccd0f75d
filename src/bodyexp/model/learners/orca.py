"""The ORCA baseline as a learner that does not learn: one trial per seed."""

from __future__ import annotations

from .base import Learner


def run_orca_model(model, seed: int, rng, trajectory_of: int | None, progress):
    from ..orca import run_orca  # needs the extra bodyexp[orca]

    return run_orca(model.settings, seed, trajectory_of=trajectory_of, world=model.world)


LEARNER = Learner(
    name="orca",
    title="ORCA (optimal reciprocal collision avoidance), no learning: one trial per seed",
    run=run_orca_model,
    tables=False,
    extra="orca",
)

"""Replaying a stored trial exactly, from its run's settings and seed.

A run is a function of its settings and seed, so trial N is reproduced by running the
same learning run up to trial N with the trajectory recorder on (the trial budget does
not change the dynamics). The replayed per-trial record is returned beside the
trajectory so that callers can check it against the stored one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import Settings, from_dict
from ..errors import SettingsError
from ..learners import learner_of
from ..world.world import World
from .run import run

TRIAL_CHOICES = ("first-converged", "last")


@dataclass
class Replay:
    """One trial: its record and its trajectory (columns ``x_0``, ``y_0``, ...)."""

    settings: Settings
    seed: int
    trial: int
    record: dict[str, float]
    trajectory: dict[str, np.ndarray]
    #: The map it was played in (of the run's stored scenario text, where it has one).
    world: World | None = None

    @property
    def steps(self) -> int:
        return int(self.record["steps"])


def resolve_trial(choice: str | int, trials_run: int, trials_to_convergence: int | None,
                  streak: int) -> int:  # fmt: skip
    """A trial number from N, 'first-converged' (the first trial of the streak that
    made the run converge) or 'last'."""
    if isinstance(choice, str) and not choice.lstrip("-").isdigit():
        if choice == "last":
            return trials_run
        if choice == "first-converged":
            if trials_to_convergence is None:
                raise ValueError("--trial first-converged: this run did not converge")
            return trials_to_convergence - streak + 1
        raise ValueError(f"--trial {choice!r} is not allowed: a trial number, "
                         f"{' or '.join(TRIAL_CHOICES)}")  # fmt: skip
    n = int(choice)
    if not 1 <= n <= trials_run:
        raise ValueError(f"--trial {n} is not allowed: 1..{trials_run} (trials of this run)")
    return n


def replayable(settings: Settings) -> bool:
    """Whether a run of ``settings`` can be replayed (its learner's ``replays``)."""
    return learner_of(settings.case.name, settings.learning.learner).declared.replays


def record_of(records: dict[str, np.ndarray], trial: int) -> dict[str, float]:
    """Trial ``trial``'s (1-based) record, column by column, of a run's per-trial records."""
    return {name: col[trial - 1].item() for name, col in records.items()}


class ReplayMismatch(ValueError):
    """A replayed trial is not the stored one: the stored run cannot be shown as it was."""


def replay(settings: Settings | dict, seed: int, trial: int,
           settings_hash: str | None = None, expect: dict[str, float] | None = None,
           scenario_text: str | None = None) -> Replay:  # fmt: skip
    """Trial ``trial`` (1-based) of the run (settings, seed), recorded step by step.

    ``scenario_text`` (a stored run's scenario) is the map the run is played in: no file
    is opened then, whatever ``world.name`` says; without it, the scenario of that name
    here. ``settings_hash`` (a stored run's) must be the key of ``settings`` in that
    scenario: otherwise the replay would not be that run (its scenario differs, or its
    settings were altered), and it is refused. ``expect`` (the stored record of that
    trial, column by column) must equal the replayed record: otherwise the replay shows
    another trial than the stored one (a seed or records altered, or a machine whose
    arithmetic differs) and :class:`ReplayMismatch` names the first column that differs.
    """
    stored = scenario_text is not None
    s = settings if isinstance(settings, Settings) else from_dict(settings, world=not stored)
    s = s.normalised()  # the run as it was run (a database keyed the old way keeps more)
    if not replayable(s):
        raise ValueError(f"a run of the {s.learning.learner} learner has no replay: its "
                         "trials run in parallel worlds (animations and trajectories take "
                         "the q-table learner's runs and ORCA's)")  # fmt: skip
    have = s.key_with(scenario_text) if stored else s.hash
    if settings_hash is not None and have != settings_hash:
        raise SettingsError(
            f"the run's settings give the key {have} here, not its stored {settings_hash}: "
            f"its scenario ({s.world.name}) differs, or its settings were altered; it "
            "cannot be replayed exactly"
        )
    world = s.build_world(scenario_text) if stored else s.build_world()
    short = from_dict({"run.trials": trial}, s, world=not stored)
    result = run(short, seed, trajectory_of=trial, world=world)
    if result.trials_run < trial:
        raise ValueError(f"the run stopped at trial {result.trials_run}, before trial {trial}")
    record = record_of(result.records.columns, trial)
    for name, want in (expect or {}).items():
        got = record.get(name)
        if got is None or not np.isclose(got, want, rtol=1e-9, atol=1e-9):
            raise ReplayMismatch(
                f"trial {trial} replayed from seed {seed} gives {name} = {got}, not the stored "
                f"{want}: the stored run is not what its settings and seed reproduce"
            )
    return Replay(s, seed, trial, record, result.trajectory, world)  # type: ignore[attr-defined]

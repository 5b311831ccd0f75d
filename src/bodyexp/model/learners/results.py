"""What a run returns: per-trial records, convergence, Q-tables; saved as files."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...version import __version__
from ..config import Settings
from ..files import write_text, write_whole
from ..records import FLOAT_COLUMNS, N_TRAJ, R_OUTCOME, R_STEPS, TRAJ_ROBOT, rec_float, rec_int
from ..words import GOAL, MOVE_NAMES, N_MOVES, OUTCOMES


@dataclass
class Records:
    """Per-trial records, one array per column (``layout.rec_int`` and ``rec_float`` of
    the number of robots)."""

    columns: dict[str, np.ndarray]

    def __len__(self) -> int:
        return len(self.columns["outcome"])

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def outcome_counts(self) -> dict[str, int]:
        counts = np.bincount(self.columns["outcome"], minlength=len(OUTCOMES))
        return {name: int(n) for name, n in zip(OUTCOMES, counts, strict=True)}

    def outcome_names(self) -> np.ndarray:
        """Each trial's outcome by name (``"goal"``, ``"robot_collision"``,
        ``"wall_collision"``, ``"timeout"``): ``records["outcome"]`` holds their codes,
        the indices of ``bodyexp.OUTCOMES``."""
        return np.array(OUTCOMES)[self.columns["outcome"]]

    @property
    def robots(self) -> int:
        """Number of robots (one ``decisions_<i>`` column each)."""
        return sum(1 for c in self.columns if c.startswith("decisions_"))

    def total(self, column: str) -> int:
        """A per-robot count summed over robots and trials (e.g. "decisions")."""
        return int(sum(self.columns[f"{column}_{i}"].sum() for i in range(self.robots)))


@dataclass(frozen=True)
class Evaluation:
    """What playing a run's learned values gave."""

    #: Trials played.
    trials: int
    #: Trials in which every robot reached its goal.
    goals: int
    #: Mean length, in steps, of those trials (None without one).
    steps: float | None

    @property
    def rate(self) -> float:
        return self.goals / self.trials

    def to_dict(self) -> dict:
        return {"trials": self.trials, "goals": self.goals, "steps": self.steps}

    @classmethod
    def of(cls, rec_i: np.ndarray) -> Evaluation:
        """The evaluation of trials with these integer records (``rec_int`` columns)."""
        goal = rec_i[:, R_OUTCOME] == GOAL
        steps = float(rec_i[goal, R_STEPS].mean()) if goal.any() else None
        return cls(len(rec_i), int(goal.sum()), steps)


@dataclass
class RunResult:
    """What one learning run returns.

    Attributes:
        settings: the settings used (validated).
        seed: the seed.
        records: per-trial records (trial i is row i; trial numbers start at 1).
        trials_to_convergence: number of the trial that completes the first streak of
            ``run.convergence_streak`` goal trials, or None.
        steps_at_convergence: mean trial length over that streak, or None.
        q: final Q-tables, shape (tables, states, actions): one table per robot, or one
            shared by all (``learning.shared_table``).
        seconds: wall time of the learning loop.
        request_types: per requested move (keep, slower, faster, left, right), how often
            it was sent, seen by the receiver at a decision, and accepted; shape (5, 3).
    """

    settings: Settings
    seed: int
    records: Records
    trials_to_convergence: int | None
    steps_at_convergence: float | None
    q: np.ndarray
    seconds: float
    request_types: np.ndarray = field(default_factory=lambda: np.zeros((N_MOVES, 3), np.int64))
    version: str = field(default=__version__)
    #: The learned values played without learning (``run.evaluation_trials``), or None.
    evaluation: Evaluation | None = None
    #: A policy learner's learned policy played with its own draws (beside
    #: ``evaluation``'s most probable actions), or None.
    sampled: Evaluation | None = None

    @property
    def converged(self) -> bool:
        return self.trials_to_convergence is not None

    @property
    def trials_run(self) -> int:
        return len(self.records)

    @property
    def env_steps(self) -> int:
        return int(self.records["steps"].sum())

    def summary(self) -> dict:
        """The run's summary as plain JSON-ready values."""
        return {
            "converged": self.converged,
            "trials_to_convergence": self.trials_to_convergence,
            "steps_at_convergence": self.steps_at_convergence,
            "trials_run": self.trials_run,
            "env_steps": self.env_steps,
            "decisions": self.records.total("decisions"),
            "outcomes": self.records.outcome_counts(),
            "requests_sent": self.records.total("requests_sent"),
            "requests_accepted": self.records.total("requests_accepted"),
            "requests_refused": self.records.total("requests_refused"),
            "robots": self.records.robots,
            "request_types": {
                name: dict(zip(("sent", "seen", "accepted"), map(int, row), strict=True))
                for name, row in zip(MOVE_NAMES, self.request_types, strict=True)
            },
            "seconds": round(self.seconds, 4),
            "seed": self.seed,
            "settings_hash": self.settings.hash,
            "world": self.settings.world.name,
            "width": self.settings.world.width,
            "case": self.settings.case.name,
            "version": self.version,
            "evaluation": None if self.evaluation is None else self.evaluation.to_dict(),
            "sampled": None if self.sampled is None else self.sampled.to_dict(),
        }

    def save(self, out: str | Path) -> Path:
        """Write settings.json, summary.json, trials.csv and qtables.npz into ``out``.

        Files are written under temporary names and renamed when complete, so a
        folder never holds a partial file under a final name.
        """
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        settings = {"settings": self.settings.to_dict(), "settings_hash": self.settings.hash,
                    "seed": self.seed, "version": self.version}  # fmt: skip
        write_text(out / "settings.json", json.dumps(settings, indent=2, sort_keys=True) + "\n")
        write_text(out / "summary.json", json.dumps(self.summary(), indent=2) + "\n")
        write_whole(out / "trials.csv", lambda tmp: write_records_csv(self.records, tmp))
        write_whole(out / "qtables.npz", lambda tmp: np.savez_compressed(tmp, q=self.q))
        return out


def write_records_csv(records: Records, path: str | Path) -> None:
    """Per-trial records as CSV: trial, outcome name, then every column."""
    ints, floats = rec_int(records.robots), rec_float(records.robots)
    cols = ["trial", *ints, *floats]
    n = len(records)
    table = np.empty((n, len(cols)), dtype=object)
    table[:, 0] = np.arange(1, n + 1)
    for k, name in enumerate(ints):
        table[:, k + 1] = records[name]
    table[:, 1] = records.outcome_names()
    for k, name in enumerate(floats):
        table[:, len(ints) + 1 + k] = [repr(float(v)) for v in records[name]]
    with open(path, "w") as f:
        f.write(",".join(cols) + "\n")
        for row in table:
            f.write(",".join(str(v) for v in row) + "\n")


def trajectory_table(traj: np.ndarray, robots: int) -> dict[str, np.ndarray]:
    """Trajectory columns by name: ``x_0``, ``y_0``, ... (see :data:`TRAJ_ROBOT`)."""
    return {
        f"{name}_{i}": traj[:, i * N_TRAJ + k]
        for i in range(robots)
        for k, name in enumerate(TRAJ_ROBOT)
    }


def learned(
    settings: Settings,
    seed: int,
    rec_i: np.ndarray,
    rec_f: np.ndarray,
    done: int,
    ttc: int | None,
    q: np.ndarray,
    seconds: float,
    req_types: np.ndarray,
) -> RunResult:
    """A learner's :class:`RunResult` from its record arrays (the first ``done`` trials
    of ``rec_i`` / ``rec_f``, columns ``rec_int(n)`` / ``rec_float(n)``) and the trial
    that completed the convergence streak (``ttc``, None): the steps of the solution are
    the streak's mean trial length."""
    n = rec_f.shape[1] // len(FLOAT_COLUMNS)
    cols = {name: rec_i[:done, k].copy() for k, name in enumerate(rec_int(n))}
    cols.update({name: rec_f[:done, k].copy() for k, name in enumerate(rec_float(n))})
    sac = None
    if ttc is not None:
        streak = settings.run.convergence_streak
        sac = float(rec_i[ttc - streak : ttc, R_STEPS].mean())
        assert (rec_i[ttc - streak : ttc, R_OUTCOME] == GOAL).all()
    return RunResult(settings, int(seed), Records(cols), ttc, sac, q, seconds, req_types)

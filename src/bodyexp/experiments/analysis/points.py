"""The points of the paper's figures: each grid point of a sweep summarised over its
runs (trials to convergence, steps), and their tables (CSV and Markdown).

As in the paper, a point is drawn only where at least 3 of 4 runs converged (a share
of 0.75 in general), as the mean over the converged runs. With 16 or more runs per
point, 95% bootstrap confidence intervals are added.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...model.files import write_csv, write_text
from ...model.words import GOAL
from ..spec import SweepSpec
from ..storage.store import Store

MIN_CONVERGED_SHARE = 0.75
CI_MIN_RUNS = 16
BOOTSTRAP = 2000


@dataclass
class Point:
    """One grid point of a sweep, summarised over its runs."""

    label: str
    case: str
    width: float
    runs: int
    converged: int
    trials: float | None
    steps: float | None
    trials_ci: tuple[float, float] | None
    steps_ci: tuple[float, float] | None
    drawn: bool

    @property
    def rate(self) -> float:
        return self.converged / self.runs if self.runs else float("nan")


def _bootstrap(values: np.ndarray, seed: int) -> tuple[float, float]:
    rng = np.random.default_rng(seed)
    means = rng.choice(values, size=(BOOTSTRAP, len(values)), replace=True).mean(axis=1)
    lo, hi = np.percentile(means, [2.5, 97.5])
    return float(lo), float(hi)


def solution_steps(store: Store, run, measure: str) -> float:
    """Fig. 8's "number of steps" of a converged stored run, as ``run.steps_measure``
    reads it: 'streak-mean' the mean trial length over the converged streak, 'all-steps'
    every environment step of the trials up to and including the one that completed it,
    'first-goal' the steps of its first trial in which every robot reached its goal."""
    if measure == "streak-mean":
        return float(run["steps_at_convergence"])
    if measure == "first-goal":
        rec = store.records(run["id"])
        goals = np.flatnonzero(rec["outcome"] == GOAL)
        return float(rec["steps"][goals[0]])  # a converged run has goal trials
    if run["trials_run"] == run["trials_to_convergence"]:
        return float(run["env_steps"])  # the run stopped at convergence
    steps = store.records(run["id"])["steps"]
    return float(steps[: run["trials_to_convergence"]].sum())


def sweep_points(store: Store, spec: SweepSpec) -> list[Point]:
    """Every point of ``spec`` with the runs ``store`` holds for it; the steps as the
    points' ``run.steps_measure`` reads them (:func:`solution_steps`)."""
    extra = [k for k in spec.axes if k not in ("world.name", "world.width", "case.name")]
    points = []
    for k, settings in enumerate(spec.points()):
        keys = {(settings.hash, spec.seed + r) for r in range(spec.runs)}
        runs = store.runs(keys, against_records=True)
        conv = [r for r in runs if r["converged"]]
        flat = {f"{s}.{n}": v for s, d in settings.to_dict().items() for n, v in d.items()}
        label = ", ".join([settings.case.name] + [f"{e}={flat[e]}" for e in extra])
        trials = np.array([r["trials_to_convergence"] for r in conv], dtype=float)
        measure = settings.run.steps_measure
        steps = np.array([solution_steps(store, r, measure) for r in conv], dtype=float)
        need = math.ceil(MIN_CONVERGED_SHARE * spec.runs)
        ci = len(runs) >= CI_MIN_RUNS and len(conv) >= 2
        points.append(
            Point(
                label=label, case=settings.case.name, width=settings.world.width,
                runs=len(runs), converged=len(conv),
                trials=float(trials.mean()) if len(conv) else None,
                steps=float(steps.mean()) if len(conv) else None,
                trials_ci=_bootstrap(trials, k) if ci else None,
                steps_ci=_bootstrap(steps, k) if ci else None,
                drawn=len(runs) > 0 and len(conv) >= need,
            )
        )  # fmt: skip
    return points


def write_tables(points: list[Point], out: Path) -> tuple[Path, Path]:
    """points.csv and points.md."""
    out.mkdir(parents=True, exist_ok=True)
    cols = ["series", "case", "width_mm", "runs", "converged", "drawn", "trials_to_convergence",
            "trials_ci_low", "trials_ci_high", "steps_at_convergence", "steps_ci_low",
            "steps_ci_high"]  # fmt: skip
    rows = []
    for p in points:
        rows.append([
            p.label, p.case, f"{p.width:g}", p.runs, p.converged, int(p.drawn),
            _fmt(p.trials), *(_fmt(v) for v in (p.trials_ci or (None, None))),
            _fmt(p.steps), *(_fmt(v) for v in (p.steps_ci or (None, None))),
        ])  # fmt: skip
    csv_path = write_csv(out / "points.csv", cols, rows)
    md = ["| series | width (mm) | converged / runs | trials to convergence | steps |",
          "|---|---:|---:|---:|---:|"]  # fmt: skip
    for p in points:
        t = _fmt_ci(p.trials, p.trials_ci, p.drawn)
        s = _fmt_ci(p.steps, p.steps_ci, p.drawn)
        md.append(f"| {p.label} | {p.width:g} | {p.converged} / {p.runs} | {t} | {s} |")
    md += [
        "",
        f"In parentheses: the mean over the runs that converged at a point that is not "
        f"drawn (fewer than {MIN_CONVERGED_SHARE:.0%} of its runs converged, as the paper "
        "draws only where more than 3 of 4 did); \u2013: no run converged. Means over the "
        "converged runs; [95% bootstrap interval] with 16 runs a point or more.",
    ]
    md_path = write_text(out / "points.md", "\n".join(md) + "\n")
    return csv_path, md_path


def _fmt(v: float | None) -> str:
    return "" if v is None else f"{v:.6g}"


def _fmt_ci(v: float | None, ci: tuple[float, float] | None, drawn: bool) -> str:
    if v is None:
        return "–"
    text = f"{v:.1f}" if ci is None else f"{v:.1f} [{ci[0]:.1f}, {ci[1]:.1f}]"
    return text if drawn else f"({text})"

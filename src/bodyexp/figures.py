"""The paper's figures from a results database: Fig. 7 (trials to convergence vs road
width) and Fig. 8 (steps vs road width), one line per case, plus their tables.

As in the paper, a point is drawn only where at least 3 of 4 runs converged (a share
of 0.75 in general), as the mean over the converged runs. With 16 or more runs per
point, the figures add 95% bootstrap confidence intervals and a panel with the
convergence rate per width.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .draw import save_figure
from .store import Store
from .sweep import SweepSpec

MIN_CONVERGED_SHARE = 0.75
CI_MIN_RUNS = 16
BOOTSTRAP = 2000
CASE_STYLE = {"A": ("tab:red", "o"), "B": ("tab:blue", "s"), "C": ("tab:green", "^")}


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


def sweep_points(store: Store, spec: SweepSpec) -> list[Point]:
    """Every point of ``spec`` with the runs ``store`` holds for it."""
    extra = [k for k in spec.axes if k not in ("world.name", "world.width", "case.name")]
    points = []
    for k, settings in enumerate(spec.points()):
        keys = {(settings.hash, spec.seed + r) for r in range(spec.runs)}
        runs = store.runs(keys)
        conv = [r for r in runs if r["converged"]]
        flat = {f"{s}.{n}": v for s, d in settings.to_dict().items() for n, v in d.items()}
        label = ", ".join([settings.case.name] + [f"{e}={flat[e]}" for e in extra])
        trials = np.array([r["trials_to_convergence"] for r in conv], dtype=float)
        steps = np.array([r["steps_at_convergence"] for r in conv], dtype=float)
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
    csv_path = out / "points.csv"
    tmp = out / ".points.csv.tmp"
    with open(tmp, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        w.writerows(rows)
    tmp.replace(csv_path)
    md = ["| series | width (mm) | converged / runs | trials to convergence | steps |",
          "|---|---:|---:|---:|---:|"]  # fmt: skip
    for p in points:
        t = _fmt_ci(p.trials, p.trials_ci, p.drawn)
        s = _fmt_ci(p.steps, p.steps_ci, p.drawn)
        md.append(f"| {p.label} | {p.width:g} | {p.converged} / {p.runs} | {t} | {s} |")
    md_path = out / "points.md"
    md_path.write_text("\n".join(md) + "\n")
    return csv_path, md_path


def _fmt(v: float | None) -> str:
    return "" if v is None else f"{v:.6g}"


def _fmt_ci(v: float | None, ci: tuple[float, float] | None, drawn: bool) -> str:
    if v is None:
        return "–"
    text = f"{v:.1f}" if ci is None else f"{v:.1f} [{ci[0]:.1f}, {ci[1]:.1f}]"
    return text if drawn else f"({text})"


def plot_paper_figures(points: list[Point], out: Path, title: str) -> list[Path]:
    """Fig. 7 and Fig. 8 as PNG and SVG into ``out``; returns the files written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    series: dict[str, list[Point]] = {}
    for p in points:
        series.setdefault(p.label, []).append(p)
    with_ci = any(p.trials_ci is not None for p in points)
    written = []
    for fig_no, attr, ylabel in ((7, "trials", "trials to convergence"),
                                 (8, "steps", "steps per trial at convergence")):  # fmt: skip
        rows = 2 if with_ci else 1
        fig, axes = plt.subplots(rows, 1, figsize=(7, 4.2 * rows), squeeze=False,
                                 sharex=True, height_ratios=[3, 1.3][:rows])  # fmt: skip
        ax = axes[0, 0]
        for label, pts in series.items():
            pts = sorted(pts, key=lambda p: p.width)
            color, marker = CASE_STYLE.get(pts[0].case, ("black", "x"))
            if len(series) > 3:
                color = None
            x = np.array([p.width for p in pts])
            y = np.array([getattr(p, attr) if p.drawn else np.nan for p in pts], dtype=float)
            ax.plot(x, y, marker=marker, color=color, label=f"case {label}")
            ci = [getattr(p, f"{attr}_ci") if p.drawn else None for p in pts]
            if any(c is not None for c in ci):
                lo = np.array([c[0] if c else np.nan for c in ci])
                hi = np.array([c[1] if c else np.nan for c in ci])
                ax.fill_between(x, lo, hi, alpha=0.2, color=ax.lines[-1].get_color())
            if rows == 2:
                axes[1, 0].plot(x, [p.rate for p in pts], marker=marker,
                                color=ax.lines[-1].get_color())  # fmt: skip
        ax.set_ylabel(ylabel)
        note = "95% bootstrap CI shaded; " if with_ci else ""
        ax.set_title(f"Fig. {fig_no}: {title}\n({note}points where >= "
                     f"{MIN_CONVERGED_SHARE:.0%} of runs converged)", fontsize=10)  # fmt: skip
        ax.grid(alpha=0.3)
        ax.legend()
        if rows == 2:
            axes[1, 0].set_ylabel("share converged")
            axes[1, 0].set_ylim(-0.05, 1.05)
            axes[1, 0].grid(alpha=0.3)
        axes[-1, 0].set_xlabel("road width x [mm]")
        fig.tight_layout()
        written += save_figure(fig, out, f"fig{fig_no}", dpi=120)
        plt.close(fig)
    return written

"""The paper's figures from a sweep's points: Fig. 7 (trials to convergence vs road
width) and Fig. 8 (steps vs road width), one line per case; and the figure of a
sensitivity study.

As in the paper, a point is drawn only where at least 3 of 4 runs converged; a width
where too few runs converged is marked on the axis instead (an open symbol), so that a
missing point never reads as a missing experiment. With 16 or more runs per point the
figures add 95% bootstrap intervals and a panel with the convergence rate per width.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..experiments.analysis.points import MIN_CONVERGED_SHARE, Point
from ..experiments.sensitivity import Study
from ..model.config import LEARNING_CASES
from ..model.schemes import SCHEMES
from .draw import legend_outside, plain_log_ticks, pyplot, save_figure, spaced_labels

#: How each case is drawn: its scheme's colour and marker (bodyexp.model.schemes).
CASE_STYLE = {s.name: (s.colour, s.marker) for s in SCHEMES}


def plot_paper_figures(points: list[Point], out: Path, title: str,
                       reference: dict[str, dict[float, float | None]] | None = None
                       ) -> list[Path]:  # fmt: skip
    """Fig. 7 and Fig. 8 as PNG and SVG into ``out``; returns the files written.

    ``reference`` (Fig. 8 only): lines to hold the learners' steps against, by label, each
    a {width: steps or None}; e.g. ORCA's steps and the straight-line bound.

    A width where a case has runs but too few of them converged is marked with an open
    symbol in a strip of its own under the panel ("fewer than 75% converged": not a point,
    there is no value to draw, and no axis of trials or steps), so that it reads as "did
    not converge" rather than "not run"; every swept width has a tick and its label.
    """
    plt = pyplot()
    from matplotlib.lines import Line2D

    out.mkdir(parents=True, exist_ok=True)
    series: dict[str, list[Point]] = {}
    for p in points:
        series.setdefault(p.label, []).append(p)
    with_ci = any(p.trials_ci is not None for p in points)
    widths = sorted({p.width for p in points})
    missing = {label: sorted(p.width for p in pts if p.runs and not p.drawn)
               for label, pts in series.items()}  # fmt: skip
    any_missing = any(missing.values())
    written = []
    for fig_no, attr, ylabel in ((7, "trials", "trials to convergence"),
                                 (8, "steps", "steps per trial at convergence")):  # fmt: skip
        heights = [3.0, *([0.22 + 0.12 * len(series)] if any_missing else []),
                   *([1.3] if with_ci else [])]  # fmt: skip
        fig, axes = plt.subplots(len(heights), 1, figsize=(7.5, 1.5 * sum(heights) + 0.6),
                                 squeeze=False, sharex=True, height_ratios=heights)  # fmt: skip
        ax = axes[0, 0]
        strip = axes[1, 0] if any_missing else None
        rate_ax = axes[-1, 0] if with_ci else None
        for k, (label, pts) in enumerate(series.items()):
            pts = sorted(pts, key=lambda p: p.width)
            color, marker = CASE_STYLE.get(pts[0].case, ("black", "x"))
            if len(series) > 3:
                color = None
            x = np.array([p.width for p in pts])
            y = np.array([getattr(p, attr) if p.drawn else np.nan for p in pts], dtype=float)
            line = ax.plot(x, y, marker=marker, color=color, label=f"case {label}")[0]
            color = line.get_color()
            if strip is not None and missing[label]:
                strip.plot(missing[label], [len(series) - k] * len(missing[label]), ls="none",
                           marker=marker, mfc="none", color=color)  # fmt: skip
            ci = [getattr(p, f"{attr}_ci") if p.drawn else None for p in pts]
            if any(c is not None for c in ci):
                lo = np.array([c[0] if c else np.nan for c in ci])
                hi = np.array([c[1] if c else np.nan for c in ci])
                ax.fill_between(x, lo, hi, alpha=0.2, color=color)
            if rate_ax is not None:
                rate_ax.plot(x, [p.rate for p in pts], marker=marker, color=color)
        if fig_no == 8 and reference:
            styles = (("black", "x", "--"), ("grey", "", ":"))
            for k, (label, by_width) in enumerate(reference.items()):
                color, marker, ls = styles[min(k, len(styles) - 1)]
                xs = sorted(by_width)
                ys = [np.nan if by_width[x] is None else by_width[x] for x in xs]
                ax.plot(xs, ys, color=color, marker=marker or None, ls=ls, label=label)
        ax.set_ylabel(ylabel)
        if not any(p.drawn for p in points):  # no value to draw: an empty positive axis
            ax.set_ylim(0, 1)
        else:
            lo, hi = ax.get_ylim()
            ax.set_ylim(max(lo, 0.0), hi)  # no trials or steps below 0
        note = "95% bootstrap CI shaded; " if with_ci else ""
        ax.set_title(f"Fig. {fig_no}: {title}\n({note}points where >= "
                     f"{MIN_CONVERGED_SHARE:.0%} of runs converged)", fontsize=10)  # fmt: skip
        ax.grid(alpha=0.3)
        handles, labels = ax.get_legend_handles_labels()
        if strip is not None:
            strip.set_ylim(0.3, len(series) + 0.7)
            strip.set_yticks([])
            strip.set_ylabel(f"< {MIN_CONVERGED_SHARE:.0%}\nconverged", fontsize=7,
                             rotation=0, ha="right", va="center")  # fmt: skip
            strip.grid(alpha=0.3, axis="x")
            handles.append(Line2D([], [], ls="none", marker="o", mfc="none", color="black"))
            labels.append(f"fewer than {MIN_CONVERGED_SHARE:.0%} converged (open, in the "
                          "strip below: no value)")  # fmt: skip
        if rate_ax is not None:
            rate_ax.set_ylabel("share converged")
            rate_ax.set_ylim(-0.05, 1.05)
            rate_ax.grid(alpha=0.3)
        last = axes[-1, 0]
        last.set_xticks(widths, [f"{w:g}" for w in widths], fontsize=8)
        last.set_xlabel("road width x [mm]")
        # the legend under the panels, in columns: the panels keep the figure's width
        # (every width's tick label fits) and no legend covers a point
        ncol = 2 if len(labels) > 3 else len(labels)
        rows_ = -(-len(labels) // max(ncol, 1))
        below = (0.22 * rows_ + 0.15) / fig.get_size_inches()[1]
        fig.legend(handles, labels, loc="lower center", ncol=ncol, fontsize=7.5,
                   frameon=False, bbox_to_anchor=(0.5, 0.0))  # fmt: skip
        fig.tight_layout(rect=(0, below, 1, 1))
        spaced_labels(last, rect=(0, below, 1, 1))
        written += save_figure(fig, out, f"fig{fig_no}", dpi=120)
        plt.close(fig)
    return written


def paper_title(label: str, world: str, runs: int, quick: bool) -> str:
    """The title of a simulation's figures, the same wherever they are drawn (the report,
    ``bodyexp reproduce``): "Simulation 1 (straightway), quick variant, 4 runs per
    point"."""
    return f"{label} ({world}){', quick variant' if quick else ''}, {runs} runs per point"


def plot_study(rows: list[dict[str, Any]], study: Study, out: Path) -> list[Path]:
    """A panel per varied setting: the share of converged runs per value, per world and
    case (over the widths); PNG and SVG."""
    plt = pyplot()

    keys = study.keys
    ncol = min(3, len(keys))
    nrow = -(-len(keys) // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.6 * ncol, 3.4 * nrow), squeeze=False)
    for ax, key in zip(axes.flat, keys, strict=False):
        sub = [r for r in rows if r["setting"] == key]
        values = list(dict.fromkeys(r["value"] for r in sub))
        for world, ls in (("straightway", "-"), ("crossroad", "--")):
            for case in LEARNING_CASES:
                pts = [r for r in sub if r["world"] == world and r["case"] == case]
                if not pts:
                    continue
                color, marker = CASE_STYLE[case]
                xs = [values.index(r["value"]) for r in pts]
                ax.plot(xs, [r["rate"] for r in pts], ls=ls, marker=marker, color=color,
                        label=f"{case}, {world}")  # fmt: skip
        ax.set_xticks(range(len(values)), [str(v) for v in values], fontsize=8)
        ax.set_title(key, fontsize=9)
        ax.set_ylim(-0.05, 1.05)
        ax.set_ylabel("share of runs converged")
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(keys) :]:
        ax.axis("off")
    legend_outside(axes.flat[ncol - 1], *axes.flat[0].get_legend_handles_labels(), fontsize=7)
    fig.suptitle(f"{study.name}: convergence rate per setting value (over widths)", fontsize=10)
    fig.tight_layout()
    paths = save_figure(fig, out, study.name)
    plt.close(fig)
    return paths


def plot_readings(study, screening: list[dict[str, Any]], out: Path) -> list[Path]:
    """The readings study's screening: main effects of each factor on the number of claims
    that hold (and on each claim), and the two-way interactions on it; PNG and SVG."""
    plt = pyplot()

    from ..experiments.readings import EFFECT_SCORES, effects, with_claim_scores

    with_claim_scores(screening)
    names = [f.name for f in study.factors]
    eff = {s: effects(study, screening, s) for s in EFFECT_SCORES}
    scores = [s for s in EFFECT_SCORES if s.startswith("claim")]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(14, 0.55 * len(names) + 2.5),
                                 gridspec_kw={"width_ratios": [1.2, 1]})  # fmt: skip
    y = np.arange(len(names))
    a1.barh(y, [eff["holds"][n] for n in names], color="black", height=0.5,
            label="claims that hold (of 5)")  # fmt: skip
    a1.barh(y + 0.3, [eff["score"][n] for n in names], color="tab:grey", height=0.2,
            label="claims' score (1 holds, 0.5 partly; of 5)")  # fmt: skip
    for k, s in enumerate(scores, 1):
        a1.scatter([eff[s][n] for n in names], y + 0.1 * (k - 3), s=18, zorder=3,
                   label=f"claim {k}'s score")  # fmt: skip
    a1.set_yticks(y, [f"{f.name}\n{f.values[0]} -> {f.values[1]}" for f in study.factors],
                  fontsize=7)  # fmt: skip
    a1.invert_yaxis()
    a1.axvline(0, color="grey", lw=0.8)
    a1.set_xlabel("main effect: mean at the second value minus mean at the first")
    a1.grid(alpha=0.3, axis="x")
    legend_outside(a1, fontsize=7)
    n = len(names)
    grid = np.full((n, n), np.nan)
    for i in range(n):
        for j in range(i + 1, n):
            grid[j, i] = eff["holds"][f"{names[i]} x {names[j]}"]
    lim = max(0.25, float(np.nanmax(np.abs(grid)))) if n > 1 else 1.0
    im = a2.imshow(grid, cmap="coolwarm", vmin=-lim, vmax=lim)
    for i in range(n):
        for j in range(i + 1, n):
            a2.text(i, j, f"{grid[j, i]:+.2f}", ha="center", va="center", fontsize=6)
    a2.set_xticks(range(n), names, rotation=60, ha="right", fontsize=7)
    a2.set_yticks(range(n), names, fontsize=7)
    a2.set_title("two-way interactions on the claims that hold", fontsize=9)
    fig.colorbar(im, ax=a2, shrink=0.7)
    fig.suptitle(f"{study.name}: screening of {len(screening)} readings, seeds {study.seed}.."
                 f"{study.seed + study.runs - 1}", fontsize=10)  # fmt: skip
    fig.tight_layout()
    paths = save_figure(fig, out, "effects")
    plt.close(fig)
    return paths


def plot_beyond(rows: list[dict[str, Any]], out: Path, name: str) -> list[Path]:
    """Per scene and case: share converged (ORCA: reached every goal), trials to
    convergence and steps, with 95% intervals; PNG and SVG."""
    plt = pyplot()

    scenes = list(dict.fromkeys(r["scene"] for r in rows))
    cases = list(dict.fromkeys(r["case"] for r in rows))
    fig, axes = plt.subplots(3, 1, figsize=(max(8, 1.5 * len(scenes)), 10), sharex=True)
    width = 0.8 / len(cases)
    x = np.arange(len(scenes))
    for k, case in enumerate(cases):
        color = CASE_STYLE.get(case, ("black", "x"))[0]
        for ax, key in zip(axes, ("rate", "trials", "steps"), strict=True):
            vals, lo, hi = [], [], []
            for sc in scenes:
                r = next((r for r in rows if r["scene"] == sc and r["case"] == case), None)
                v = None if r is None else r[key]
                vals.append(np.nan if v is None else v)
                low = None if r is None else r[f"{key}_low" if key != "rate" else "rate_low"]
                high = None if r is None else r[f"{key}_high" if key != "rate" else "rate_high"]
                # an interval's ends can round to just inside the mean (all values equal)
                lo.append(np.nan if low is None or v is None else max(0.0, v - low))
                hi.append(np.nan if high is None or v is None else max(0.0, high - v))
            ax.bar(x + (k - (len(cases) - 1) / 2) * width, vals, width, color=color,
                   yerr=[lo, hi], capsize=2, label=f"case {case}")  # fmt: skip
    axes[0].set_ylabel("share converged\n(ORCA: reached every goal)")
    axes[0].set_ylim(0, 1.05)
    axes[1].set_ylabel("trials to convergence")
    if any(r["steps"] for r in rows):  # a log scale needs a positive value to show
        axes[2].set_ylabel("steps per trial at convergence\n(log scale)")
        axes[2].set_yscale("log")
        plain_log_ticks(axes[2].yaxis)
    else:
        axes[2].set_ylabel("steps per trial at convergence\n(no run converged)")
    axes[2].set_xticks(x, scenes, rotation=20, ha="right", fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3, axis="y")
    legend_outside(axes[0])
    fig.suptitle(f"{name}: means and 95% intervals (rates: Wilson; means: bootstrap)",
                 fontsize=10)  # fmt: skip
    fig.tight_layout()
    paths = save_figure(fig, out, name)
    plt.close(fig)
    return paths


def plot_replication(held: list[dict[str, Any]], out: Path, name: str) -> list[Path]:
    """The replication probability of each of the paper's statements per held-out reading
    and seed set (bars; docs/readings.md); PNG and SVG."""
    plt = pyplot()

    from ..experiments.analysis.replication import STATEMENTS

    names = list(STATEMENTS)
    bars = [(h["label"], seed, v) for h in held for seed, v in h["sets"].items()]
    fig, ax = plt.subplots(figsize=(max(8.0, 0.9 * len(names) + 0.25 * len(bars)), 4.6))
    width = 0.8 / max(1, len(bars))
    x = np.arange(len(names))
    for k, (label, seed, v) in enumerate(bars):
        ys = [np.nan if v[n] is None else v[n] for n in names]
        short = label if len(label) <= 60 else label[:57] + "..."
        ax.bar(x + (k - (len(bars) - 1) / 2) * width, ys, width,
               label=f"{short} (seeds from {seed}): score {v['score']:.2f}")  # fmt: skip
    ax.axhline(0.5, color="grey", lw=0.8, ls=":")
    ax.set_xticks(x, names, rotation=90, fontsize=8)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("replication probability\n(share of 4-run experiments)")
    ax.set_title(f"{name}: how likely the paper's 4-run experiment shows each statement",
                 fontsize=10)  # fmt: skip
    ax.grid(alpha=0.3, axis="y")
    legend_outside(ax, fontsize=7)
    fig.tight_layout()
    paths = save_figure(fig, out, f"{name}-replication")
    plt.close(fig)
    return paths


def plot_channel(points: dict[tuple, tuple], scenes: list[str], losses: list, delays: list,
                 cases: list[str], out: Path, name: str) -> list[Path]:  # fmt: skip
    """Greedy success against the channel's loss, a panel per scene (rows) and delay
    (columns), a line per case with its 95% interval: ``points`` maps (scene, loss,
    delay, case) to (mean, low, high) (None where not measured); PNG and SVG."""
    plt = pyplot()
    size = (3.2 * len(delays) + 1.5, 2.6 * len(scenes) + 1.2)
    fig, axes = plt.subplots(len(scenes), len(delays), squeeze=False, sharex=True, sharey=True,
                             figsize=size)  # fmt: skip
    x = np.arange(len(losses))
    for r, scene in enumerate(scenes):
        for c, delay in enumerate(delays):
            ax = axes[r, c]
            for k, case in enumerate(cases):
                color, marker = CASE_STYLE.get(case, ("black", "x"))
                vals = [points.get((scene, loss, delay, case)) for loss in losses]
                mean = np.array([np.nan if v is None or v[0] is None else v[0] for v in vals])
                lo = np.array([np.nan if v is None or v[1] is None else v[1] for v in vals])
                hi = np.array([np.nan if v is None or v[2] is None else v[2] for v in vals])
                shift = (k - (len(cases) - 1) / 2) * 0.06
                err = [np.maximum(0, mean - lo), np.maximum(0, hi - mean)]
                ax.errorbar(x + shift, mean, yerr=err,
                            color=color, marker=marker, ms=4, lw=1.2, capsize=2,
                            label=f"case {case}")  # fmt: skip
            ax.set_ylim(-0.03, 1.03)
            ax.set_xticks(x, [f"{v:g}" for v in losses])
            ax.grid(alpha=0.3)
            if r == 0:
                ax.set_title(f"delay {delay:g} cycles", fontsize=9)
            if c == 0:
                ax.set_ylabel(f"{scene}\ngreedy success", fontsize=8)
            if r == len(scenes) - 1:
                ax.set_xlabel("channel.loss", fontsize=8)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=len(cases), fontsize=8, frameon=False,
               bbox_to_anchor=(0.5, 0.0))  # fmt: skip
    fig.suptitle(f"{name}: greedy success (mean over runs, 95% bootstrap interval) against "
                 "loss and delay", fontsize=10)  # fmt: skip
    fig.tight_layout(rect=(0, 0.05, 1, 0.97))
    paths = save_figure(fig, out, f"{name}-success")
    plt.close(fig)
    return paths


def plot_learning_curves(lines: dict, name: str, learners: list[str], cases: list[str],
                         window: int, out: Path) -> list[Path]:  # fmt: skip
    """A study's learning curves, against frames and against wall time (a figure each):
    ``lines`` maps (scene, learner, case) to the curve's ``frames``, ``seconds`` and
    ``share`` (of goal trials in windows of ``window``); a panel per scene, a colour per
    learner, a line style per case."""
    plt = pyplot()
    from matplotlib.ticker import EngFormatter, MaxNLocator

    scenes = list(dict.fromkeys(k[0] for k in lines)) or ["(no runs)"]
    colours = dict(zip(learners, plt.rcParams["axes.prop_cycle"].by_key()["color"],
                       strict=False))  # fmt: skip
    # a line style per case, with a marker from the fifth case on (four named dashes)
    dashes = [(d, m) for m in ("", "o", "s", "^") for d in ("-", "--", ":", "-.")]
    styles = {case: dashes[k % len(dashes)] for k, case in enumerate(cases)}
    files = []
    for x, label, stem in (("frames", "frames (robot-steps)", "curves-frames"),
                           ("seconds", "wall time of learning", "curves-time")):  # fmt: skip
        cols = min(3, len(scenes))
        rows = math.ceil(len(scenes) / cols)
        fig, axes = plt.subplots(rows, cols, figsize=(3.6 * cols + 2.4, 2.8 * rows),
                                 squeeze=False)  # fmt: skip
        for j, scene in enumerate(scenes):
            ax = axes[j // cols, j % cols]
            for (sc, learner, case), c in lines.items():
                if sc == scene:
                    dash, marker = styles.get(case, ("-", ""))
                    ax.plot(c[x], c["share"], color=colours.get(learner), linestyle=dash,
                            marker=marker or None, markevery=0.1, markersize=3,
                            label=f"{learner}, case {case}")  # fmt: skip
            ax.set_title(scene, fontsize=8)
            ax.set_ylim(-0.02, 1.02)
            ax.grid(alpha=0.3)
            ax.tick_params(labelsize=7)
            ax.xaxis.set_major_locator(MaxNLocator(4))
            # seconds with their unit (80 ms, 1.2 s), so that "m" is not read as minutes
            ax.xaxis.set_major_formatter(EngFormatter(unit="s" if x == "seconds" else "",
                                                      sep=""))  # fmt: skip
            if j // cols == rows - 1 or j + cols >= len(scenes):
                ax.set_xlabel(label, fontsize=8)
            if j % cols == 0:
                ax.set_ylabel(f"share of goal trials\n(windows of {window})", fontsize=8)
        for j in range(len(scenes), rows * cols):
            axes[j // cols, j % cols].set_visible(False)
        seen = {}  # every learner and case of any panel, once
        for ax in axes.flat:
            for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
                seen.setdefault(lab, h)
        handles, labels = list(seen.values()), list(seen)
        if handles:
            legend_outside(axes[0, cols - 1], handles, labels)
        fig.suptitle(f"{name}: learning curves against {label} (mean over runs; "
                     "a run that stopped holds its last share)", fontsize=9)  # fmt: skip
        fig.tight_layout()
        try:
            files += save_figure(fig, out, f"{name}-{stem}")
        finally:
            plt.close(fig)
    return files

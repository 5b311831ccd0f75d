"""Plots of what the robots learned: learning curves and communication of one run, and
the converged trajectories of the three cases side by side at one width."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..model.loop.spaces import n_headings
from ..model.words import MOVE_NAMES, OUTCOMES
from .draw import legend_outside, pyplot, save_figure

OUTCOME_COLORS = {"goal": "tab:green", "robot_collision": "tab:red",
                  "wall_collision": "tab:gray", "timeout": "tab:orange"}  # fmt: skip


def _pyplot():
    plt = pyplot()

    return plt


def block_means(values: np.ndarray, block: int) -> tuple[np.ndarray, np.ndarray]:
    """Means over consecutive blocks of ``block`` trials; x = the last trial of each block."""
    n = len(values) // block * block
    if n == 0:
        return np.array([len(values)]), np.array([values.mean()]) if len(values) else np.zeros(1)
    means = values[:n].reshape(-1, block).mean(axis=1)
    return np.arange(block, n + 1, block), means


def run_title(run_row: dict, seed: int) -> str:
    return (f"{run_row['world']}, width {run_row['width']:g} mm, case {run_row['case_name']}, "
            f"rule {run_row['rule']}, seed {seed}")  # fmt: skip


def learning_curves(records: dict[str, np.ndarray], title: str, out: Path,
                    block: int | None = None) -> list[Path]:  # fmt: skip
    """Share of each outcome, trial length and requests per trial, per block of trials."""
    plt = _pyplot()
    n = len(records["outcome"])
    block = block or max(1, n // 100)
    fig, axes = plt.subplots(3, 1, figsize=(8, 8.5), sharex=True)
    for code, name in enumerate(OUTCOMES):
        x, y = block_means((records["outcome"] == code).astype(float), block)
        axes[0].plot(x, y, label=name.replace("_", " "), color=OUTCOME_COLORS[name])
    axes[0].set_ylabel(f"share of trials\n(blocks of {block})")
    axes[0].set_ylim(-0.03, 1.03)
    legend_outside(axes[0])
    x, y = block_means(records["steps"].astype(float), block)
    axes[1].plot(x, y, color="black")
    axes[1].set_ylabel("steps per trial")
    robots = sorted({k.rsplit("_", 1)[1] for k in records if k.startswith("requests_sent_")})

    def total(kind: str) -> np.ndarray:
        return sum(records[f"requests_{kind}_{i}"].astype(float) for i in robots)

    counts = ((total("sent"), "requests sent (speech decisions)", "tab:purple"),
              (total("accepted"), "decisions that obeyed a standing request", "tab:green"),
              (total("refused"), "decisions that refused one", "tab:red"))  # fmt: skip
    for vals, label, color in counts:
        x, y = block_means(vals, block)
        axes[2].plot(x, y, label=label, color=color)
    axes[2].set_ylabel(f"per trial\n(all {len(robots)} robots)")
    axes[2].set_xlabel("trial")
    legend_outside(axes[2])
    for ax in axes:
        ax.grid(alpha=0.3)
    axes[0].set_title(f"Learning: {title}", fontsize=10)
    fig.tight_layout()
    paths = save_figure(fig, out, "learning")
    plt.close(fig)
    return paths


def request_types(types: dict[str, dict[str, int]], title: str, out: Path) -> list[Path]:
    """Requests sent per requested move, and the share of those seen that were accepted."""
    plt = _pyplot()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.6))
    x = np.arange(len(MOVE_NAMES))
    sent = [types[m]["sent"] for m in MOVE_NAMES]
    seen = [types[m]["seen"] for m in MOVE_NAMES]
    acc = [types[m]["accepted"] for m in MOVE_NAMES]
    a1.bar(x, sent, color="tab:purple")
    a1.set_xticks(x, MOVE_NAMES)
    a1.set_ylabel("requests sent (whole run)")
    rate = [a / s if s else np.nan for a, s in zip(acc, seen, strict=True)]
    a2.bar(x, rate, color="tab:green")
    a2.set_xticks(x, MOVE_NAMES)
    a2.set_ylim(0, 1)
    a2.set_ylabel("accepted / seen at a decision")
    for ax in (a1, a2):
        ax.set_xlabel("requested move")
        ax.grid(alpha=0.3, axis="y")
    fig.suptitle(f"Requests by type: {title}", fontsize=10)
    fig.tight_layout()
    paths = save_figure(fig, out, "requests")
    plt.close(fig)
    return paths


def _shared_tail(notes: list[str]) -> str:
    """The end every note shares from its "; " on ("; settings changed: ...)"), or ""."""
    if len(notes) < 2:
        return ""
    tails = {n[n.find("; ") :] if "; " in n else "" for n in notes}
    return tails.pop() if len(tails) == 1 else ""


def _world(rep):
    """The map a replay was played in (its run's stored scenario), else its settings'."""
    return rep.world if rep.world is not None else rep.settings.build_world()


def trajectories_side_by_side(replays: dict[str, object], out: Path, stem: str,
                              notes: dict[str, str] | None = None) -> list[Path]:  # fmt: skip
    """One panel per case: the world and every robot's path in a replayed trial, one
    legend for all beside the panels; ``notes[case]`` (which stored run it is) is printed
    under the panel's title, the part every note shares ("settings changed: ...") once,
    under the figure's. Panels of a map wider than high are stacked, others side by
    side."""
    notes = notes or {}
    from .animate import channel_of, requests_at, robot_views
    from .draw import SIDE, Scene, legend_handles

    plt = _pyplot()
    cases = list(replays)
    present = [r for r in replays.values() if r is not None]
    if not present:
        raise ValueError("no converged run to draw at this width")
    first = present[0]
    w, h = _world(first).size
    stacked = w > 1.5 * h
    rows, cols = (len(cases), 1) if stacked else (1, len(cases))
    panel = (6.0, max(1.6, 6.0 * h / w) + 0.9) if stacked else (4.5, max(3.0, 4.5 * h / w + 1.2))
    size = (panel[0] * cols + SIDE, panel[1] * rows + 0.6)
    fig, axes = plt.subplots(rows, cols, squeeze=False, figsize=size)
    shared = _shared_tail(list(notes.values()))
    for ax, case in zip(axes.flat, cases, strict=True):
        rep = replays[case]
        if rep is None:
            ax.set_title(f"case {case}: no converged run", fontsize=9)
            ax.axis("off")
            continue
        s = rep.settings
        world = _world(rep)
        title = f"case {case}, seed {rep.seed}, trial {rep.trial}: {rep.steps} steps"
        if case in notes:  # "run 3 (sweep sim1, seed 1" and the shared rest above
            which = notes[case].removesuffix(shared).rstrip("; ")
            which = which + ")" if which.count("(") > which.count(")") else which
            title = f"case {case}: {which}, trial {rep.trial}: {rep.steps} steps"
        scene = Scene(ax, world, s, title=title, legend=False)
        t = rep.steps
        delay, symbols = channel_of(s)
        scene.update(robot_views(rep.trajectory, t, n_headings(s)),
                     requests_at(rep.trajectory, t, delay, symbols), "")  # fmt: skip
    s = first.settings
    head = f"Converged trajectories: {s.world.name}, width {s.world.width:g} mm"
    fig.suptitle(head + (f"\n{shared.strip('; ()')}" if shared else ""), fontsize=10)
    fig.tight_layout(rect=(0, 0, 1 - SIDE / fig.get_size_inches()[0], 1))
    right = max(a.get_position().x1 for a in axes.flat)
    top = max(a.get_position().y1 for a in axes.flat)
    fig.legend(handles=legend_handles(_world(first).robots), fontsize=7, loc="upper left",
               bbox_to_anchor=(right + 0.01, top), frameon=False)  # fmt: skip
    paths = save_figure(fig, out, stem)
    plt.close(fig)
    return paths

"""The forest plot of confirmed hypotheses: each hypothesis's effect with its 95%
interval, grouped by study, confirmed ones filled and the others hollow, on one axis per
kind of effect (a difference of two rates against 0; a probability against 0.5)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .draw import pyplot, save_figure

#: Each kind of effect: its axis label, its reference line and its range.
KINDS = {
    "difference": ("difference of the rates of solving runs, case minus the other [95%]",
                   0.0, (-1.05, 1.05)),
    "probability": ("probability that the paper's 4-run experiment shows it [95%]",
                    0.5, (-0.02, 1.02)),
}  # fmt: skip


#: How each strength is drawn: (colour, marker face, legend text).
STYLES = {
    "robust": ("tab:blue", "tab:blue", "confirmed (Holm p <= alpha; again >= the power)"),
    "weak": ("tab:cyan", "white", "confirmed weakly (again below the power): a lead"),
    "no": ("0.55", "white", "not confirmed"),
}


def plot_forest(groups: list[tuple[str, list[dict[str, Any]]]], out: Path, stem: str,
                title: str) -> list[Path]:  # fmt: skip
    """``out/stem.png`` and ``.svg``: every row of every group on its kind's axis.

    A group is (its heading, its rows); a row has ``label``, ``kind`` (a key of
    :data:`KINDS`), ``effect``, ``low``, ``high`` and ``strength`` (a key of
    :data:`STYLES`). Rows are drawn top to
    bottom in the order given, a group's heading above its rows."""
    plt = pyplot()
    kinds = [k for k in KINDS if any(r["kind"] == k for _, rows in groups for r in rows)]
    if not kinds:
        raise ValueError("no hypothesis to draw")
    lines = {k: _lines(groups, k) for k in kinds}
    heights = [max(2.0, 0.24 * len(lines[k]) + 0.9) for k in kinds]
    fig, axes = plt.subplots(len(kinds), 1, figsize=(11, sum(heights)), squeeze=False,
                             gridspec_kw={"height_ratios": heights})  # fmt: skip
    for ax, kind in zip(axes[:, 0], kinds, strict=True):
        _panel(ax, kind, lines[kind])
    shown = {r["strength"] for _, rows in groups for r in rows}
    handles = [plt.Line2D([], [], marker="o", color=c, mfc=face, ls="-", label=text)
               for key, (c, face, text) in STYLES.items() if key in shown]  # fmt: skip
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), fontsize=9, frameon=False,
               bbox_to_anchor=(0.5, -0.01))  # fmt: skip
    fig.suptitle(title, fontsize=11)
    fig.tight_layout(rect=(0, 0.03, 1, 0.97))
    try:
        return save_figure(fig, out, stem)
    finally:
        plt.close(fig)


def _lines(groups, kind: str) -> list[tuple[str, dict[str, Any] | None]]:
    """The panel's lines top to bottom: a heading (row None), then its rows."""
    out: list[tuple[str, dict[str, Any] | None]] = []
    for heading, rows in groups:
        mine = [r for r in rows if r["kind"] == kind]
        if mine:
            out.append((heading, None))
            out += [(r["label"], r) for r in mine]
    return out


def _panel(ax, kind: str, lines) -> None:
    label, reference, span = KINDS[kind]
    n = len(lines)
    ticks, names = [], []
    for i, (text, row) in enumerate(lines):
        y = n - 1 - i
        if row is None:
            ax.text(span[0], y, text, fontsize=9, fontweight="bold", va="center", ha="left")
            continue
        ticks.append(y)
        names.append(text)
        color, face, _ = STYLES[row["strength"]]
        ax.plot([row["low"], row["high"]], [y, y], color=color, lw=1.6)
        ax.plot([row["effect"]], [y], "o", color=color, mfc=face, ms=5)
    ax.axvline(reference, color="0.3", lw=0.8, ls="--")
    ax.set_xlim(*span)
    ax.set_ylim(-0.7, n - 0.3)
    ax.set_yticks(ticks, names, fontsize=8)
    ax.set_xlabel(label, fontsize=9)
    ax.grid(axis="x", color="0.9")

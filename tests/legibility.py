"""What a reader of a figure must be able to read: the extents of its texts and legends
(from matplotlib's own renderer) against its data points and against each other."""

from __future__ import annotations

import itertools

import numpy as np
from matplotlib.colors import to_rgba_array


def _visible_text(t) -> bool:
    return t.get_visible() and bool(t.get_text().strip())


def _drawn_ticks(labels, limits, k: int) -> list:
    """The tick labels within the view (matplotlib keeps others, undrawn)."""
    lo, hi = sorted(limits)
    return [
        t
        for t in labels
        if lo - 1e-9 * abs(hi - lo) <= t.get_position()[k] <= hi + 1e-9 * abs(hi - lo)
    ]


def _boxes(fig, renderer):
    """(name, display bbox) of every legend and every text placed in axes or figure
    coordinates (titles, labels, tick labels, running text); texts placed in data
    coordinates (labels on the map itself) are data."""
    out = []
    for k, leg in enumerate([*fig.legends, *(a.get_legend() for a in fig.axes)]):
        if leg is not None and leg.get_visible():
            out.append((f"legend {k}", leg.get_window_extent(renderer)))
    texts = list(fig.texts)  # the suptitle among them
    for ax in fig.axes:
        texts += [ax.title, ax._left_title, ax._right_title, ax.xaxis.label, ax.yaxis.label]
        texts += [t for t in ax.texts if t.get_transform() != ax.transData]
        texts += _drawn_ticks(ax.get_xticklabels(), ax.get_xlim(), 0)
        texts += _drawn_ticks(ax.get_yticklabels(), ax.get_ylim(), 1)
    for t in dict.fromkeys(texts):
        if _visible_text(t):
            out.append((f"text {t.get_text()[:30]!r}", t.get_window_extent(renderer)))
    return out


def _points(fig) -> np.ndarray:
    """Display coordinates of every data point (line vertices, markers, scatter)."""
    pts = []
    for ax in fig.axes:
        for line in ax.lines:
            if not line.get_visible():
                continue
            xy = np.asarray(line.get_xydata(), dtype=float)
            if len(xy):
                xy = line.get_transform().transform(xy[np.isfinite(xy).all(axis=1)])
                if line.get_clip_on():  # a point outside its axes is not drawn
                    b = ax.bbox
                    xy = xy[(xy[:, 0] >= b.x0) & (xy[:, 0] <= b.x1) & (xy[:, 1] >= b.y0)
                            & (xy[:, 1] <= b.y1)]  # fmt: skip
                pts.append(xy)
        for bars in ax.containers:  # a bar's top and its middle
            for patch in getattr(bars, "patches", []):
                x0, y0, x1, y1 = patch.get_bbox().extents
                if np.isfinite([x0, y0, x1, y1]).all() and (x1 - x0) * (y1 - y0) != 0:
                    xy = [((x0 + x1) / 2, y1), ((x0 + x1) / 2, (y0 + y1) / 2)]
                    pts.append(ax.transData.transform(xy))
        for coll in ax.collections:
            off = np.asarray(coll.get_offsets(), dtype=float)
            if len(off) and coll.get_visible():
                off = off[np.isfinite(off).all(axis=1)]
                pts.append(coll.get_offset_transform().transform(off))
    return np.concatenate(pts) if pts else np.zeros((0, 2))


def problems(fig, inside_figure: bool = False) -> list[str]:
    """Every legend or text that covers a data point or another legend or text (and,
    with ``inside_figure``, every one that reaches past the figure's edge: a frame of
    an animation is saved as it is, not cropped to its contents)."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    boxes = _boxes(fig, renderer)
    pts = _points(fig)
    found = []
    for name, b in boxes:
        if len(pts):
            inside = ((pts[:, 0] > b.x0) & (pts[:, 0] < b.x1) & (pts[:, 1] > b.y0)
                      & (pts[:, 1] < b.y1))  # fmt: skip
            if inside.any():
                found.append(f"{name} covers {int(inside.sum())} data points")
        if inside_figure and (b.x0 < 0 or b.y0 < 0 or b.x1 > fig.bbox.x1 or b.y1 > fig.bbox.y1):
            found.append(f"{name} reaches past the figure's edge")
    for i, (n1, b1) in enumerate(boxes):
        for n2, b2 in boxes[i + 1 :]:
            w = min(b1.x1, b2.x1) - max(b1.x0, b2.x0)
            h = min(b1.y1, b2.y1) - max(b1.y0, b2.y0)
            if w > 0.5 and h > 0.5:
                found.append(f"{n1} overlaps {n2}")
    found += _ticks_run_together(fig, renderer)
    found += _legend_entries_alike(fig)
    found += _open_markers_on_markers(fig)
    found += _markup_in_ticks(fig)
    found += _counts_below_zero(fig)
    found += _unlabelled_ticks(fig)
    return found


def _markup_in_ticks(fig) -> list[str]:
    """A tick label that shows mathtext markup (``$\\mathdefault{10^{3}}$``) as text."""
    found = []
    for ax in fig.axes:
        for t in [*ax.get_xticklabels(), *ax.get_yticklabels()]:
            if _visible_text(t) and ("$" in t.get_text() or "\\" in t.get_text()):
                found.append(f"tick label {t.get_text()[:30]!r} shows its markup")
    return found


#: Axis labels of quantities that are never below 0.
COUNTS = ("trials", "steps", "runs")


def _counts_below_zero(fig) -> list[str]:
    """An axis of trials, steps or runs whose view reaches below 0 by more than its
    margin, or with a marker drawn below 0 (a mark that reads as a negative count)."""
    found = []
    for ax in fig.axes:
        label = ax.get_ylabel()
        if not any(w in label for w in COUNTS) or ax.get_yscale() != "linear":
            continue
        lo, hi = ax.get_ylim()
        if lo < -0.06 * (hi - lo):
            found.append(f"the axis {label!r} reaches down to {lo:.0f}")
        for line in ax.lines:
            if line.get_transform() != ax.transData:
                continue
            y = np.asarray(line.get_ydata(), dtype=float)
            if (y[np.isfinite(y)] < 0).any():
                found.append(f"{line.get_label()!r} has a point below 0 on {label!r}")
    return found


def _unlabelled_ticks(fig) -> list[str]:
    """A tick set at a value (the widths of a sweep) whose label is hidden (matplotlib's
    get_xticklabels() leaves hidden labels out: the ticks' own labels are read)."""
    found = []
    for ax in fig.axes:
        labels = [t.label1 for t in ax.xaxis.get_major_ticks()]
        for t in _drawn_ticks(labels, ax.get_xlim(), 0):
            if t.get_text() and not t.get_visible() and ax.xaxis.get_tick_params().get(
                    "labelbottom", True):  # fmt: skip
                found.append(f"the tick at {t.get_text()} has no label shown")
    return found


#: Markers closer than this (pixels) sit on each other.
MARKER_GAP = 3.0


def _open_markers_on_markers(fig) -> list[str]:
    """An open marker (no face: a point not drawn, say) on a marker of another series."""
    found = []
    for ax in fig.axes:
        series = []
        for line in ax.lines:
            if not line.get_visible() or line.get_marker() in (None, "", " ", "None"):
                continue
            xy = np.asarray(line.get_xydata(), dtype=float)
            xy = xy[np.isfinite(xy).all(axis=1)]
            if len(xy):
                open_ = str(line.get_markerfacecolor()).lower() == "none"
                series.append((line, open_, line.get_transform().transform(xy)))
        for a, open_a, pa in series:
            if not open_a:
                continue
            for b, _, pb in series:
                if b is a:
                    continue
                d = np.hypot(pa[:, None, 0] - pb[None, :, 0], pa[:, None, 1] - pb[None, :, 1])
                if (d < MARKER_GAP).any():
                    found.append(f"open markers of {a.get_label()!r} sit on markers of "
                                 f"{b.get_label()!r}")  # fmt: skip
    return found


def _style(handle) -> tuple:
    """What tells a legend entry apart: colours, alpha, line width and style, marker,
    hatch."""
    get = lambda name: getattr(handle, f"get_{name}", lambda: None)()  # noqa: E731
    colours = []
    for name in ("color", "facecolor", "edgecolor", "markerfacecolor", "markeredgecolor"):
        v = get(name)
        try:
            colours.append(tuple(np.round(np.asarray(to_rgba_array(v), float), 3).ravel()))
        except (ValueError, TypeError):
            colours.append(None)
    width = get("linewidth")
    return (
        *colours,
        get("alpha"),
        None if width is None else round(float(width), 2),
        get("linestyle"),
        get("marker"),
        get("hatch"),
    )


def _legend_entries_alike(fig) -> list[str]:
    """Two entries of one legend with different labels drawn identically."""
    found = []
    for legend in [a.get_legend() for a in fig.axes] + list(fig.legends):
        if legend is None:
            continue
        handles = getattr(legend, "legend_handles", None) or legend.legendHandles
        labels = [t.get_text() for t in legend.get_texts()]
        seen: dict[tuple, str] = {}
        for h, label in zip(handles, labels, strict=False):
            key = _style(h)
            if key in seen and seen[key] != label:
                found.append(f"legend entries {seen[key]!r} and {label!r} are drawn alike")
            seen.setdefault(key, label)
    return found


#: The least gap between two neighbouring tick labels of an axis, pixels: closer, they
#: read as one number ("8009001000").
TICK_GAP = 3.0


def _ticks_run_together(fig, renderer) -> list[str]:
    """Neighbouring tick labels of one axis with less than :data:`TICK_GAP` between
    them, along the axis."""
    found = []
    for ax in fig.axes:
        for labels, lim, k in ((ax.get_xticklabels(), ax.get_xlim(), 0),
                               (ax.get_yticklabels(), ax.get_ylim(), 1)):  # fmt: skip
            shown = [t for t in _drawn_ticks(labels, lim, k) if _visible_text(t)]
            boxes = [(t.get_window_extent(renderer), t.get_text()) for t in shown]
            boxes.sort(key=lambda b: (b[0].x0, b[0].y0)[k])
            for (b1, t1), (b2, t2) in itertools.pairwise(boxes):
                gap = b2.x0 - b1.x1 if k == 0 else b2.y0 - b1.y1
                if gap < TICK_GAP:
                    found.append(f"tick labels {t1!r} and {t2!r} run together ({gap:.1f} px)")
    return found

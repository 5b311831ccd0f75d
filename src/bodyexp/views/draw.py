"""Drawing the world and the robots with matplotlib: one scene for every picture.

The environment's ``render``, the animations and the trajectory plots all draw with
:class:`Scene`, to scale, in mm. The legend and the running text stand beside the map,
never over its walls.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..model.config import Settings
from ..model.files import one_line, safe_name, write_whole
from ..model.words import MOVE_NAMES
from ..model.world.world import World


def pyplot():
    """matplotlib's pyplot on the Agg backend (files, no screen), with mathtext off: names
    from scenarios, studies and databases are drawn as the text they are, a ``$`` as a
    dollar sign, never parsed."""
    import matplotlib

    matplotlib.use("Agg")
    matplotlib.rcParams["text.parse_math"] = False
    import matplotlib.pyplot as plt

    return plt


#: One colour per robot (matplotlib's tab10 cycle; more robots repeat it).
ROBOT_COLORS = ("tab:red", "tab:blue", "tab:green", "tab:orange", "tab:purple", "tab:brown",
                "tab:pink", "tab:olive", "tab:cyan", "tab:gray")  # fmt: skip
#: Width, in inches, of the space right of the map for the legend and the text.
SIDE = 2.6
#: Where a request's words are drawn: above every other artist of the map.
LABEL_ZORDER = 6


def robot_color(i: int) -> str:
    return ROBOT_COLORS[i % len(ROBOT_COLORS)]


@dataclass
class RobotView:
    """What is drawn of one robot in one frame."""

    x: float
    y: float
    heading: float  # degrees
    speed: float
    trail: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    active: bool = True


#: The receiver of a request that no robot hears (a scheme whose requests are heard
#: within a range, with no robot in it).
NOBODY = -2
_ANSWER_WORD = {None: "...", True: "accepted", False: "refused"}


@dataclass
class RequestView:
    """A request drawn from sender to receiver; ``accepted`` None = not answered yet. A
    request heard by several robots is one view per hearer."""

    sender: int
    move: int
    accepted: bool | None = None
    receiver: int = -1  # -1: the other robot of two; NOBODY: heard by no robot
    #: What the channel did with it: "" heard, "lost" (``channel.loss``), "underway" (not
    #: heard yet: ``channel.delay``).
    channel: str = ""
    #: A symbol (case F) rather than a request: ``move`` is the symbol said.
    symbol: bool = False


def figure_size(world: World, width: float = 6.0) -> tuple[float, float]:
    """A figure size for one scene: the map ``width`` inches wide, room beside it, and
    tall enough for the legend above the running text beside the map (both grow with the
    number of robots)."""
    w, h = world.size
    n = world.robots
    side = 0.17 * (n + len(legend_handles(0))) + 0.13 * (n + 3) + 0.5
    return width + SIDE, max(3.2, width * h / w + 1.0, side)


def leave_room(fig) -> None:
    """Make room right of the map for the legend and the text (see :data:`SIDE`)."""
    width = fig.get_size_inches()[0]
    fig.subplots_adjust(left=0.9 / width, right=1 - (SIDE + 0.1) / width, bottom=0.12,
                        top=0.86)  # fmt: skip


class Scene:
    """Artists for a world and its robots, updated frame by frame (:meth:`update`);
    :meth:`frame_rgba` renders a frame over a background drawn once, the same pixels as
    drawing the whole figure.

    Args:
        ax: the axes of the map.
        world, settings: what to draw.
        title: above the map.
        legend: draw the legend beside the map (right of ``ax``).
    """

    def __init__(self, ax, world: World, settings: Settings, title: str = "",
                 legend: bool = True):  # fmt: skip
        from matplotlib.legend import Legend
        from matplotlib.patches import Circle, Polygon, Rectangle
        from matplotlib.transforms import Bbox, TransformedBbox

        self.ax = ax
        self.world = world
        self.n = world.robots
        self.radius = settings.robot.diameter / 2
        w, h = world.size
        ax.add_patch(Rectangle((0, 0), w, h, fill=False, lw=1, ls=":", color="0.5"))
        for ax0, ay0, ax1, ay1 in world.segments:
            ax.plot([ax0, ax1], [ay0, ay1], color="black", lw=2, solid_capstyle="butt")
        for x0, y0, x1, y1 in world.blocks:
            ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color="0.35"))
        for poly in world.polygons:
            ax.add_patch(Polygon(poly, closed=True, color="0.35"))
        for i, (gx, gy) in enumerate(world.goals):
            c = robot_color(i)
            ax.plot(gx, gy, marker="x", ms=9, mew=2, color=c)
            ax.add_patch(Circle((gx, gy), settings.sensing.goal_tolerance, fill=False,
                                ls=":", color=c))  # fmt: skip
        pad = 0.04 * max(w, h)
        ax.set_xlim(-pad, w + pad)
        ax.set_ylim(-pad, h + pad)
        ax.set_aspect("equal")
        ax.set_axisbelow(True)  # the ticks under the map's patches: drawn once (frame_rgba)
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
        if title:
            ax.set_title(title, fontsize=8)
        self.bodies, self.sense, self.arrows, self.trails = [], [], [], []
        for i in range(self.n):
            c = robot_color(i)
            self.trails.append(ax.plot([], [], lw=1, color=c, alpha=0.6)[0])
            ring = Circle((0, 0), settings.sensing.wall_range, fill=False, ls="--", lw=0.6, color=c)
            self.sense.append(ax.add_patch(ring))
            self.bodies.append(ax.add_patch(Circle((0, 0), self.radius, color=c, alpha=0.8)))
            # drawn wherever its tip is, cut at the map's edge
            heading = ax.annotate("", xy=(0, 0), xytext=(0, 0), annotation_clip=False,
                                  arrowprops={"arrowstyle": "->", "lw": 1.5})  # fmt: skip
            heading.arrow_patch.set_clip_box(ax.bbox)
            self.arrows.append(heading)
        # one arrow per sender where a request has one addressee, one per other robot
        # where every robot in hearing may hear it
        from ..model.loop.spaces import scheme_of

        per_sender = self.n - 1 if scheme_of(settings).hearers in ("range", "all") else 1
        self.request_arrows, self.request_texts = [], []
        for i in range(self.n):
            self.request_arrows.append([
                ax.annotate(
                    "", xy=(0, 0), xytext=(0, 0), visible=False,
                    arrowprops={"arrowstyle": "-|>", "lw": 2, "color": robot_color(i),
                                "alpha": 0.7, "connectionstyle": "arc3,rad=0.25"},
                )
                for _ in range(max(per_sender, 1))
            ])  # fmt: skip
            # above the discs and trails, on a pale ground: a disc under the words does
            # not cross them
            self.request_texts.append(ax.text(
                0, 0, "", fontsize=7, ha="center", color=robot_color(i), zorder=LABEL_ZORDER,
                bbox={"boxstyle": "round,pad=0.15", "facecolor": "white", "edgecolor": "none",
                      "alpha": 0.8}))  # fmt: skip
        # beside the map: the legend at the top of the figure, the running text at its
        # bottom (placed on the figure: an equal-aspect map may be much lower than it)
        text = {"va": "bottom", "ha": "left", "fontsize": 7, "family": "monospace"}
        self._moving = [*self.trails, *self.sense, *self.bodies, *self.arrows,
                        *(a for arrows in self.request_arrows for a in arrows),
                        *self.request_texts]  # fmt: skip
        if legend:
            fig = ax.figure
            x = 1 - (SIDE - 0.05) / fig.get_size_inches()[0]
            # drawn after the legend (they never overlap: figure_size leaves room for both)
            self.info = fig.text(x, 0.02, "", zorder=Legend.zorder + 1, **text)
            fig.legend(handles=legend_handles(self.n), loc="upper left", bbox_to_anchor=(x, 0.98),
                       fontsize=7, borderaxespad=0, frameon=False)  # fmt: skip
            # what moves on the map stays left of the legend's column (the words of a
            # request may reach past the map's edge), so that the legend can be drawn once
            # under every frame (see frame_rgba)
            left = TransformedBbox(Bbox([[0, 0], [x, 1]]), fig.transFigure)
            for arrows, words in zip(self.request_arrows, self.request_texts, strict=True):
                for arrow in arrows:
                    arrow.arrow_patch.set_clip_box(left)
                words.set_clip_path(None)
                words.set_clip_box(left)
                words.set_clip_on(True)
        else:
            self.info = ax.text(1.03, 0.0, "", transform=ax.transAxes, clip_on=False, **text)
        self._moving.append(self.info)
        self._background = None

    def update(self, robots: list[RobotView], requests: list[RequestView] = (),
               text: str = "") -> None:  # fmt: skip
        """Move the artists to ``robots``; draw each standing request as an arrow from
        sender to each receiver (one, or every hearer where the scheme's requests are heard
        in range) with what it asks and the answers."""
        for i, r in enumerate(robots):
            self.bodies[i].center = (r.x, r.y)
            self.bodies[i].set_alpha(0.8 if r.active else 0.35)
            self.sense[i].center = (r.x, r.y)
            self.sense[i].set_visible(r.active)
            length = self.radius + 8 * r.speed
            h = np.radians(r.heading)
            self.arrows[i].xy = (r.x + length * np.cos(h), r.y + length * np.sin(h))
            self.arrows[i].set_position((r.x, r.y))
            self.trails[i].set_data(r.trail[:, 0], r.trail[:, 1]) if len(r.trail) else None
        for k in range(self.n):
            mine = [r for r in requests if r.sender == k][: len(self.request_arrows[k])]
            label = self.request_texts[k]
            to = [r.receiver if r.receiver != -1 else 1 - k for r in mine]
            heard = [(r, t) for r, t in zip(mine, to, strict=True) if 0 <= t < len(robots)]
            for m, arrow in enumerate(self.request_arrows[k]):
                arrow.set_visible(m < len(heard))
                if m < len(heard):
                    arrow.set_position((robots[k].x, robots[k].y))
                    arrow.xy = (robots[heard[m][1]].x, robots[heard[m][1]].y)
            label.set_text("")
            s = robots[k] if k < len(robots) else None
            offset = (1.4 if k % 2 == 0 else -1.9) * self.radius
            said = mine[0] if mine else None
            words = (f"symbol {said.move}" if said.symbol else f"please {MOVE_NAMES[said.move]}"
                     ) if said is not None else ""  # fmt: skip
            if said is not None and said.channel and s is not None:
                label.set_position((s.x, s.y + offset))
                label.set_text(f"{k}: {words} ({said.channel})")
            elif mine and s is not None and not heard and NOBODY in to:
                label.set_position((s.x, s.y + offset))
                label.set_text(f"{k}: {words} (heard by none)")
            elif said is not None and said.symbol and heard:
                t = robots[heard[0][1]]
                label.set_position(((s.x + t.x) / 2, (s.y + t.y) / 2 + offset))
                label.set_text(f"{k}\u2192{', '.join(str(to) for _, to in heard)}: {words}")
            elif len(heard) == 1:
                req, t = heard[0][0], robots[heard[0][1]]
                answer = {None: " ...", True: ": accepted", False: ": refused"}[req.accepted]
                label.set_position(((s.x + t.x) / 2, (s.y + t.y) / 2 + offset))
                label.set_text(f"{k}\u2192{heard[0][1]}: please {MOVE_NAMES[req.move]}{answer}")
            elif heard:
                t = robots[heard[0][1]]
                answers = ", ".join(f"{to} ({_ANSWER_WORD[r.accepted]})" for r, to in heard)
                label.set_position(((s.x + t.x) / 2, (s.y + t.y) / 2 + offset))
                label.set_text(f"{k}\u2192{answers}: please {MOVE_NAMES[heard[0][0].move]}")
        self.info.set_text(text)

    def frame_rgba(self) -> np.ndarray:
        """The figure as it stands, as the canvas's (height, width, 4) uint8 buffer (valid
        until the next frame): the same pixels as a whole draw of it, for a fraction of
        the time. What never changes (the axes, ticks, labels, what lies under every
        moving artist, the legend) is drawn once and restored under each frame; the moving
        artists and everything a whole draw puts above the first of them are drawn on it
        in a whole draw's order."""
        fig = self.ax.figure
        canvas = fig.canvas
        key = (canvas.get_width_height(), fig.dpi)
        if self._background is None or self._background[0] != key:
            above = self._drawn_above()
            for artist in above:
                artist.set_animated(True)  # a draw of the canvas leaves them out
            try:
                canvas.draw()
            finally:
                for artist in above:  # a later whole draw (savefig) draws them again
                    artist.set_animated(False)
            self._background = (key, canvas.copy_from_bbox(fig.bbox), above)
        _, background, above = self._background
        canvas.restore_region(background)
        renderer = canvas.get_renderer()
        for artist in above:
            artist.draw(renderer)
        return np.asarray(canvas.buffer_rgba())

    def _drawn_above(self) -> list:
        """The artists a whole draw of the map's axes draws from the first moving one on
        (matplotlib's order: by zorder, then by the order they were added), then the
        running text when it stands on the figure (drawn last there)."""
        from operator import attrgetter

        moving = {id(a) for a in self._moving}
        children = sorted((a for a in self.ax.get_children() if a is not self.ax.patch),
                          key=attrgetter("zorder"))  # fmt: skip
        first = next(i for i, a in enumerate(children) if id(a) in moving)
        above = children[first:]
        return above if self.info in above else [*above, self.info]


def legend_handles(n: int) -> list:
    """Proxy artists for every symbol a scene draws."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import FancyArrow, Patch

    handles = [Patch(color=robot_color(i), alpha=0.8, label=f"robot {i}") for i in range(n)]
    handles += [
        Line2D([], [], marker="x", ls="none", color="black", mew=2, label="its goal (same colour)"),
        Line2D([], [], ls=":", color="black", label="goal tolerance"),
        Line2D([], [], ls="--", lw=0.6, color="black", label="wall sensing range"),
        Line2D([], [], lw=1, color="black", alpha=0.6, label="path so far"),
        FancyArrow(0, 0, 1, 0, width=0.01, color="black", label="heading (length: speed)"),
        Line2D([], [], lw=2, color="black", marker=">", label="request, sender \u2192 receiver"),
        Line2D([], [], lw=2, color="black", label="wall"),
        Patch(color="0.35", label="solid wall"),
    ]  # fmt: skip
    return handles


def draw_scenario(settings: Settings, out: Path) -> Path:
    """A picture of the world of ``settings``: walls, every robot at its start with its
    heading, its goal; written to ``out`` (.png or .svg)."""
    plt = pyplot()

    world = settings.build_world()
    fig, ax = plt.subplots(figsize=figure_size(world))
    s = settings
    title = (f"scenario {world.name}: {world.robots} robots, bounds {world.size[0]:g} x "
             f"{world.size[1]:g} mm, width {s.world.width:g} mm")  # fmt: skip
    scene = Scene(ax, world, settings, title=title)
    robots = [RobotView(float(x), float(y), float(h), settings.robot.initial_speed)
              for (x, y), h in zip(world.starts, world.headings, strict=True)]  # fmt: skip
    lines = ["robot  start -> goal (mm), heading"]
    lines += [f"{i:>5}  ({x:g}, {y:g}) -> ({gx:g}, {gy:g}), {h:g}"
              for i, ((x, y), (gx, gy), h) in
              enumerate(zip(world.starts, world.goals, world.headings, strict=True))]  # fmt: skip
    scene.update(robots, [], "\n".join(lines))
    clean_texts(fig)
    leave_room(fig)
    try:
        return write_whole(out, lambda tmp: fig.savefig(tmp, dpi=110, bbox_inches="tight"))
    finally:
        plt.close(fig)


def clean_texts(fig) -> None:
    """Every text of the figure with its control characters drawn as their escapes
    (``\\x1b``): names from files and databases are drawn, never acted on or missing."""
    from matplotlib.text import Text

    for t in fig.findobj(Text):
        text = t.get_text()
        if not text.replace("\n", "").isprintable():
            t.set_text("\n".join(one_line(part) for part in text.split("\n")))


def save_figure(fig, out: Path, stem: str, dpi: int = 110) -> list[Path]:
    """``out/stem.png`` and ``out/stem.svg``, each written whole (:func:`write_whole`);
    returns the paths."""
    clean_texts(fig)
    stem = safe_name(stem)
    return [write_whole(out / f"{stem}.{ext}",
                        lambda tmp: fig.savefig(tmp, dpi=dpi, bbox_inches="tight"))
            for ext in ("png", "svg")]  # fmt: skip


#: The least gap between two shown tick labels of an axis, pixels (touching, "800" and
#: "900" read as one number).
LABEL_GAP = 4.0


def plain_log_ticks(axis) -> None:
    """A log axis's tick labels as plain numbers ("1000", "100"): the figures draw text
    as it is (``text.parse_math`` off), so matplotlib's ``$10^{3}$`` would show its
    markup."""
    from matplotlib.ticker import FuncFormatter, NullFormatter

    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_formatter(NullFormatter())


def _touching(ax, renderer) -> bool:
    boxes = [t.get_window_extent(renderer) for t in
             sorted(ax.get_xticklabels(), key=lambda t: t.get_position()[0])
             if t.get_text() and t.get_visible()]  # fmt: skip
    return any(b.x0 - a.x1 < LABEL_GAP for a, b in itertools.pairwise(boxes))


def spaced_labels(ax, rect=None) -> None:
    """Every x tick label of ``ax`` readable: turned upright where level ones would touch
    (at the figure's size as laid out; laid out again within ``rect``, as the caller
    laid it out), and only where even upright ones would, hidden one after another
    (every tick stays)."""
    clean_texts(ax.figure)
    ax.figure.canvas.draw()
    renderer = ax.figure.canvas.get_renderer()
    if _touching(ax, renderer):
        for label in ax.get_xticklabels():
            label.set_rotation(90)
        ax.figure.tight_layout(rect=rect)
        ax.figure.canvas.draw()
    shown = None
    for label in sorted(ax.get_xticklabels(), key=lambda t: t.get_position()[0]):
        if not label.get_text():
            continue
        box = label.get_window_extent(renderer)
        if shown is not None and box.x0 - shown.x1 < LABEL_GAP:
            label.set_visible(False)
        else:
            shown = box


def legend_outside(ax, *args, fontsize: float = 8, **kw):
    """The legend of ``ax`` right of it, top-aligned, where it covers no data."""
    return ax.legend(*args, fontsize=fontsize, loc="upper left", bbox_to_anchor=(1.01, 1),
                     borderaxespad=0, **kw)  # fmt: skip

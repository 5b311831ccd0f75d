"""Drawing the world and the robots with matplotlib: one scene for every picture.

The environment's ``render``, the animations and the trajectory plots all draw with
:class:`Scene`, to scale, in mm.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..model.config import Settings
from ..model.layout import MOVE_NAMES
from ..model.world import World

ROBOT_COLORS = ("tab:red", "tab:blue")


@dataclass
class RobotView:
    """What is drawn of one robot in one frame."""

    x: float
    y: float
    heading: float  # degrees
    speed: float
    trail: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    active: bool = True


@dataclass
class RequestView:
    """A request drawn from sender to receiver; ``accepted`` None = not answered yet."""

    sender: int
    move: int
    accepted: bool | None = None


class Scene:
    """Artists for a world and two robots, updated frame by frame."""

    def __init__(self, ax, world: World, settings: Settings, title: str = ""):
        from matplotlib.patches import Circle, Rectangle

        self.ax = ax
        self.world = world
        self.radius = settings.robot.diameter / 2
        w, h = world.size
        ax.add_patch(Rectangle((0, 0), w, h, fill=False, lw=2, color="black"))
        for x0, y0, x1, y1 in world.blocks:
            ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color="0.35"))
        for i, (gx, gy) in enumerate(world.goals):
            ax.plot(gx, gy, marker="x", ms=10, mew=2, color=ROBOT_COLORS[i])
            ax.add_patch(Circle((gx, gy), settings.sensing.goal_tolerance, fill=False,
                                ls=":", color=ROBOT_COLORS[i]))  # fmt: skip
        pad = 0.04 * max(w, h)
        ax.set_xlim(-pad, w + pad)
        ax.set_ylim(-pad, h + pad)
        ax.set_aspect("equal")
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
        if title:
            ax.set_title(title, fontsize=9)
        self.bodies, self.sense, self.arrows, self.trails = [], [], [], []
        for i in range(2):
            c = ROBOT_COLORS[i]
            self.trails.append(ax.plot([], [], lw=1, color=c, alpha=0.6)[0])
            ring = Circle((0, 0), settings.sensing.wall_range, fill=False, ls="--", lw=0.6, color=c)
            self.sense.append(ax.add_patch(ring))
            self.bodies.append(ax.add_patch(Circle((0, 0), self.radius, color=c, alpha=0.8)))
            self.arrows.append(ax.annotate("", xy=(0, 0), xytext=(0, 0),
                                           arrowprops={"arrowstyle": "->", "lw": 1.5}))  # fmt: skip
        self.request_arrows, self.request_texts = [], []
        for i in range(2):
            self.request_arrows.append(
                ax.annotate(
                    "",
                    xy=(0, 0),
                    xytext=(0, 0),
                    visible=False,
                    arrowprops={
                        "arrowstyle": "-|>",
                        "lw": 2,
                        "color": ROBOT_COLORS[i],
                        "alpha": 0.7,
                        "connectionstyle": f"arc3,rad={0.25 - 0.5 * i}",
                    },
                )
            )
            self.request_texts.append(ax.text(0, 0, "", fontsize=8, ha="center",
                                              color=ROBOT_COLORS[i]))  # fmt: skip
        self.info = ax.text(0.01, 0.99, "", transform=ax.transAxes, va="top", fontsize=8,
                            family="monospace")  # fmt: skip

    def update(self, robots: list[RobotView], requests: list[RequestView] = (),
               text: str = "") -> None:  # fmt: skip
        """Move the artists to ``robots``; draw each standing request (at most one per
        sender) as an arrow from sender to receiver with what it asks and its answer."""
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
        for k in range(2):
            req = next((r for r in requests if r.sender == k), None)
            arrow, label = self.request_arrows[k], self.request_texts[k]
            if req is None:
                arrow.set_visible(False)
                label.set_text("")
                continue
            s, t = robots[k], robots[1 - k]
            arrow.set_position((s.x, s.y))
            arrow.xy = (t.x, t.y)
            arrow.set_visible(True)
            answer = {None: " ...", True: ": accepted", False: ": refused"}[req.accepted]
            offset = (1.4 if k == 0 else -1.9) * self.radius
            label.set_position(((s.x + t.x) / 2, (s.y + t.y) / 2 + offset))
            label.set_text(f"robot {k}: please {MOVE_NAMES[req.move]}{answer}")
        self.info.set_text(text)


def save_figure(fig, out: Path, stem: str, dpi: int = 110) -> list[Path]:
    """``out/stem.png`` and ``out/stem.svg``, each written whole under a temporary name
    first; returns the paths."""
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for ext in ("png", "svg"):
        path = out / f"{stem}.{ext}"
        tmp = out / f".{stem}.tmp.{ext}"
        fig.savefig(tmp, dpi=dpi)
        tmp.replace(path)
        paths.append(path)
    return paths


def figure_rgb(fig) -> np.ndarray:
    """The figure as an (height, width, 3) uint8 array."""
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()

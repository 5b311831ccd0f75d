"""Animations of a replayed trial: the world to scale, every robot with heading, speed
and sensing range, goals, trails, and each request drawn from sender to receiver with
what it asked and whether it was accepted or refused; the legend and the running text
beside the map."""

from __future__ import annotations

import math
import textwrap
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..model.files import write_whole
from ..model.loop.spaces import n_headings
from ..model.runs.replay import Replay
from ..model.words import MOVE_NAMES
from .draw import (
    NOBODY,
    RequestView,
    RobotView,
    Scene,
    clean_texts,
    figure_size,
    leave_room,
    pyplot,
)

FORMATS = (".gif", ".mp4")


def robots_in(traj: dict[str, np.ndarray]) -> int:
    """Number of robots of a trajectory table."""
    return sum(1 for c in traj if c.startswith("x_"))


def requests_at(traj: dict[str, np.ndarray], t: int, delay: int = 0,
                symbols: bool = False) -> list[RequestView]:  # fmt: skip
    """The requests standing at step ``t`` and each one's answer so far (with
    ``symbols``: the symbols said, case F, each drawn to the robots that saw it). A
    message the channel lost is drawn as lost, one not heard yet (its age at most
    ``delay``, ``channel.delay``) as underway.

    A request of robot k stands while its signal holds a move, addressed to its
    ``target``; one with no target (a scheme whose requests every robot in hearing
    hears) is drawn to each robot that heard it since it was made (whose ``sender`` was k
    while it saw that move), or to nobody. The answer of a receiver is its latest
    decision, since the request was made, taken while it saw that request from k.
    """
    out = []
    n = robots_in(traj)
    for k in range(n):
        move = int(traj[f"signal_{k}"][t])
        to = int(traj[f"target_{k}"][t]) if f"target_{k}" in traj else -1
        if move < 0 or (to < 0 and f"target_{k}" not in traj):
            continue
        start = t
        while (
            start > 0
            and int(traj[f"signal_{k}"][start - 1]) == move
            and int(traj[f"target_{k}"][start - 1]) == to
        ):
            start -= 1
        if to < 0 and not _speaks(traj, k, start):
            continue  # a broadcast move, not a request: nothing to draw
        if f"lost_{k}" in traj and int(traj[f"lost_{k}"][t]):
            out.append(RequestView(k, move, None, NOBODY, "lost", symbols))
            continue
        if delay > 0 and f"age_{k}" in traj and 0 <= int(traj[f"age_{k}"][t]) <= delay:
            out.append(RequestView(k, move, None, NOBODY, "underway", symbols))
            continue
        if symbols:  # seen, never answered
            seen_by = [r for r in range(n) if r != k and int(traj[f"heard_{r}"][t]) == move
                       and int(traj[f"sender_{r}"][t]) == k]  # fmt: skip
            out += [RequestView(k, move, None, r, symbol=True) for r in seen_by] or [
                RequestView(k, move, None, NOBODY, symbol=True)
            ]
            continue
        hearers = [to] if to >= 0 else [r for r in range(n) if r != k and any(
            _sees(traj, r, u, k, move) for u in range(start, t + 1))]  # fmt: skip
        for r in hearers:
            answer = None
            for u in range(start + 1, t + 1):
                if traj[f"decided_{r}"][u] and _sees(traj, r, u, k, move):
                    answer = int(traj[f"action_{r}"][u]) == move
            out.append(RequestView(k, move, answer, r))
        if not hearers:
            out.append(RequestView(k, move, None, NOBODY))
    return out


def channel_of(settings) -> tuple[int, bool]:
    """The delay of a run's channel, and whether its scheme says symbols."""
    from ..model.loop.spaces import scheme_of

    return int(settings.channel.delay), scheme_of(settings).message == "symbol"


def _sees(traj: dict[str, np.ndarray], r: int, u: int, k: int, move: int) -> bool:
    """Whether robot r, at step u, saw request ``move`` from robot k."""
    return int(traj[f"request_seen_{r}"][u]) == move and int(traj[f"sender_{r}"][u]) == k


def _speaks(traj: dict[str, np.ndarray], k: int, u: int) -> bool:
    """Whether robot k's signal at step u is a request (its decision then a speech act)."""
    return int(traj[f"action_{k}"][u]) >= len(MOVE_NAMES)


def robot_views(traj: dict[str, np.ndarray], t: int, n_head: int) -> list[RobotView]:
    views = []
    for i in range(robots_in(traj)):
        x, y = traj[f"x_{i}"], traj[f"y_{i}"]
        views.append(RobotView(
            float(x[t]), float(y[t]), 360.0 * float(traj[f"heading_{i}"][t]) / n_head,
            float(traj[f"speed_{i}"][t]), np.column_stack([x[: t + 1], y[: t + 1]]),
            active=bool(traj[f"speed_{i}"][t] > 0),
        ))  # fmt: skip
    return views


def frame_text(traj: dict[str, np.ndarray], t: int, steps: int) -> str:
    lines = [f"step {t} / {steps}", "robot  mm/s  decision"]
    for i in range(robots_in(traj)):
        a = int(traj[f"action_{i}"][t])
        act = "" if a < 0 else (f"do {MOVE_NAMES[a]}" if a < 5 else f"ask {MOVE_NAMES[a - 5]}")
        lines.append(f"{i:>5}  {traj[f'speed_{i}'][t]:4.0f}  {act}")
    return "\n".join(lines)


def check_writer(out: str | Path) -> None:
    """Refuse an output file no writer here can make (before any replay is computed)."""
    from matplotlib import animation

    out = Path(out)
    if out.suffix not in FORMATS:
        raise ValueError(f"--out {str(out)!r}: the file must end in {' or '.join(FORMATS)}")
    if out.suffix == ".mp4" and not animation.writers.is_available("ffmpeg"):
        raise ValueError("--out *.mp4 needs ffmpeg on the PATH; write a .gif instead")


def figure(rep: Replay, note: str = ""):
    """The figure of a replayed trial and ``draw(t)``, which shows it at step ``t`` and
    returns its :class:`Scene`; every frame of :func:`animate` is this figure. ``note`` is
    printed under the title."""
    plt = pyplot()

    s = rep.settings
    world = rep.world if rep.world is not None else s.build_world()
    traj = rep.trajectory
    steps = rep.steps
    fig, ax = plt.subplots(figsize=figure_size(world))
    outcome = ("goal", "robot collision", "wall collision", "timeout")[int(rep.record["outcome"])]
    title = (f"{s.world.name}, width {s.world.width:g} mm, case {s.case.name}, seed {rep.seed}, "
             f"trial {rep.trial} ({outcome})")  # fmt: skip
    if note:  # a long list of settings changed, wrapped to the figure's width
        title += "\n" + textwrap.fill(note, 100)
    leave_room(fig)
    scene = Scene(ax, world, s, title=title)
    n_head = n_headings(s)

    delay, symbols = channel_of(s)

    def draw(t: int):
        scene.update(robot_views(traj, t, n_head), requests_at(traj, t, delay, symbols),
                     frame_text(traj, t, steps))  # fmt: skip
        return scene

    return fig, draw


def animate(rep: Replay, out: str | Path, *, fps: int = 10, every: int | None = None,
            max_frames: int = 400, dpi: int = 100, note: str = "",
            progress: Callable[[int, int], None] | None = None) -> Path:  # fmt: skip
    """Write the trial as a GIF (Pillow) or MP4 (ffmpeg); returns the path. ``note`` (e.g.
    which stored run this is) is printed under the title; ``progress(done, total)`` is
    called after each frame."""
    plt = pyplot()
    from matplotlib import animation

    out = Path(out)
    check_writer(out)
    if fps < 1 or (every is not None and every < 1):
        raise ValueError(f"fps = {fps}, every = {every}: both must be >= 1")
    n = rep.steps + 1
    every = every or max(1, math.ceil(n / max_frames))
    frames = list(range(0, n, every))
    if frames[-1] != n - 1:
        frames.append(n - 1)
    fig, draw = figure(rep, note)
    clean_texts(fig)

    def done(k: int) -> None:
        if progress is not None:
            progress(k + 1, len(frames))

    def save_gif(tmp: Path) -> None:
        # the scene's frames (what never changes drawn once), as matplotlib's Pillow
        # writer stores them (opaque frames as RGB, one duration, looping), each given
        # the palette Pillow's GIF writer would give it (adaptive) as it is drawn
        from PIL import Image

        fig.set_dpi(dpi)
        images = []
        for k, t in enumerate(frames):
            im = Image.fromarray(np.array(draw(t).frame_rgba()), "RGBA")
            if im.getextrema()[3][0] == 255:
                im = im.convert("RGB").convert("P", palette=Image.Palette.ADAPTIVE)
            images.append(im)
            done(k)
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                       duration=int(1000 / fps), loop=0)  # fmt: skip

    def save_mp4(tmp: Path) -> None:
        # each frame drawn whole, by the writer's grab (it pipes the figure to ffmpeg)
        writer = animation.FFMpegWriter(fps=fps)
        with writer.saving(fig, str(tmp), dpi):
            for k, t in enumerate(frames):
                draw(t)
                writer.grab_frame()
                done(k)

    try:
        return write_whole(out, save_gif if out.suffix == ".gif" else save_mp4)
    finally:
        plt.close(fig)

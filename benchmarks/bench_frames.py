"""Milliseconds per frame of the pictures of a trial: a scene's frame (what never changes
drawn once, the rest drawn on it) beside a whole draw of the same figure, for an
animation's figure and for the env's ``render()``; and the seconds of ``animate`` writing
the GIF (drawing and Pillow's palette).

Usage: python benchmarks/bench_frames.py [--scenario NAME] [--case A|B|C|D] [--width MM]
       [--seed S] [--trial T] [--steps N]
Prints one JSON object.
"""

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

from bodyexp import Settings
from bodyexp.interfaces.env import parallel_env
from bodyexp.model.runs.replay import replay
from bodyexp.views.animate import animate, figure


def whole(fig) -> None:
    fig.canvas.draw()
    np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()


def animation_frames(settings: Settings, seed: int, trial: int) -> dict:
    import matplotlib.pyplot as plt

    rep = replay(settings, seed, trial)
    fig, draw = figure(rep)
    draw(0).frame_rgba()  # the background, outside the timing
    fast = full = 0.0
    for t in range(rep.steps + 1):
        scene = draw(t)
        t0 = time.perf_counter()
        scene.frame_rgba()
        t1 = time.perf_counter()
        whole(fig)
        full += time.perf_counter() - t1
        fast += t1 - t0
    plt.close(fig)
    n = rep.steps + 1
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        animate(rep, Path(tmp) / "a.gif")
        gif = time.perf_counter() - t0
    return {"frames": n, "frame_ms": 1000 * fast / n, "whole_draw_ms": 1000 * full / n,
            "gif_seconds": gif}  # fmt: skip


def env_frames(settings: Settings, steps: int) -> dict:
    env = parallel_env(settings, render_mode="rgb_array")
    env.reset(seed=1)
    env.render()  # the figure and its background, outside the timing
    rng = np.random.default_rng(0)
    fast = full = 0.0
    for k in range(steps):
        if not env.agents:
            env.reset(seed=2 + k)
        env.step({a: int(rng.integers(env.action_space(a).n)) for a in env.agents})
        t0 = time.perf_counter()
        env.render()
        t1 = time.perf_counter()
        whole(env._fig)
        full += time.perf_counter() - t1
        fast += t1 - t0
    return {"frames": steps, "frame_ms": 1000 * fast / steps, "whole_draw_ms": 1000 * full / steps}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="crossroad")
    ap.add_argument("--case", default="A")
    ap.add_argument("--width", type=float, default=1200.0)
    ap.add_argument("--seed", type=int, default=2)
    ap.add_argument("--trial", type=int, default=50, help="the trial animated")
    ap.add_argument("--steps", type=int, default=60, help="env steps rendered")
    a = ap.parse_args()
    s = Settings().replace(**{"world.name": a.scenario, "world.width": a.width,
                              "case.name": a.case})  # fmt: skip
    out = {"settings": {"scenario": a.scenario, "case": a.case, "width": a.width},
           "animation": animation_frames(s, a.seed, a.trial),
           "env_render": env_frames(s, a.steps)}  # fmt: skip
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()

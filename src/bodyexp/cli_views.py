"""Command-line commands that show what the robots learned: animate, plot."""

from __future__ import annotations

import argparse
from pathlib import Path

from .cli import CLIError
from .cli_experiments import _open_store
from .config import WORLDS


def _stored_run(store, run_id: int):
    from .store import StoreError

    try:
        return store.run(run_id)
    except StoreError as e:
        raise CLIError(str(e)) from None


def _replay_of(stored, trial: str):
    from .replay import replay, resolve_trial

    try:
        n = resolve_trial(trial, stored["trials_run"], stored["trials_to_convergence"],
                          stored.settings["run"]["convergence_streak"])  # fmt: skip
    except ValueError as e:
        raise CLIError(str(e)) from None
    return replay(stored.settings, stored["seed"], n)


def cmd_animate(args: argparse.Namespace) -> int:
    from .animate import animate

    store = _open_store(args.db, readonly=True)
    try:
        stored = _stored_run(store, args.run)
    finally:
        store.close()
    rep = _replay_of(stored, args.trial)
    try:
        path = animate(rep, args.out, fps=args.fps, every=args.every)
    except ValueError as e:
        raise CLIError(str(e)) from None
    print(f"wrote {path} (trial {rep.trial}, {rep.steps} steps)")
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    from .plots import learning_curves, request_types, run_title, trajectories_side_by_side

    if (args.run is None) == (args.width is None):
        raise CLIError("give --run ID (one run's learning) or --width MM (a sweep point)")
    store = _open_store(args.db, readonly=True)
    try:
        if args.run is not None:
            stored = _stored_run(store, args.run)
            records = store.records(args.run)
        else:
            candidates = [r for r in store.runs() if r["width"] == args.width
                          and r["world"] == args.world and r["converged"]]  # fmt: skip
    finally:
        store.close()
    out = Path(args.out)
    if args.run is not None:
        title = run_title(stored.row, stored["seed"])
        files = learning_curves(records, title, out / f"run{args.run}")
        files += request_types(stored["request_types"], title, out / f"run{args.run}")
    else:
        replays = {}
        for case in ("A", "B", "C"):
            mine = sorted((r for r in candidates if r["case_name"] == case),
                          key=lambda r: (r["rule"] != "boltzmann", r["seed"]))  # fmt: skip
            replays[case] = _replay_of(mine[0], "last") if mine else None
        if not any(replays.values()):
            raise CLIError(f"no converged run at {args.world} width {args.width:g} in {args.db}")
        files = trajectories_side_by_side(replays, out, f"trajectories_{args.world}_{args.width:g}")
    for f in files:
        print(f"wrote {f}")
    return 0


def register(sub) -> None:
    p = sub.add_parser(
        "animate",
        help="animate one trial of a stored run (GIF, or MP4 with ffmpeg)",
        description=(
            "Replays a trial of a stored run exactly (from its settings and seed) and "
            "animates it: walls to scale, both robots with heading, speed and sensing "
            "range, goals, trails, every request from sender to receiver with its answer."
        ),
    )
    p.add_argument("--db", required=True, help="results database")
    p.add_argument("--run", type=int, required=True, metavar="ID", help="run id (see export)")
    p.add_argument("--trial", default="last", metavar="N|first-converged|last",
                   help="trial number, the first trial of the converging streak, or the last "
                        "(default last)")  # fmt: skip
    p.add_argument("--out", required=True, metavar="FILE.gif", help="FILE.gif or FILE.mp4")
    p.add_argument("--fps", type=int, default=10, help="frames per second (default 10)")
    p.add_argument("--every", type=int, default=None, metavar="K",
                   help="draw every K-th step (default: at most 400 frames)")  # fmt: skip
    p.set_defaults(func=cmd_animate)

    p = sub.add_parser(
        "plot",
        help="learning curves and requests of a run, or the three cases' trajectories",
        description=(
            "--run ID: learning curves (outcome shares, trial length, requests sent, "
            "accepted and refused per block of trials) and requests by type. --width MM: "
            "the last trial of a converged run of each case at that width, side by side."
        ),
    )
    p.add_argument("--db", required=True, help="results database")
    p.add_argument("--run", type=int, default=None, metavar="ID", help="one run's learning")
    p.add_argument("--width", type=float, default=None, metavar="MM", help="a sweep point")
    p.add_argument("--world", choices=WORLDS, default="straightway", help="with --width")
    p.add_argument("--out", default="plots", metavar="DIR", help="output folder (default plots)")
    p.set_defaults(func=cmd_plot)

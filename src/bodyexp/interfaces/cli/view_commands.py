"""Command-line commands that show what the robots learned: animate, plot."""

from __future__ import annotations

import argparse
import sys

from ...model.config import LEARNING_CASES, WORLDS, SettingsError, non_defaults
from ...model.files import one_line, subfolder
from .common import (
    CLIError,
    echo,
    open_store,
    output_dir,
    output_file,
    positive,
    progress_bar,
    require,
)

#: Where an animation goes when no ``--out`` is given.
DEFAULT_ANIMATIONS = "results/animations"

#: Settings a run's description leaves out: they are in its title already.
SHOWN = ("world.name", "world.width", "case.name")


def _stored_run(store, run_id: int):
    from ...experiments.storage.store import StoreError

    try:
        return store.run(run_id)
    except StoreError as e:
        raise CLIError(str(e)) from None


def _say_verified(store, run_id: int, db) -> None:
    """Say on stderr whether the run was verified by replay (a mark of ``bodyexp verify
    --record``), or is checked by reading only."""
    mark = store.verified().get(run_id)
    if mark is None:
        print(f"run {run_id}: not verified by replay (its values checked by reading; "
              f"`bodyexp verify {db} --runs {run_id}` replays it)", file=sys.stderr)  # fmt: skip
    else:
        print(f"run {run_id}: verified by replay (bodyexp {mark['version']}, {mark['at']})",
              file=sys.stderr)  # fmt: skip


def describe_run(stored, sweeps: list[str]) -> str:
    """'run 12 (sweep sim1, seed 0; settings changed: run.trials=100000)'."""
    changed = non_defaults(stored.settings, SHOWN)
    text = ", ".join(f"{k}={v}" for k, v in changed.items()) or "none"
    where = f"sweep {', '.join(sweeps)}, " if sweeps else ""
    # names from the database: shown, in a terminal and in a figure, with their escapes
    return one_line(f"run {stored['id']} ({where}seed {stored['seed']}; settings changed: {text})")


def _replay_of(stored, trial: str, records: dict):
    """The replay of a stored run's trial, checked against its stored ``records``."""
    from ...model.runs.replay import ReplayMismatch, record_of, replay, resolve_trial

    try:
        n = resolve_trial(trial, stored["trials_run"], stored["trials_to_convergence"],
                          stored.settings["run"]["convergence_streak"])  # fmt: skip
    except ValueError as e:
        raise CLIError(str(e)) from None
    expect = record_of(records, n)
    try:
        return replay(
            stored.settings, stored["seed"], n, stored["settings_hash"], expect, stored.scenario
        )
    except ReplayMismatch as e:
        raise CLIError(
            f"run {stored['id']} (table runs, row {stored['id']}, column seed; "
            f"table trials, row {stored['id']}, column records): {e}"
        ) from None
    except SettingsError as e:
        raise CLIError(
            f"run {stored['id']} (table runs, row {stored['id']}, column settings): {e}"
        ) from None
    except ValueError as e:  # a learner without replay
        raise CLIError(f"run {stored['id']}: {e}") from None


def cmd_animate(args: argparse.Namespace) -> int:
    positive("--run", args.run, 1, 2**63 - 1)  # a database's ids are 64-bit integers
    require("figures")
    given = args.out is not None
    out = output_file("--out", args.out if given else DEFAULT_ANIMATIONS + "/run.gif",
                      (".gif", ".mp4"))  # fmt: skip
    positive("--fps", args.fps, 1, 100)
    if args.every is not None:
        positive("--every", args.every, 1)
    from ...views.animate import animate, check_writer

    try:
        check_writer(out)
    except ValueError as e:
        raise CLIError(str(e)) from None
    store = open_store(args.db, readonly=True)
    try:
        stored = _stored_run(store, args.run)
        sweeps = store.memberships().get(args.run, [])
        records = store.records(args.run)
        _say_verified(store, args.run, args.db)
    finally:
        store.close()
    rep = _replay_of(stored, args.trial, records)
    if not given:  # named after what it shows, once the trial is known
        out = output_file("--out", out.with_name(f"run{args.run}-trial{rep.trial}.gif"),
                          (".gif",))  # fmt: skip
    about = describe_run(stored, sweeps)
    bar = None

    def progress(done: int, total: int) -> None:
        nonlocal bar
        if bar is None:
            bar = progress_bar(total, "frames", not args.no_progress, unit="frame")
        bar.update(done - bar.n)

    try:
        path = animate(rep, out, fps=args.fps, every=args.every, note=about, progress=progress)
    finally:
        if bar is not None:
            bar.close()
    echo(f"wrote {path}: {about}, trial {rep.trial} ({rep.steps} steps)")
    return 0


def _pick(candidates, case: str, member: dict[int, list[str]]):
    """The converged run of ``case`` to draw: the one with the fewest settings changed
    from the defaults, then the lowest seed."""
    mine = [r for r in candidates if r["case_name"] == case]
    key = lambda r: (len(non_defaults(r.settings, (*SHOWN, "run.trials"))), r["seed"], r["id"])  # noqa: E731
    return min(mine, key=key) if mine else None


def cmd_plot(args: argparse.Namespace) -> int:
    if args.run is not None:
        positive("--run", args.run, 1, 2**63 - 1)
    require("figures")
    if (args.run is None) == (args.width is None):
        raise CLIError("give --run ID (one run's learning) or --width MM (a sweep point)")
    out = output_dir("--out", args.out)
    from ...views.plots import learning_curves, request_types, run_title, trajectories_side_by_side

    store = open_store(args.db, readonly=True)
    try:
        member = store.memberships()
        if args.run is not None:
            stored = _stored_run(store, args.run)
            records = store.records(args.run)
            _say_verified(store, args.run, args.db)
        else:
            keys = None
            if args.sweep is not None:
                if args.sweep not in store.sweeps():
                    raise CLIError(f"--sweep {args.sweep!r}: no such sweep in {args.db}")
                keys = store.sweep_keys(args.sweep)
            here = [r for r in store.runs(keys) if r["width"] == args.width
                    and r["world"] == args.world]  # fmt: skip
            candidates = [r for r in here if r["converged"]]
            present = {r["case_name"] for r in here}  # a panel for each case the database has here
            picks = {case: _pick(candidates, case, member)
                     for case in LEARNING_CASES if case in present}  # fmt: skip
            recorded = {case: store.records(r["id"]) for case, r in picks.items() if r is not None}
    finally:
        store.close()
    if args.run is not None:
        about = describe_run(stored, member.get(args.run, []))
        title = f"{run_title(stored.row, stored['seed'])}\n{about}"
        folder = subfolder(out, f"run{args.run}")
        files = learning_curves(records, title, folder)
        files += request_types(stored["request_types"], title, folder)
        echo(f"drew {about}")
    else:
        replays, notes = {}, {}
        for case, r in picks.items():
            replays[case] = _replay_of(r, "last", recorded[case]) if r is not None else None
            if r is not None:
                notes[case] = describe_run(r, member.get(r["id"], []))
                echo(f"case {case}: drew {notes[case]}")
        if not any(replays.values()):
            raise CLIError(f"no converged run at {args.world} width {args.width:g} in {args.db}")
        files = trajectories_side_by_side(replays, out, f"trajectories_{args.world}_{args.width:g}",
                                          notes=notes)  # fmt: skip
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
    p.add_argument("--run", type=int, required=True, metavar="ID",
                   help="run id (see `bodyexp runs DB`)")  # fmt: skip
    p.add_argument("--trial", default="last", metavar="N|first-converged|last",
                   help="trial number, the first trial of the converging streak, or the last "
                        "(default last)")  # fmt: skip
    p.add_argument("--out", default=None, metavar="FILE.gif",
                   help=f"FILE.gif or FILE.mp4 (default "
                        f"{DEFAULT_ANIMATIONS}/runID-trialN.gif)")  # fmt: skip
    p.add_argument("--fps", type=int, default=10, help="frames per second, 1..100 (default 10)")
    p.add_argument("--every", type=int, default=None, metavar="K",
                   help="draw every K-th step (default: at most 400 frames)")  # fmt: skip
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_animate)

    p = sub.add_parser(
        "plot",
        help="learning curves and requests of a run, or the three cases' trajectories",
        description=(
            "--run ID: learning curves (outcome shares, trial length, requests sent, "
            "accepted and refused per block of trials) and requests by type. --width MM: "
            "the last trial of a converged run of each case at that width, side by side. "
            "Prints which run it drew and the settings in which it differs from the "
            "defaults; the figure says it too."
        ),
    )
    p.add_argument("--db", required=True, help="results database")
    p.add_argument("--run", type=int, default=None, metavar="ID", help="one run's learning")
    p.add_argument("--width", type=float, default=None, metavar="MM", help="a sweep point")
    p.add_argument("--world", choices=WORLDS, default="straightway", help="with --width")
    p.add_argument("--sweep", metavar="NAME", default=None,
                   help="with --width: draw runs of this sweep only (default: any; the run "
                        "with the fewest settings changed from the defaults is drawn)")  # fmt: skip
    p.add_argument(
        "--out",
        default="results/plots",
        metavar="DIR",
        help="output folder (default results/plots)",
    )
    p.set_defaults(func=cmd_plot)

    p = sub.add_parser(
        "forest",
        help="draw confirmation tables as one forest plot: each hypothesis's effect and interval",
        description=(
            "Reads the confirmation tables that `bodyexp study FILE --confirm` writes "
            "(<name>-confirmation.csv), checking every cell, and draws them as one forest "
            "plot (PNG and SVG): each hypothesis's effect with its 95%% interval, a group per "
            "table, confirmed ones filled. Differences of two rates are drawn against 0, "
            "replication probabilities against 0.5."
        ),
    )
    p.add_argument("tables", nargs="+", metavar="CSV",
                   help="confirmation tables, drawn in this order")  # fmt: skip
    p.add_argument("--out", default="results/figures", metavar="DIR",
                   help="output folder (default results/figures)")  # fmt: skip
    p.add_argument("--name", default="forest", help="file name without suffix (default forest)")
    p.add_argument("--title", default="Each hypothesis on fresh seeds",
                   help="the figure's title")  # fmt: skip
    p.set_defaults(func=cmd_forest)


def cmd_forest(args: argparse.Namespace) -> int:
    require("figures")
    out = output_dir("--out", args.out)
    if len(args.tables) > 50:
        raise CLIError(f"{len(args.tables)} tables: at most 50 in one figure")
    from ...studies.confirmations import draw

    try:
        paths = draw(args.tables, out, args.name, one_line(args.title)[:200])
    except SettingsError as e:
        raise CLIError(str(e)) from None
    for path in paths:
        echo(f"wrote {path}")
    return 0

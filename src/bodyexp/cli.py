"""The ``bodyexp`` command line. Every command is callable in-process: ``main(argv)``."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from .config import (
    ADJUSTMENT_RULES,
    CASES,
    WORLDS,
    Settings,
    SettingsError,
    describe,
    from_dict,
    load_toml,
    parse_assignment,
)

EXIT_USAGE = 2


class CLIError(Exception):
    """A bad command line or input; printed without a traceback, exit code 2."""


def _settings_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("model settings (see `bodyexp settings` for every key)")
    g.add_argument("--config", metavar="FILE.toml", help="settings file with [world], [robot], ...")
    g.add_argument("--world", choices=WORLDS, help="map (world.name)")
    g.add_argument("--width", type=float, metavar="MM", help="road width x in mm (world.width)")
    g.add_argument("--case", choices=CASES, help="A requests, B broadcast moves, C none")
    g.add_argument("--rule", choices=ADJUSTMENT_RULES, help="action adjustment (adjustment.rule)")
    g.add_argument("--trials", type=int, metavar="N", help="trial budget (run.trials)")
    g.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="any setting, repeatable, e.g. --set learning.alpha=0.05",
    )


def settings_from_args(args: argparse.Namespace) -> Settings:
    """Settings: defaults, then --config, then the shortcuts, then every --set."""
    base = load_toml(args.config) if args.config else Settings()
    changes: dict[str, object] = {}
    for key, value in (
        ("world.name", args.world),
        ("world.width", args.width),
        ("case.name", args.case),
        ("adjustment.rule", args.rule),
        ("run.trials", args.trials),
    ):
        if value is not None:
            changes[key] = value
    for text in args.set:
        key, value = parse_assignment(text)
        changes[key] = value
    return from_dict(changes, base)


def _progress_bar(total: int, desc: str, enabled: bool):
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=desc, unit="trial", disable=None if enabled else True,
                dynamic_ncols=True, leave=False)  # fmt: skip


def cmd_run(args: argparse.Namespace) -> int:
    from .run import run

    settings = settings_from_args(args)
    out = Path(args.out) if args.out else None
    if out is not None and out.exists() and not out.is_dir():
        raise CLIError(f"--out {str(out)!r} exists and is not a folder")
    bar = _progress_bar(settings.run.trials, "trials", not args.no_progress)

    def progress(done: int, total: int, streak: int) -> None:
        bar.update(done - bar.n)
        bar.set_postfix(streak=streak, refresh=False)

    try:
        result = run(settings, args.seed, progress=progress)
    finally:
        bar.close()
    summary = result.summary()
    if out is not None:
        result.save(out)
        summary["out"] = str(out)
    if args.json:
        print(json.dumps(summary))
    else:
        print(_readable(summary))
    return 0


def _readable(s: dict) -> str:
    lines = [
        f"bodyexp run: {s['world']} width {s['width']:g} mm, case {s['case']}, seed {s['seed']}",
    ]
    if s["converged"]:
        lines.append(
            f"  converged at trial {s['trials_to_convergence']}, "
            f"{s['steps_at_convergence']:.1f} steps per trial over the final streak"
        )
    else:
        lines.append(f"  did not converge in {s['trials_run']} trials")
    oc = ", ".join(f"{k} {v}" for k, v in s["outcomes"].items())
    lines.append(f"  trials run {s['trials_run']} ({oc})")
    lines.append(
        f"  env steps {s['env_steps']}, decisions {s['decisions']}, requests sent "
        f"{s['requests_sent']}, accepted {s['requests_accepted']}"
    )
    rate = s["env_steps"] / s["seconds"] / 1e6 if s["seconds"] > 0 else float("nan")
    lines.append(f"  {s['seconds']:.2f} s ({rate:.2f} M steps/s), settings {s['settings_hash']}")
    if "out" in s:
        lines.append(f"  written to {s['out']}")
    return "\n".join(lines)


def cmd_settings(args: argparse.Namespace) -> int:
    settings = settings_from_args(args)
    if args.json:
        print(json.dumps({"settings": settings.to_dict(), "settings_hash": settings.hash},
                         indent=2, sort_keys=True))  # fmt: skip
        return 0
    flat = {f"{sec}.{k}": v for sec, d in settings.to_dict().items() for k, v in d.items()}
    for key, typ, default, doc in describe():
        value = flat[key]
        mark = "" if value == default else f"   (default {default!r})"
        print(f"{key} = {value!r}  [{typ}]{mark}\n    {doc}")
    print(f"settings hash: {settings.hash}")
    return 0


def cmd_bench(args: argparse.Namespace) -> int:
    from .bench import benchmark

    settings = settings_from_args(args)
    figures = benchmark(settings, trials=args.bench_trials, python_trials=args.python_trials,
                        seed=args.seed)  # fmt: skip
    if args.json:
        print(json.dumps(figures))
    else:
        for k, v in figures.items():
            print(f"{k}: {v}")
    return 0


def _open_store(path: str, must_exist: bool = False):
    from .store import Store, StoreError

    if must_exist and not Path(path).exists():
        raise CLIError(f"database {path!r} does not exist")
    try:
        return Store(path)
    except StoreError as e:
        raise CLIError(str(e)) from None


def _execute_sweep(spec, args, name: str | None = None) -> int:
    from .sweep import run_sweep

    name = name or spec.name
    store = _open_store(args.db)
    try:
        report = run_sweep(spec, store, workers=args.workers, scheduler=args.scheduler,
                           progress=not args.no_progress)  # fmt: skip
    finally:
        store.close()
    stored = report.already + report.ran
    print(
        f"{name}: {stored} of {report.total} runs stored in {args.db} "
        f"({report.ran} run now, {report.already} already there; {report.seconds:.1f} s)",
        file=sys.stderr,
    )
    if report.interrupted:
        print(f"bodyexp: interrupted; {stored} finished runs are kept, run the same "
              "command again to resume", file=sys.stderr)  # fmt: skip
        return 130
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    from .sweep import load_spec

    spec = load_spec(args.file, quick=args.quick, runs=args.runs)
    if args.dry_run:
        for s, seed in spec.tasks():
            print(f"{s.hash} seed {seed}: {s.world.name} width {s.world.width:g} "
                  f"case {s.case.name}")  # fmt: skip
        return 0
    return _execute_sweep(spec, args)


def config_path(name: str) -> Path:
    """A shipped experiment (sim1, sim2) or a path to a sweep file."""
    here = Path(__file__).parent / "configs" / f"{name}.toml"
    if here.exists():
        return here
    if Path(name).exists():
        return Path(name)
    shipped = sorted(p.stem for p in (Path(__file__).parent / "configs").glob("*.toml"))
    raise CLIError(f"experiment {name!r} is not allowed: one of {', '.join(shipped)}, "
                   "or a sweep file")  # fmt: skip


def cmd_reproduce(args: argparse.Namespace) -> int:
    from .figures import plot_paper_figures, sweep_points, write_tables
    from .sweep import load_spec

    spec = load_spec(config_path(args.experiment), quick=args.quick, runs=args.runs)
    code = _execute_sweep(spec, args)
    if code != 0:
        return code
    store = _open_store(args.db, must_exist=True)
    try:
        points = sweep_points(store, spec)
    finally:
        store.close()
    out = Path(args.out or Path("results") / spec.name)
    world = spec.axes["world.name"][0]
    title = f"{spec.name} ({world}), {spec.runs} runs per point"
    files = plot_paper_figures(points, out, title)
    files += list(write_tables(points, out))
    print(Path(out / "points.md").read_text())
    for f in files:
        print(f"wrote {f}", file=sys.stderr)
    return 0


def cmd_study(args: argparse.Namespace) -> int:
    from .study import load_study, summarise, write_outputs

    study = load_study(config_path(args.file), runs=args.runs)
    code = _execute_sweep(list(study.specs.values()), args, name=study.name)
    if code != 0:
        return code
    store = _open_store(args.db, must_exist=True)
    try:
        rows = summarise(store, study)
    finally:
        store.close()
    out = Path(args.out or Path("results") / study.name)
    for f in write_outputs(rows, study, out):
        print(f"wrote {f}", file=sys.stderr)
    print((out / f"{study.name}.md").read_text())
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from .report import build_report

    if not Path(args.db).exists():
        raise CLIError(f"database {args.db!r} does not exist")
    if args.notes and not Path(args.notes).exists():
        raise CLIError(f"--notes {args.notes!r} does not exist")
    from .store import StoreError

    try:
        files = build_report(args.db, args.out, notes=args.notes,
                             animations=not args.no_animations)  # fmt: skip
    except StoreError as e:
        raise CLIError(str(e)) from None
    for f in files:
        print(f"wrote {f}")
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    from .export import export

    store = _open_store(args.db, must_exist=True)
    try:
        files = export(store, args.out, args.format)
    except ValueError as e:
        raise CLIError(str(e)) from None
    finally:
        store.close()
    for f in files:
        print(f"wrote {f}")
    return 0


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

    store = _open_store(args.db, must_exist=True)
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
    store = _open_store(args.db, must_exist=True)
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


def _execution_args(p: argparse.ArgumentParser, default_db: str, quick: bool = True) -> None:
    p.add_argument(
        "--db",
        default=default_db,
        help=f"SQLite results database, created if missing (default {default_db})",
    )
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="local worker processes (default: the machine's cores)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        default=None,
        help="run on this Dask scheduler (e.g. tcp://host:8786) instead; "
        "also read from $BODYEXP_SCHEDULER",
    )
    p.add_argument(
        "--runs",
        type=int,
        default=None,
        metavar="N",
        help="runs (seeds) per point, overriding the file",
    )
    if quick:
        p.add_argument("--quick", action="store_true", help="the file's [quick] variant")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")  # fmt: skip


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="bodyexp",
        description=(
            "Two robots learn to pass each other in a straightway or a crossroad with "
            "SMDP Q-learning; in case A their actions include requests to the other robot, "
            "answered by an action adjustment function."
        ),
        epilog="Run `bodyexp COMMAND --help` for the options of each command.",
    )
    from . import __version__

    parser.add_argument("--version", action="version", version=f"bodyexp {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser(
        "run",
        help="one learning run: trials until convergence or the budget",
        description=(
            "One learning run. Prints a summary: whether and when the robots converged "
            "(100 goal trials in a row), outcomes, requests. --out writes settings.json, "
            "summary.json, trials.csv (one row per trial) and qtables.npz."
        ),
    )
    _settings_args(p)
    p.add_argument("--seed", type=int, default=0, help="random seed, an integer >= 0 (default 0)")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument("--out", metavar="DIR", help="write settings, records and Q-tables here")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_run)

    p = sub.add_parser(
        "settings",
        help="list every setting with its value, unit and source",
        description="Every setting with its value and documentation (P = paper, D = ours).",
    )
    _settings_args(p)
    p.add_argument("--json", action="store_true", help="print the settings as JSON")
    p.set_defaults(func=cmd_settings)

    p = sub.add_parser(
        "bench",
        help="measure steps and decisions per second, compiled and plain Python",
        description=(
            "Measures environment steps per second (one step = both robots advanced by dt) "
            "and decisions per second of the compiled loop in one learning run that ignores "
            "convergence, then the same code as plain Python (NUMBA_DISABLE_JIT=1, in a "
            "child process) on a shorter run, and their ratio."
        ),
    )
    _settings_args(p)
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--bench-trials", type=int, default=30000, metavar="N",
                   help="trials of the compiled run (default 30000)")  # fmt: skip
    p.add_argument("--python-trials", type=int, default=200, metavar="N",
                   help="trials of the plain-Python run (default 200)")  # fmt: skip
    p.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    p.set_defaults(func=cmd_bench)

    p = sub.add_parser(
        "sweep",
        help="run a grid of runs from a sweep file into the results database",
        description=(
            "Runs every (setting, seed) of a sweep file that the database does not hold "
            "yet, storing each run when it finishes. Stop it at any time (Ctrl-C, or even "
            "kill -9): the same command resumes. See bodyexp.sweep for the file format."
        ),
    )
    p.add_argument("file", metavar="FILE.toml", help="sweep file")
    _execution_args(p, "results/bodyexp.db")
    p.add_argument("--dry-run", action="store_true", help="list the runs, run nothing")
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser(
        "reproduce",
        help="run (or resume) the paper's Simulation 1 or 2 and draw Fig. 7 and Fig. 8",
        description=(
            "Runs the shipped experiment (configs/sim1.toml or sim2.toml) into --db, then "
            "writes fig7 and fig8 (PNG and SVG), points.csv and points.md into --out. With "
            "16 or more runs per point the figures add 95%% bootstrap intervals and the "
            "convergence rate per width."
        ),
    )
    p.add_argument("experiment", metavar="sim1|sim2", help="sim1, sim2, or a sweep file")
    _execution_args(p, "results/bodyexp.db")
    p.add_argument(
        "--out",
        metavar="DIR",
        default=None,
        help="folder for figures and tables (default results/<sweep name>)",
    )
    p.set_defaults(func=cmd_reproduce)

    p = sub.add_parser(
        "study",
        help="a sensitivity study: each setting varied on its own, then a table and a figure",
        description=(
            "Runs a study file (see bodyexp.study; configs/sensitivity.toml is the shipped "
            "one) into --db, then writes <name>.csv, <name>.md and <name>.png/.svg with the "
            "convergence rate, trials to convergence and steps per setting value."
        ),
    )
    p.add_argument("file", metavar="FILE.toml", help="study file, or the name of a shipped one")
    _execution_args(p, "results/bodyexp.db", quick=False)
    p.add_argument("--out", metavar="DIR", default=None,
                   help="folder for the table and figure (default results/<name>)")  # fmt: skip
    p.set_defaults(func=cmd_study)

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

    p = sub.add_parser(
        "report",
        help="the reproduction report of sim1 and sim2 (Markdown and a self-contained HTML page)",
        description=(
            "Reads the sim1 and sim2 sweeps from DB (run them with `bodyexp reproduce`; "
            "with --runs 16 the report adds the 16-run figures and claims) and writes "
            "reproduction.md, reproduction.html, the figures and animations into --out."
        ),
    )
    p.add_argument("db", metavar="DB", help="results database")
    p.add_argument("--out", default="report", metavar="DIR", help="output folder (default report)")
    p.add_argument("--notes", default=None, metavar="FILE.md",
                   help="Markdown appended to the report (a discussion)")  # fmt: skip
    p.add_argument("--no-animations", action="store_true", help="skip the animations")
    p.set_defaults(func=cmd_report)

    p = sub.add_parser(
        "export",
        help="write the database's runs and trials tables as Parquet or CSV",
        description="Writes runs.<fmt> (one row per run) and trials.<fmt> (one row per trial).",
    )
    p.add_argument("db", metavar="DB", help="results database")
    p.add_argument("--format", choices=("parquet", "csv"), default="parquet")
    p.add_argument("--out", metavar="DIR", default="export", help="output folder (default export)")
    p.set_defaults(func=cmd_export)

    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (2 for bad settings or input)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (SettingsError, CLIError) as e:
        print(f"bodyexp: error: {e}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("bodyexp: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

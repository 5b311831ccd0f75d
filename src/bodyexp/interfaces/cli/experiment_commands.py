"""Command-line commands that run experiments: sweep, reproduce, study, report."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ...experiments.sweep import config_path
from ...model.config import SettingsError
from ...model.files import json_text, safe_name
from .common import (
    CLIError,
    input_file,
    input_text,
    open_store,
    output_dir,
    positive,
    require,
)

#: The exit code of a sweep stopped at its time budget (as timeout(1)'s).
TIMED_OUT = 124


def _execute_sweep(spec, args, name: str | None = None, seconds: float | None = None) -> int:
    """Run (or resume) ``spec`` into --db: 0 when complete, 130 after Ctrl-C, and
    :data:`TIMED_OUT` when ``seconds`` (a time budget) ran out first."""
    from ...experiments.sweep import Executors, run_sweep

    name = name or spec.name
    if any("ORCA" in sp.axes.get("case.name", []) for sp in (spec if isinstance(spec, list)
                                                             else [spec])):  # fmt: skip
        require("orca")
    executors = Executors(args.workers, args.scheduler)  # refused options write nothing
    try:
        store = open_store(args.db)
        try:
            report = run_sweep(spec, store, executors=executors, progress=not args.no_progress,
                               seconds=seconds)  # fmt: skip
        finally:
            store.close()
    finally:
        executors.close()
    stored = report.already + report.ran
    print(
        f"{name}: {stored} of {report.total} runs stored in {args.db} "
        f"({report.ran} run now, {report.already} already there; {report.seconds:.1f} s)",
        file=sys.stderr,
    )
    if report.interrupted:
        # the command ends now with 130: a further Ctrl-C while the process exits must
        # not end it by the signal instead
        import signal

        signal.signal(signal.SIGINT, signal.SIG_IGN)
        print(f"bodyexp: interrupted; {stored} finished runs are kept, run the same "
              "command again to resume", file=sys.stderr)  # fmt: skip
        return 130
    if report.timed_out:
        print(f"{name}: stopped at its time budget; {stored} finished runs are kept",
              file=sys.stderr)  # fmt: skip
        return TIMED_OUT
    return 0


def _check_execution(args) -> None:
    """Options checked before anything is computed or written."""
    if args.workers is not None:
        positive("--workers", args.workers, 1, 1024)
    if args.runs is not None:
        positive("--runs", args.runs, 1, 100_000)
    if args.scheduler:
        require("dask")


def cmd_sweep(args: argparse.Namespace) -> int:
    from ...experiments.sweep import load_spec

    _check_execution(args)
    spec = load_spec(_experiment(args.file), quick=args.quick, runs=args.runs)
    if args.dry_run:
        for s, seed in spec.tasks():
            print(f"{s.hash} seed {seed}: {s.world.name} width {s.world.width:g} "
                  f"case {s.case.name}")  # fmt: skip
        return 0
    return _execute_sweep(spec, args)


def _sweep_then_read(spec, args, read, name: str | None = None):
    """Run (or resume) ``spec`` into --db, then ``read(store)``; (exit code, result)."""
    code = _execute_sweep(spec, args, name=name)
    if code != 0:
        return code, None
    store = open_store(args.db, readonly=True)
    try:
        return 0, read(store)
    finally:
        store.close()


def _experiment(name: str) -> Path:
    try:
        path = config_path(name)
    except SettingsError as e:
        raise CLIError(str(e)) from None
    return input_file("FILE", path)


def cmd_reproduce(args: argparse.Namespace) -> int:
    from ...experiments.points import sweep_points, write_tables
    from ...experiments.sweep import load_spec

    _check_execution(args)
    require("figures")
    spec = load_spec(_experiment(args.experiment), quick=args.quick, runs=args.runs)
    out = output_dir("--out", args.out or Path("results") / safe_name(spec.name))
    from ...views.figures import plot_paper_figures

    code, points = _sweep_then_read(spec, args, lambda store: sweep_points(store, spec))
    if code != 0:
        return code
    world = spec.axes["world.name"][0]
    title = f"{spec.name} ({world}), {spec.runs} runs per point"
    files = plot_paper_figures(points, out, title)
    files += list(write_tables(points, out))
    print(Path(out / "points.md").read_text())
    for f in files:
        print(f"wrote {f}", file=sys.stderr)
    return 0


def cmd_study(args: argparse.Namespace) -> int:
    from ...experiments.readings import is_readings_file
    from ...experiments.study import parse_study, summarise, write_tables
    from ...model.config import read_toml

    _check_execution(args)
    require("figures")
    from ...experiments.beyond import is_scenes_file
    from ...experiments.sweep import study_variant

    path = _experiment(args.file)
    data = study_variant(read_toml(path, "study file"), args.quick, str(path))
    from ...experiments.search import is_search_file

    if is_search_file(data):
        return _search(data, path, args)
    if is_readings_file(data):
        return _readings(data, path, args)
    if is_scenes_file(data):
        return _beyond(data, path, args)
    if args.screening_only:
        raise CLIError("--screening-only is an option of a readings study (a file with "
                       "[readings]); this is a sensitivity study")  # fmt: skip
    study = parse_study(data, str(path), runs=args.runs)
    out = output_dir("--out", args.out or Path("results") / safe_name(study.name))
    from ...views.figures import plot_study

    specs = list(study.specs.values())
    code, rows = _sweep_then_read(specs, args, lambda st: summarise(st, study), name=study.name)
    if code != 0:
        return code
    tables = write_tables(rows, study, out)
    for f in [*tables, *plot_study(rows, study, out)]:
        print(f"wrote {f}", file=sys.stderr)
    print(tables[-1].read_text())
    return 0


def _beyond(data: dict, path: Path, args: argparse.Namespace) -> int:
    """A scenes study: cases and the baseline in scenes of more robots, with intervals."""
    from ...experiments import beyond
    from ...views.figures import plot_beyond

    if args.runs is not None or args.screening_only:
        raise CLIError("--runs and --screening-only are not options of a scenes study: set "
                       "study.runs in its file")  # fmt: skip
    study = beyond.parse_beyond(data, str(path))
    out = output_dir("--out", args.out or Path("results") / safe_name(study.name))
    code, rows = _sweep_then_read(study.specs, args, lambda st: beyond.summarise(st, study),
                                  name=study.name)  # fmt: skip
    if code != 0:
        return code
    tables = beyond.write_tables(rows, out, study.name)
    for f in [*tables, *plot_beyond(rows, out, study.name)]:
        print(f"wrote {f}", file=sys.stderr)
    print(tables[-1].read_text())
    return 0


def _readings(data: dict, path: Path, args: argparse.Namespace) -> int:
    """A readings study: the screening, then the chosen readings on held-out seeds."""
    import time

    from ...experiments import readings as rd
    from ...views.figures import plot_readings

    if args.runs is not None:
        raise CLIError("--runs is not an option of a readings study: set study.runs and "
                       "study.heldout_runs in its file")  # fmt: skip
    study = rd.parse_readings(data, str(path))
    out = output_dir("--out", args.out or Path("results") / safe_name(study.name))
    t0 = time.perf_counter()
    code = _execute_sweep(study.screening_specs(), args, name=f"{study.name} screening")
    if code != 0:
        return code
    t1 = time.perf_counter()
    store = open_store(args.db, readonly=True)
    try:
        screening = [rd.verdicts(store, study, r, heldout=False) for r in study.readings]
    finally:
        store.close()
    heldout: list[dict] = []
    t2 = t1
    if not args.screening_only:
        picked = rd.chosen(study, screening)
        code = _execute_sweep(rd.heldout_specs(study, picked), args,
                              name=f"{study.name} held out")  # fmt: skip
        if code != 0:
            return code
        t2 = time.perf_counter()
        store = open_store(args.db, readonly=True)
        try:
            heldout = [rd.verdicts(store, study, r, heldout=True) for r in picked]
        finally:
            store.close()
    files = [
        *rd.write_tables(study, screening, heldout, out),
        *plot_readings(study, screening, out),
    ]
    for f in files:
        print(f"wrote {f}", file=sys.stderr)
    print((out / "readings.md").read_text())
    print(f"screening {t1 - t0:.0f} s, held out {t2 - t1:.0f} s of wall time", file=sys.stderr)
    return 0


def _search(data: dict, path: Path, args: argparse.Namespace) -> int:
    """A search: readings suggested by Optuna, screened, then held out (search.py)."""
    import time

    from ...experiments import search as sr

    if args.runs is not None or args.screening_only:
        raise CLIError("--runs and --screening-only are not options of a search: set "
                       "study.runs, study.trials and study.heldout_runs in its file")  # fmt: skip
    require("search")
    study = sr.parse_search(data, str(path))
    out = output_dir("--out", args.out or Path("results") / safe_name(study.name))
    t0 = time.perf_counter()

    def say(k: int, n: int, label: str, value: float) -> None:
        print(f"{study.name}: reading {k} of {n}: score {value:.3f} ({label})", file=sys.stderr)

    code, rows = sr.search(study, args.db, lambda specs, seconds: _execute_sweep(
        specs, args, name=f"{study.name} reading", seconds=seconds), progress=say,
        timed_out=TIMED_OUT)  # fmt: skip
    if code != 0:
        return code
    t1 = time.perf_counter()
    picked = sr.best(study, rows)

    def said(k: int, n: int, label: str) -> None:
        print(f"{study.name}: held out {k} of {n}: {label}", file=sys.stderr)

    code, done = sr.heldout(study, args.db, picked, lambda specs, seconds: _execute_sweep(
        specs, args, name=f"{study.name} held out", seconds=seconds), progress=said,
        timed_out=TIMED_OUT)  # fmt: skip
    if code != 0:
        return code
    store = open_store(args.db, readonly=True)
    try:
        held = sr.heldout_rows(store, study, done)
    finally:
        store.close()
    from ...views.figures import plot_replication

    left = [r for r in picked if r not in done]
    files = sr.write_tables(study, rows, held, out, left)
    files = [*files[:-1], *plot_replication(held, out, study.name), files[-1]]
    for f in files:
        print(f"wrote {f}", file=sys.stderr)
    print(files[-1].read_text())
    print(f"search {t1 - t0:.0f} s, held out {time.perf_counter() - t1:.0f} s of wall time "
          f"this session ({sr.heldout_seconds(study, args.db):.0f} s in all)",
          file=sys.stderr)  # fmt: skip
    return 0


def cmd_baseline(args: argparse.Namespace) -> int:
    """ORCA in a paper's simulation (its widths) or in a scenario, stored like a case."""
    from ...experiments.baseline import baseline_rows, baseline_spec

    _check_execution(args)
    positive("--seed", args.seed, 0, 2**63 - 1)
    require("orca")
    try:
        spec = baseline_spec(args.where, args.scenario, args.width, args.robots,
                             args.runs or 4, args.seed)  # fmt: skip
    except SettingsError as e:
        raise CLIError(str(e)) from None
    code, rows = _sweep_then_read(spec, args, lambda store: baseline_rows(store, spec))
    if code != 0:
        return code
    if args.json:
        print(json_text(rows))
        return 0
    print("| world | width | robots | reached all goals | steps (mean) | straight-line bound |")
    print("|---|---:|---:|---:|---:|---:|")
    for r in rows:
        steps = "–" if r["steps"] is None else f"{r['steps']:.1f}"
        print(f"| {r['world']} | {r['width']:g} | {r['robots']} | {r['converged']}/{r['runs']} | "
              f"{steps} | {r['bound']} |")  # fmt: skip
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    require("report")
    from ...views.report import ReportError, build_report

    notes = input_text("--notes", args.notes) if args.notes else None
    out = output_dir("--out", args.out)
    store = open_store(args.db, readonly=True)  # refused here, before anything is drawn
    store.close()
    try:
        files = build_report(args.db, out, notes=notes, animations=not args.no_animations,
                             sweeps={"sim1": args.sim1, "sim2": args.sim2})  # fmt: skip
    except ReportError as e:
        raise CLIError(str(e)) from None
    for f in files:
        print(f"wrote {f}")
    return 0


QUICK_HELP = (
    "run the file's quick variant instead (its [quick] table: fewer widths, trials or seeds; "
    "sim1 and sim2 take under a minute on 2 cores, the studies a few minutes); its results "
    "are stored under the variant's own name (e.g. sim1-quick), apart from the full ones"
)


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
        p.add_argument("--quick", action="store_true", help=QUICK_HELP)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")  # fmt: skip


def _file_format(module) -> str:
    """The example file in a module's docstring (the indented block after '::')."""
    doc = module.__doc__ or ""
    return doc.split("::", 1)[1].strip("\n") if "::" in doc else ""


def register(sub) -> None:
    from ...experiments import beyond as beyond_module
    from ...experiments import readings as readings_module
    from ...experiments import search as search_module
    from ...experiments import study as study_module
    from ...experiments import sweep as sweep_module

    p = sub.add_parser(
        "sweep",
        help="run a grid of runs from a sweep file into the results database",
        description=(
            "Runs every (setting, seed) of a sweep file that the database does not hold "
            "yet, storing each run when it finishes. Stop it at any time (Ctrl-C, or even "
            "kill -9): the same command resumes. The file format:"
        ),
        epilog=_file_format(sweep_module),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("file", metavar="FILE.toml",
                   help="sweep file, or a shipped sweep by name (sim1, sim2, sim1-d)")  # fmt: skip
    _execution_args(p, "results/bodyexp.db")
    p.add_argument("--dry-run", action="store_true", help="list the runs, run nothing")
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser(
        "reproduce",
        help="run (or resume) the paper's Simulation 1 or 2 and draw Fig. 7 and Fig. 8",
        description=(
            "Runs the shipped experiment (configs/sim1.toml or sim2.toml) into --db, then "
            "writes fig7 and fig8 (PNG and SVG), points.csv and points.md into --out. With "
            "16 or more runs per point the figures add 95% bootstrap intervals and the "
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
        help="a study: sensitivity (one setting at a time), readings (a factorial over "
        "the paper's open readings, checked on held-out seeds) or scenes (beyond: cases and "
        "the ORCA baseline with more robots)",
        description=(
            "Runs a study file into --db (resumable, like every sweep). A sensitivity study "
            "(shipped: sensitivity) varies each setting on its own and writes <name>.csv, "
            "<name>.md and <name>.png/.svg with the convergence rate, trials to convergence "
            "and steps per setting value. A readings study (shipped: readings) screens a "
            "(fractional) factorial over readings on a few seeds, checks the paper's five "
            "claims for each, then runs the best readings and today's defaults on the full "
            "paper sweeps with held-out seeds; it writes screening.csv, heldout.csv, "
            "effects.csv, readings.json, readings.md and effects.png/.svg. A scenes study "
            "(shipped: beyond) runs cases and the ORCA baseline in scenes of more robots and "
            "writes <name>.csv, <name>.md and <name>.png/.svg with 95% intervals. A search "
            "(shipped: search; extra bodyexp[search]) lets Optuna propose readings over "
            "every open reading, scores each as the paper's 4-run experiment, then holds "
            "out the best; it writes search.csv, heldout.csv and search.md, and resumes "
            "where it stopped. Every shipped study has a --quick variant of under a minute. "
            "The file formats:"
        ),
        epilog=_file_format(study_module)
        + "\n\nA readings file:\n\n"
        + _file_format(readings_module)
        + "\n\nA scenes file:\n\n"
        + _file_format(beyond_module)
        + "\n\nA search file:\n\n"
        + _file_format(search_module),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("file", metavar="FILE.toml", help="study file, or the name of a shipped one")
    _execution_args(p, "results/bodyexp.db")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="folder for the table and figure (default results/<name>)")  # fmt: skip
    p.add_argument(
        "--screening-only",
        action="store_true",
        help="a readings study: stop after the screening (no held-out runs)",
    )
    p.set_defaults(func=cmd_study)

    p = sub.add_parser(
        "baseline",
        help="a classical baseline (ORCA) in a paper's simulation or a scenario, stored "
        "like a case",
        description=(
            "Runs ORCA (optimal reciprocal collision avoidance, through pyrvo; extra "
            "bodyexp[orca]) at the same dt, speed limit and disc size as the learners, each "
            "robot's preferred velocity toward its goal, into --db as case 'ORCA' of a sweep "
            "named orca-<sim1|sim2|scenario>. Outcomes are bodyexp's own collision and goal "
            "tests. `bodyexp report` draws the sweeps orca-sim1 and orca-sim2 in Fig. 8. "
            "Prints, per width: how many runs (seeds) reached every goal, their mean steps, "
            "and the straight-line bound (the farthest goal at full speed)."
        ),
    )
    p.add_argument("method", choices=["orca"], help="the baseline (orca)")
    p.add_argument("where", nargs="?", default=None, metavar="sim1|sim2",
                   help="a paper simulation: its world and widths (or --scenario)")  # fmt: skip
    p.add_argument("--scenario", metavar="NAME|FILE.toml", default=None,
                   help="a shipped scenario or a scenario file instead")  # fmt: skip
    p.add_argument("--width", type=float, action="append", metavar="MM", default=None,
                   help="road width, repeatable (default: the simulation's, or 1500)")  # fmt: skip
    p.add_argument(
        "--robots",
        type=int,
        metavar="N",
        default=None,
        help="robots, for a scenario that makes any number",
    )
    p.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    p.add_argument("--json", action="store_true", help="print the rows as JSON")
    _execution_args(p, "results/bodyexp.db", quick=False)
    p.set_defaults(func=cmd_baseline)

    p = sub.add_parser(
        "report",
        help="the reproduction report of sim1 and sim2 (Markdown and a self-contained HTML page)",
        description=(
            "Reads the sim1 and sim2 sweeps from DB (run them with `bodyexp reproduce`; "
            "with --runs 16 the report adds the 16-run figures and claims) and writes "
            "reproduction.md, reproduction.html, the figures and animations into --out. "
            "The report names the sweeps it used; without them it refuses (name others "
            "with --sim1, --sim2)."
        ),
    )
    p.add_argument("db", metavar="DB", help="results database (read only)")
    p.add_argument("--out", default="report", metavar="DIR", help="output folder (default report)")
    for sim in ("sim1", "sim2"):
        p.add_argument(f"--{sim}", metavar="SWEEP", default=None,
                       help=f"the sweep to report as {'Simulation ' + sim[-1]} (default: the "
                            f"one named {sim}, and {sim}-<N>runs for N >= 16; 'none' leaves "
                            "it out)")  # fmt: skip
    p.add_argument("--notes", default=None, metavar="FILE.md",
                   help="Markdown appended to the report (a discussion)")  # fmt: skip
    p.add_argument("--no-animations", action="store_true", help="skip the animations")
    p.set_defaults(func=cmd_report)

"""Command-line commands that run experiments: sweep, reproduce, study, report."""

from __future__ import annotations

import argparse
import contextlib
import sys
from pathlib import Path

from ...experiments.spec import config_path
from ...model.config import SettingsError
from ...model.files import json_text, safe_name
from .common import (
    CLIError,
    echo,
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
    from ...experiments.sweeps.sweep import Executors, run_sweep

    name = name or spec.name
    for sp in spec if isinstance(spec, list) else [spec]:
        for extra in sp.extras():
            require(extra)
        for note in sp.notes:
            echo(f"{sp.name}: {note}", file=sys.stderr)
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
    echo(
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
        echo(f"{name}: stopped at its time budget; {stored} finished runs are kept",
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
    from ...experiments.spec import load_spec

    _check_execution(args)
    spec = load_spec(_experiment(args.file, "sweep"), quick=args.quick, runs=args.runs)
    if args.dry_run:
        for note in spec.notes:
            echo(f"{spec.name}: {note}", file=sys.stderr)
        import itertools

        from ...model.files import one_line

        keys = list(spec.axes)
        grid = itertools.product(*(spec.axes[k] for k in keys))
        for values, s in zip(grid, spec.points(), strict=True):
            axes = " ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                            for k, v in zip(keys, values, strict=True))  # fmt: skip
            for r in range(spec.runs):
                print(one_line(f"seed {spec.seed + r}: {axes} (key {s.hash})"))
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


def _experiment(name: str, kind: str | None = None) -> Path:
    try:
        path = config_path(name, kind)
    except SettingsError as e:
        raise CLIError(str(e)) from None
    return input_file("FILE", path)


def cmd_reproduce(args: argparse.Namespace) -> int:
    from ...experiments.analysis.points import sweep_points, write_tables
    from ...experiments.spec import load_spec

    _check_execution(args)
    require("figures")
    spec = load_spec(_experiment(args.experiment, "sweep"), quick=args.quick, runs=args.runs)
    out = output_dir("--out", args.out or Path("results") / safe_name(spec.name))
    from ...views.figures import paper_title, plot_paper_figures
    from ...views.report import SIMS, is_quick, reference_lines

    world = spec.axes["world.name"][0]
    sim = next((k for k, (_, w, _) in SIMS.items() if w == world), None)

    def read(store):
        points = sweep_points(store, spec)
        # Fig. 8's references (the straight-line bound, ORCA where stored), as the report's
        ref = reference_lines(store, sim, spec, {"4": points})[0] if sim else None
        return points, ref

    code, got = _sweep_then_read(spec, args, read)
    if code != 0:
        return code
    points, ref = got
    label = SIMS[sim][0] if sim else spec.name
    files = plot_paper_figures(points, out, paper_title(label, world, spec.runs, is_quick(spec)),
                               ref)  # fmt: skip
    files += list(write_tables(points, out))
    echo(Path(out / "points.md").read_text())
    for f in files:
        print(f"wrote {f}", file=sys.stderr)
    return 0


class _Runner:
    """The command line's runner of a study's sweeps (bodyexp.studies.base.Runner): its
    --db, --workers and --scheduler, progress bars and messages on stderr."""

    def __init__(self, args: argparse.Namespace):
        self.args = args

    @property
    def db(self) -> Path:
        return Path(self.args.db)

    def sweep(self, specs, name: str, seconds: float | None = None) -> int:
        return _execute_sweep(specs, self.args, name=name, seconds=seconds)

    @contextlib.contextmanager
    def store(self):
        store = open_store(self.args.db, readonly=True)
        try:
            yield store
        finally:
            store.close()

    def say(self, text: str) -> None:
        echo(text, file=sys.stderr)


#: The command line's flag of each study option.
_FLAGS = {"runs": "--runs", "screening_only": "--screening-only"}


def cmd_study(args: argparse.Namespace) -> int:
    """A study file of any kind: its kind is looked up by its declaration."""
    from ...studies import registry
    from ...studies.base import Options

    _check_execution(args)
    require("figures")
    path = _experiment(args.file, "study")
    found, data, name = registry.load(path, args.quick)
    options = Options(runs=args.runs, screening_only=args.screening_only)
    wrong = registry.refused_options(found, options)
    if wrong:
        flags = " and ".join(_FLAGS[k] for k in wrong)
        takes = ", ".join(_FLAGS[k] for k in sorted(found.takes)) or "neither"
        raise CLIError(f"{flags}: not an option of a {found.kind} study ({path} declares "
                       f"kind = {found.kind!r}; it takes {takes}): set it in its file")  # fmt: skip
    for extra in found.extras:
        require(extra)
    out = output_dir("--out", args.out or Path("results") / safe_name(name))
    if args.ledger and not args.confirm:
        raise CLIError("--ledger goes with --confirm (the seeds a confirmation runs on)")
    if args.confirm:
        from ...studies.confirm import confirm

        if args.quick or args.runs is not None:
            raise CLIError("--confirm runs the study on its ledger block's seeds: not with "
                           f"{'--quick' if args.quick else '--runs'}")  # fmt: skip
        ledger = input_file("--ledger", Path(args.ledger)) if args.ledger else None
        outcome = confirm(found, data, str(path), out, _Runner(args), options, ledger)
    else:
        outcome = found.run(data, str(path), out, _Runner(args), options)
    if outcome.code != 0:
        return outcome.code
    for f in outcome.files:
        print(f"wrote {f}", file=sys.stderr)
    if outcome.summary is not None:
        echo(outcome.summary.read_text())
    for line in outcome.notes:
        echo(line, file=sys.stderr)
    return 0


def cmd_baseline(args: argparse.Namespace) -> int:
    """ORCA in a paper's simulation (its widths) or in a scenario, stored like a case."""
    from ...experiments.sweeps.baseline import baseline_rows, baseline_spec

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
        echo(f"| {r['world']} | {r['width']:g} | {r['robots']} | {r['converged']}/{r['runs']} | "
              f"{steps} | {r['bound']} |")  # fmt: skip
    return 0


def _replay_all(store, args) -> None:
    """Replay every run of ``store``; CLIError naming each disagreement."""
    from ...experiments.sweeps.sweep import Executors
    from ...experiments.sweeps.verify import verify

    executors = Executors(getattr(args, "workers", None))
    try:
        report = verify(store, executors=executors, progress=True)
    finally:
        executors.close()
    lines = [d.line(args.db) for v in report.runs for d in v.disagreements]
    if report.interrupted:
        raise KeyboardInterrupt
    if lines:
        for line in lines[1:]:
            print(f"bodyexp: {line}", file=sys.stderr)
        raise CLIError(f"--verify: {len(report.disagreeing)} runs do not replay as stored "
                       f"(no report written): {lines[0]}")  # fmt: skip
    print(f"{args.db}: every one of {len(report.runs)} runs replayed and agrees "
          f"({len(report.skipped)} not replayed here)", file=sys.stderr)  # fmt: skip


def cmd_report(args: argparse.Namespace) -> int:
    require("report")
    from ...views.report import ReportError, build_report

    notes = input_text("--notes", args.notes) if args.notes else None
    out = output_dir("--out", args.out)
    store = open_store(args.db, readonly=True)  # refused here, before anything is drawn
    try:
        if args.verify:
            _replay_all(store, args)
    finally:
        store.close()
    try:
        files = build_report(args.db, out, notes=notes, animations=not args.no_animations,
                             sweeps={"sim1": args.sim1, "sim2": args.sim2},
                             replayed=args.verify)  # fmt: skip
    except ReportError as e:
        raise CLIError(str(e)) from None
    for f in files:
        print(f"wrote {f}")
    return 0


QUICK_HELP = (
    "run the file's quick variant instead (its [quick] table: fewer widths, trials or seeds; "
    "on an idle 2-core machine sim1 takes about 6 s and sim2 45 s after the first compile, "
    "the studies 10-100 s); its results "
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
    from ...experiments import spec as sweep_module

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
    from ...experiments.spec import shipped_files

    p.add_argument("file", metavar="FILE.toml",
                   help="sweep file, or a shipped sweep by name ("
                        + ", ".join(shipped_files("sweep")) + ")")  # fmt: skip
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

    from ...studies import registry as studies

    kinds = [studies.study(k) for k in studies.KINDS]
    files = studies.shipped()
    extras = {k.kind: k.extras for k in kinds}
    listed = ", ".join(n + (f" (extra bodyexp[{extras[kd][0]}])" if extras[kd] else "")
                       for n, kd in files.items())  # fmt: skip
    p = sub.add_parser(
        "study",
        help="a study of any kind: " + ", ".join(k.kind for k in kinds),
        description=(
            "Runs a study file into --db (resumable, like every sweep) and writes its tables "
            "and figures into --out. A study file declares its kind in its [study] table "
            f'(kind = "..."); the shipped ones: {listed}. Every shipped study has a --quick '
            "variant (its [quick] table). "
            "The kinds: " + "; ".join(f"{k.kind}: {k.title}" for k in kinds) + ". Their "
            "file formats:"
        ),
        epilog="\n\n".join(f"A {k.kind} file:\n\n{k.format}" for k in kinds if k.format),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("file", metavar="FILE.toml", help="study file, or the name of a shipped one")
    _execution_args(p, "results/bodyexp.db")
    p.add_argument("--out", metavar="DIR", default=None,
                   help="folder for the table and figure (default results/<name>)")  # fmt: skip
    p.add_argument(
        "--screening-only",
        action="store_true",
        help="a study with a screening (readings): stop after it (no held-out runs)",
    )
    p.add_argument(
        "--confirm",
        action="store_true",
        help="confirm the file's [[hypotheses]] on fresh seeds: run the study unchanged but "
        "for its seeds, the seed ledger's confirmation block of the study (seeds no study "
        "has used), stored apart under <name>-confirm; judge each hypothesis there (its "
        "effect with a 95%% interval, its one-sided test, Holm's correction over the "
        "file's hypotheses) and write <name>-confirm-confirmation.md/.csv/.json: each one "
        "confirmed or not, the exploration's numbers beside where its runs are stored "
        "(kinds learners and verdict)",
    )
    p.add_argument(
        "--ledger",
        metavar="FILE",
        default=None,
        help="with --confirm: the seed ledger to take the confirmation block from (default "
        "the one bodyexp ships: bodyexp/studies/ledger.toml)",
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
    p.add_argument(
        "--out",
        default="results/report",
        metavar="DIR",
        help="output folder (default results/report)",
    )
    for sim in ("sim1", "sim2"):
        p.add_argument(f"--{sim}", metavar="SWEEP", default=None,
                       help=f"the sweep to report as {'Simulation ' + sim[-1]} (default: the "
                            f"one named {sim}, and {sim}-<N>runs for N >= 16; 'none' leaves "
                            "it out)")  # fmt: skip
    p.add_argument("--notes", default=None, metavar="FILE.md",
                   help="Markdown appended to the report (a discussion)")  # fmt: skip
    p.add_argument("--no-animations", action="store_true", help="skip the animations")
    p.add_argument("--verify", action="store_true",
                   help="replay every run of the database first (as `bodyexp verify`), and "
                   "report only if every one agrees (exit 2 naming each disagreement)")  # fmt: skip
    p.add_argument("--workers", type=int, metavar="N",
                   help="with --verify: local worker processes (default: the cores)")  # fmt: skip
    p.set_defaults(func=cmd_report)

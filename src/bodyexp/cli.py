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
            "convergence, then the same code as plain Python (a second copy imported with "
            "numba's JIT disabled, in this process) on a shorter run, their ratio, and "
            "whether both paths give identical records on the shorter run."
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

    from . import cli_experiments, cli_views

    cli_experiments.register(sub)
    cli_views.register(sub)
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

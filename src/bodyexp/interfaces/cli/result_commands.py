"""Command-line commands that read a results database: runs (what it holds), export."""

from __future__ import annotations

import argparse

from ...model.config import CASES, WORLDS
from ...model.files import json_text, one_line
from .common import CLIError, open_store, output_dir, positive, require


def _cell(v) -> str:
    if v is None:
        return "–"
    if isinstance(v, float):
        return f"{v:g}"
    return one_line(v)


def _table(rows: list[dict], cols: list[str]) -> str:
    text = [[c for c in cols]] + [[_cell(r[c]) for c in cols] for r in rows]
    widths = [max(len(row[k]) for row in text) for k in range(len(cols))]
    return "\n".join("  ".join(v.ljust(w) for v, w in zip(row, widths, strict=True)).rstrip()
                     for row in text)  # fmt: skip


def cmd_runs(args: argparse.Namespace) -> int:
    from ...experiments.storage import catalog

    if args.limit is not None:
        positive("--limit", args.limit, 0)
    if args.seed is not None:
        positive("--seed", args.seed, 0, 2**63 - 1)
    store = open_store(args.db, readonly=True)
    try:
        sweeps = catalog.sweeps(store)
        if args.sweep is not None and args.sweep not in {s["sweep"] for s in sweeps}:
            names = ", ".join(s["sweep"] for s in sweeps) or "none"
            raise CLIError(f"--sweep {args.sweep!r}: no such sweep in {args.db} (sweeps: {names})")
        converged = {"yes": True, "no": False, None: None}[args.converged]
        rows = catalog.runs(store, sweep=args.sweep, world=args.world, width=args.width,
                            case=args.case, seed=args.seed, converged=converged)  # fmt: skip
    finally:
        store.close()
    shown = rows if args.limit is None else rows[: args.limit]
    if args.json:
        print(json_text({"sweeps": sweeps, "runs": shown, "matching_runs": len(rows)}))
        return 0
    print(f"{args.db}: {len(sweeps)} sweeps")
    if sweeps:
        print(_table(sweeps, ["sweep", "runs_per_point", "points", "stored", "total"]))
    print(f"\n{len(rows)} runs match" + (f", the first {len(shown)} shown" if len(shown) < len(rows)
                                       else ""))  # fmt: skip
    for r in shown:
        r["sweeps"] = ",".join(r["sweeps"]) or "–"
        r["changed"] = " ".join(f"{k}={v}" for k, v in r["changed"].items()) or "–"
        r["trials"] = r["trials_to_convergence"] if r["converged"] else r["trials_run"]
        r["converged"] = "yes" if r["converged"] else "no"
        r["greedy"] = "–" if r["eval_trials"] is None else f"{r['eval_goals']}/{r['eval_trials']}"
        r["sampled"] = ("–" if r["eval_sampled_trials"] is None
                        else f"{r['eval_sampled_goals']}/{r['eval_sampled_trials']}")  # fmt: skip
        r["verified"] = "no" if r["verified"] is None else f"yes ({r['verified']['version']})"
    evaluated = any(r["eval_trials"] is not None for r in shown)
    sampled = any(r["eval_sampled_trials"] is not None for r in shown)
    if shown:
        cols = ["id", "sweeps", "world", "width", "case", "seed", "converged", "trials",
                *(["greedy"] if evaluated else []), *(["sampled"] if sampled else []),
                "verified", "changed"]  # fmt: skip
        print(_table(shown, cols))
        print(
            "verified: replayed by `bodyexp verify DB --record` (by that bodyexp, and nothing "
            "of the run changed since); a run not verified is checked by reading only"
        )
    return 0


def cmd_verify(args: argparse.Namespace) -> int:
    import sys

    from ...experiments.sweeps.sweep import Executors
    from ...experiments.sweeps.verify import record, verify

    if args.sample is not None and args.runs:
        raise CLIError("give --runs or --sample, not both")
    if args.sample is not None:
        positive("--sample", args.sample, 1)
    ids = _ids(args.runs) if args.runs else None
    executors = Executors(args.workers, args.scheduler)
    try:
        store = open_store(args.db, readonly=True)
        try:
            report = verify(store, runs=ids, sample=args.sample, seed=args.seed,
                            executors=executors, progress=not args.no_progress)  # fmt: skip
        finally:
            store.close()
    finally:
        executors.close()
    for v in report.runs:
        for d in v.disagreements:
            print(one_line(d.line(args.db)))
        if v.reason:
            print(one_line(f"{args.db}: run {v.run_id}: not replayed: {v.reason}"))
    n, bad = len(report.runs), len(report.disagreeing)
    print(f"{args.db}: {n - bad - len(report.skipped)} of {n} runs replayed agree, {bad} "
          f"disagree, {len(report.skipped)} not replayed ({report.seconds:.1f} s)",
          file=sys.stderr)  # fmt: skip
    if report.interrupted:
        print("bodyexp: interrupted; nothing recorded", file=sys.stderr)
        return 130
    if args.record and not bad:
        k = record(args.db, report)
        print(f"{args.db}: {k} runs recorded as verified by this bodyexp", file=sys.stderr)
    elif args.record:
        print(f"{args.db}: nothing recorded: {bad} runs disagree", file=sys.stderr)
    return 2 if bad else 0


def _ids(text: str) -> list[int]:
    """Run ids from "3,5,8-12"."""
    out = []
    for part in text.split(","):
        lo, sep, hi = part.strip().partition("-")
        try:
            a = int(lo)
            b = int(hi) if sep else a
        except ValueError:
            raise CLIError(f"--runs {text!r}: give run ids, e.g. 3,5,8-12") from None
        if not 1 <= a <= b <= 2**63 - 1 or b - a > 1_000_000:
            raise CLIError(f"--runs {text!r}: ids in [1, 2**63) and ranges low-high")
        out.extend(range(a, b + 1))
    return out


def cmd_export(args: argparse.Namespace) -> int:
    from ...experiments.storage.export import export

    if args.format == "parquet":
        require("parquet")
    out = output_dir("--out", args.out)
    store = open_store(args.db, readonly=True)
    try:
        files = export(store, out, args.format)
    finally:
        store.close()
    for f in files:
        print(f"wrote {f}")
    return 0


def register(sub) -> None:
    p = sub.add_parser(
        "runs",
        help="list the sweeps and runs of a results database (ids for animate and plot)",
        description=(
            "Lists the database's sweeps (runs per point, points, runs stored) and its runs: "
            "id, the sweeps each belongs to, world, width, case, seed, whether it converged, "
            "trials (to convergence, or run), and the settings in which it differs from the "
            "defaults. Filters combine. Reads the database only."
        ),
    )
    p.add_argument("db", metavar="DB", help="results database")
    p.add_argument("--sweep", metavar="NAME", help="only the runs of this sweep")
    p.add_argument("--world", choices=WORLDS)
    p.add_argument("--width", type=float, metavar="MM")
    p.add_argument("--case", choices=CASES)
    p.add_argument("--seed", type=int)
    p.add_argument("--converged", choices=("yes", "no"))
    p.add_argument("--limit", type=int, metavar="N", help="show at most N runs")
    p.add_argument("--json", action="store_true", help="print {sweeps, runs} as one JSON object")
    p.set_defaults(func=cmd_runs)

    p = sub.add_parser(
        "verify",
        help="replay the runs of a results database and compare them with what it stores",
        description=(
            "A run is a function of its settings, its seed and its scenario, all stored: "
            "verify replays each run (in the scenario of its stored text: no file named "
            "by the database is opened) on --workers local processes or a Dask cluster, "
            "and compares every per-trial record, the summary columns and the evaluations "
            "with the stored ones. One line per disagreement (file, table, row, column, "
            "stored value, replayed value); exit 2 on any. Reading a database checks each "
            "value and how the values of a run fit together; only a replay shows that a "
            "run is the one its settings and seed give (a row forged whole reads as "
            "right). A run trained on a CUDA device is not replayed here, and says so. "
            "Reads the database only; --record then marks the runs that agree as verified "
            "by this bodyexp (shown by runs, export, plot and report)."
        ),
    )
    p.add_argument("db", metavar="DB", help="results database")
    p.add_argument("--runs", metavar="IDS", help="only these run ids, e.g. 3,5,8-12")
    p.add_argument("--sample", type=int, metavar="N", help="a sample of N runs (--seed)")
    p.add_argument("--seed", type=int, default=0, help="the sample's seed (default 0)")
    p.add_argument("--record", action="store_true",
                   help="mark the runs that agree as verified, in the database")  # fmt: skip
    p.add_argument("--workers", type=int, metavar="N",
                   help="local worker processes (default: the machine's cores)")  # fmt: skip
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="replay on this Dask scheduler instead")  # fmt: skip
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_verify)

    p = sub.add_parser(
        "export",
        help="write the database's runs and trials tables as Parquet or CSV",
        description=(
            "Writes runs.<fmt> (one row per run, with the sweeps it belongs to) and "
            "trials.<fmt> (one row per trial) into --out. Reads the database only."
        ),
    )
    p.add_argument("db", metavar="DB", help="results database")
    p.add_argument("--format", choices=("parquet", "csv"), default="parquet")
    p.add_argument(
        "--out",
        metavar="DIR",
        default="results/export",
        help="output folder (default results/export)",
    )
    p.set_defaults(func=cmd_export)

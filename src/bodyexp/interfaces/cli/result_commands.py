"""Command-line commands that read a results database: runs (what it holds), export."""

from __future__ import annotations

import argparse

from ...model.config import CASES, WORLDS
from ...model.files import json_text, one_line
from .common import CLIError, open_store, output_dir, require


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
    evaluated = any(r["eval_trials"] is not None for r in shown)
    if shown:
        print(_table(shown, ["id", "sweeps", "world", "width", "case", "seed", "converged",
                             "trials", *(["greedy"] if evaluated else []), "changed"]))  # fmt: skip
    return 0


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
        "export",
        help="write the database's runs and trials tables as Parquet or CSV",
        description=(
            "Writes runs.<fmt> (one row per run, with the sweeps it belongs to) and "
            "trials.<fmt> (one row per trial) into --out. Reads the database only."
        ),
    )
    p.add_argument("db", metavar="DB", help="results database")
    p.add_argument("--format", choices=("parquet", "csv"), default="parquet")
    p.add_argument("--out", metavar="DIR", default="export", help="output folder (default export)")
    p.set_defaults(func=cmd_export)

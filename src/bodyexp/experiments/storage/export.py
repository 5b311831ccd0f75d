"""Export a results database as two tables, runs (with the sweeps each run belongs to,
comma-separated) and trials, in Parquet or CSV."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ...model.files import write_csv, write_whole
from ...model.learners import BASELINES
from ...model.records import rec_float, rec_int
from ...model.words import OUTCOMES
from .store import EVALUATION_COLUMNS, RUN_COLUMNS, Store

FORMATS = ("parquet", "csv")


def _tables(store: Store) -> tuple[dict[str, list], dict[str, np.ndarray]]:
    columns = (*RUN_COLUMNS, *EVALUATION_COLUMNS, "learner", "sweeps", "settings",
               "verified_version", "verified_at")  # fmt: skip
    runs: dict[str, list] = {c: [] for c in columns}
    member = store.memberships()
    marks = store.verified()
    for r in store.runs():
        for c in (*RUN_COLUMNS, *EVALUATION_COLUMNS):
            v = r[c]
            runs[c].append(json.dumps(v) if c in ("outcomes", "request_types") else v)
        name = r.settings.get("learning", {}).get("learner", "q-table")
        runs["learner"].append(BASELINES.get(r["case_name"], name))
        runs["sweeps"].append(",".join(member.get(r["id"], [])))
        runs["settings"].append(json.dumps(r.settings, sort_keys=True))
        mark = marks.get(r["id"]) or {}  # verified by replay (bodyexp verify --record), or not
        runs["verified_version"].append(mark.get("version"))
        runs["verified_at"].append(mark.get("at"))
    # runs of different numbers of robots: the columns of the most robots, padded with -1
    # (integers) and NaN (floats) where a run has fewer
    most = max(runs["robots"], default=2)
    ints, floats = rec_int(most), rec_float(most)
    parts: dict[str, list[np.ndarray]] = {c: [] for c in ("run_id", "trial", *ints, *floats)}
    for run_id, cols in store.iter_trials():
        n = len(cols["outcome"])
        parts["run_id"].append(np.full(n, run_id, dtype=np.int64))
        parts["trial"].append(np.arange(1, n + 1, dtype=np.int64))
        for c in ints:
            parts[c].append(cols[c] if c in cols else np.full(n, -1, dtype=np.int64))
        for c in floats:
            parts[c].append(cols[c] if c in cols else np.full(n, np.nan))
    trials = {
        c: np.concatenate(v) if v else np.zeros(0, dtype=np.float64 if c in floats else np.int64)
        for c, v in parts.items()
    }
    return runs, trials


def export(store: Store, out: str | Path, fmt: str) -> list[Path]:
    """Write ``runs.<fmt>`` and ``trials.<fmt>`` into ``out``; outcomes by name."""
    if fmt not in FORMATS:
        raise ValueError(f"--format {fmt!r} is not allowed: one of {', '.join(FORMATS)}")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runs, trials = _tables(store)
    outcome = np.array(OUTCOMES)[trials["outcome"]] if len(trials["outcome"]) else np.array([])
    written = []
    if fmt == "parquet":
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            raise ValueError(
                "--format parquet needs pyarrow: pip install 'bodyexp[parquet]'"
            ) from None
        tcols = dict(trials)
        tcols["outcome"] = outcome.astype(str)
        for name, table in (("runs", pa.table(runs)), ("trials", pa.table(tcols))):
            written.append(write_whole(out / f"{name}.parquet",
                                       lambda tmp, t=table: pq.write_table(t, tmp)))  # fmt: skip
        return written
    for name, cols in (("runs", runs), ("trials", trials)):
        keys = list(cols)
        n = len(cols[keys[0]])
        rows = ([outcome[k] if (name == "trials" and c == "outcome") else _cell(cols[c][k])
                 for c in keys] for k in range(n))  # fmt: skip
        written.append(write_csv(out / f"{name}.csv", keys, rows))
    return written


def _cell(v):
    if isinstance(v, np.floating | float):
        return repr(float(v))
    if isinstance(v, np.integer):
        return int(v)
    return "" if v is None else v

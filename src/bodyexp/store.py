"""The results database: one SQLite file (WAL), the sweep driver its only writer.

A run is stored whole, in one transaction, when it has finished: its settings and their
hash, seed, package version, times, summary, and its per-trial records as one compressed
blob. A run is identified by (settings hash, seed) and is never stored twice. A killed
sweep therefore loses at most the runs in flight, and the file is never left holding a
partial run.
"""

from __future__ import annotations

import io
import json
import sqlite3
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .layout import OUTCOMES, REC_FLOAT, REC_INT

APP = "bodyexp"
SCHEMA_VERSION = 2
SQLITE_HEADER = b"SQLite format 3\x00"

SCHEMA = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE runs (
    id INTEGER PRIMARY KEY,
    settings_hash TEXT NOT NULL,
    seed INTEGER NOT NULL,
    settings TEXT NOT NULL,
    version TEXT NOT NULL,
    started TEXT NOT NULL,
    finished TEXT NOT NULL,
    status TEXT NOT NULL,
    world TEXT NOT NULL,
    width REAL NOT NULL,
    case_name TEXT NOT NULL,
    rule TEXT NOT NULL,
    converged INTEGER NOT NULL,
    trials_to_convergence INTEGER,
    steps_at_convergence REAL,
    trials_run INTEGER NOT NULL,
    env_steps INTEGER NOT NULL,
    decisions INTEGER NOT NULL,
    requests_sent INTEGER NOT NULL,
    requests_accepted INTEGER NOT NULL,
    outcomes TEXT NOT NULL,
    request_types TEXT NOT NULL,
    seconds REAL NOT NULL,
    UNIQUE (settings_hash, seed)
);
CREATE TABLE trials (run_id INTEGER PRIMARY KEY REFERENCES runs(id), records BLOB NOT NULL);
CREATE TABLE sweeps (name TEXT PRIMARY KEY, spec TEXT NOT NULL, created TEXT NOT NULL);
"""

#: Summary columns of the runs table, in the order of ``Store.runs()`` rows.
RUN_COLUMNS = (
    "id", "settings_hash", "seed", "version", "started", "finished", "status", "world",
    "width", "case_name", "rule", "converged", "trials_to_convergence",
    "steps_at_convergence", "trials_run", "env_steps", "decisions", "requests_sent",
    "requests_accepted", "outcomes", "request_types", "seconds",
)  # fmt: skip


class StoreError(Exception):
    """The database file is not a bodyexp results database, or is damaged."""


def pack_records(columns: dict[str, np.ndarray]) -> bytes:
    """Per-trial records as a compressed ``.npz`` blob, integers in their smallest type."""
    buf = io.BytesIO()
    small = {}
    for name in REC_INT:
        a = columns[name]
        hi = int(a.max()) if len(a) else 0
        lo = int(a.min()) if len(a) else 0
        for dt in (np.uint8, np.uint16, np.uint32, np.int64):
            info = np.iinfo(dt)
            if info.min <= lo and hi <= info.max:
                small[name] = a.astype(dt)
                break
    for name in REC_FLOAT:
        small[name] = columns[name]
    np.savez_compressed(buf, **small)
    return buf.getvalue()


def unpack_records(blob: bytes) -> dict[str, np.ndarray]:
    with np.load(io.BytesIO(blob), allow_pickle=False) as z:
        cols = {name: z[name].astype(np.int64) for name in REC_INT}
        cols.update({name: z[name].astype(np.float64) for name in REC_FLOAT})
    return cols


@dataclass(frozen=True)
class StoredRun:
    """One row of the runs table, with its settings."""

    row: dict
    settings: dict

    def __getitem__(self, key: str):
        return self.row[key]


class Store:
    """A bodyexp results database (created if missing; refused if foreign or damaged)."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        existed = self.path.exists() and self.path.stat().st_size > 0
        if existed:
            with open(self.path, "rb") as f:
                if f.read(16) != SQLITE_HEADER:
                    raise StoreError(
                        f"{self.path} is not an SQLite database; refusing to touch it "
                        "(give a new --db path)"
                    )
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        if existed:
            # look before touching: read-only, so a foreign file stays byte-identical
            self.db = sqlite3.connect(f"file:{self.path}?mode=ro", uri=True, timeout=30)
            try:
                self._check()
            except sqlite3.DatabaseError as e:
                raise StoreError(f"{self.path} is damaged or not a database: {e}") from None
            finally:
                self.db.close()
        self.db = sqlite3.connect(self.path, timeout=30, isolation_level=None)
        try:
            self.db.execute("PRAGMA journal_mode=WAL")
            self.db.execute("PRAGMA synchronous=NORMAL")
            if not existed:
                self._create()
        except sqlite3.DatabaseError as e:
            self.db.close()
            raise StoreError(f"{self.path} is damaged or not a database: {e}") from None

    def _create(self) -> None:
        with self.transaction():
            for stmt in SCHEMA.split(";"):
                if stmt.strip():
                    self.db.execute(stmt)
            self.db.execute("INSERT INTO meta VALUES ('app', ?), ('schema', ?)",
                            (APP, str(SCHEMA_VERSION)))  # fmt: skip

    def _check(self) -> None:
        try:
            meta = dict(self.db.execute("SELECT key, value FROM meta").fetchall())
        except sqlite3.OperationalError:
            meta = {}
        if meta.get("app") != APP:
            raise StoreError(
                f"{self.path} is an SQLite database but not a bodyexp results database; "
                "refusing to touch it (give a new --db path)"
            )
        if meta.get("schema") != str(SCHEMA_VERSION):
            raise StoreError(
                f"{self.path} has schema {meta.get('schema')}, this bodyexp reads {SCHEMA_VERSION}"
            )
        ok = self.db.execute("PRAGMA quick_check").fetchone()[0]
        if ok != "ok":
            raise StoreError(f"{self.path} failed its integrity check: {ok}")

    def transaction(self):
        return _Transaction(self.db)

    def close(self) -> None:
        self.db.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # --- writing -------------------------------------------------------------------
    def add_run(self, payload: dict) -> bool:
        """Store one finished run (see :func:`bodyexp.sweep.execute`); False if it was
        already there."""
        s = payload["summary"]
        st = payload["settings"]
        with self.transaction():
            cur = self.db.execute(
                "INSERT OR IGNORE INTO runs (settings_hash, seed, settings, version, started,"
                " finished, status, world, width, case_name, rule, converged,"
                " trials_to_convergence, steps_at_convergence, trials_run, env_steps,"
                " decisions, requests_sent, requests_accepted, outcomes, request_types, seconds)"
                " VALUES (?,?,?,?,?,?,'done',?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)",
                (
                    s["settings_hash"], s["seed"], json.dumps(st, sort_keys=True),
                    s["version"], payload["started"], payload["finished"],
                    st["world"]["name"], st["world"]["width"], st["case"]["name"],
                    st["adjustment"]["rule"], int(s["converged"]),
                    s["trials_to_convergence"], s["steps_at_convergence"], s["trials_run"],
                    s["env_steps"], s["decisions"], s["requests_sent"],
                    s["requests_accepted"], json.dumps(s["outcomes"]),
                    json.dumps(s["request_types"]), s["seconds"],
                ),
            )  # fmt: skip
            if cur.rowcount == 0:
                return False
            self.db.execute("INSERT INTO trials VALUES (?, ?)",
                            (cur.lastrowid, payload["records"]))  # fmt: skip
        return True

    def add_sweep(self, name: str, spec: dict, created: str) -> None:
        with self.transaction():
            self.db.execute("INSERT OR REPLACE INTO sweeps VALUES (?, ?, ?)",
                            (name, json.dumps(spec, sort_keys=True), created))  # fmt: skip

    # --- reading -------------------------------------------------------------------
    def done_keys(self) -> set[tuple[str, int]]:
        rows = self.db.execute("SELECT settings_hash, seed FROM runs WHERE status = 'done'")
        return {(h, int(s)) for h, s in rows}

    def runs(self, keys: Iterable[tuple[str, int]] | None = None) -> list[StoredRun]:
        """Stored runs (all, or those with the given (settings hash, seed) keys)."""
        cols = ", ".join(RUN_COLUMNS)
        sql = f"SELECT {cols}, settings FROM runs"
        want = set(keys) if keys is not None else None
        params: list = []
        if want is not None:
            hashes = sorted({h for h, _ in want})
            sql += f" WHERE settings_hash IN ({', '.join('?' * len(hashes))})"
            params = hashes
        rows = self.db.execute(sql + " ORDER BY id", params).fetchall()
        runs = [_stored(r) for r in rows]
        if want is None:
            return runs
        return [r for r in runs if (r["settings_hash"], r["seed"]) in want]

    def run(self, run_id: int) -> StoredRun:
        cols = ", ".join(RUN_COLUMNS)
        r = self.db.execute(f"SELECT {cols}, settings FROM runs WHERE id = ?", (run_id,)).fetchone()
        if r is None:
            raise StoreError(f"no run with id {run_id} in {self.path}")
        return _stored(r)

    def records(self, run_id: int) -> dict[str, np.ndarray]:
        row = self.db.execute("SELECT records FROM trials WHERE run_id = ?", (run_id,)).fetchone()
        if row is None:
            raise StoreError(f"no records for run {run_id} in {self.path}")
        return unpack_records(row[0])

    def sweeps(self) -> dict[str, dict]:
        rows = self.db.execute("SELECT name, spec FROM sweeps ORDER BY created").fetchall()
        return {name: json.loads(spec) for name, spec in rows}

    def iter_trials(self) -> Iterator[tuple[int, dict[str, np.ndarray]]]:
        for run_id, blob in self.db.execute("SELECT run_id, records FROM trials ORDER BY run_id"):
            yield run_id, unpack_records(blob)


def _stored(r: tuple) -> StoredRun:
    """A runs-table row (RUN_COLUMNS, then settings) as a StoredRun."""
    row = dict(zip(RUN_COLUMNS, r[:-1], strict=True))
    row["outcomes"] = json.loads(row["outcomes"])
    row["request_types"] = json.loads(row["request_types"])
    return StoredRun(row, json.loads(r[-1]))


class _Transaction:
    def __init__(self, db: sqlite3.Connection):
        self.db = db

    def __enter__(self):
        self.db.execute("BEGIN IMMEDIATE")
        return self.db

    def __exit__(self, typ, value, tb):
        self.db.execute("COMMIT" if typ is None else "ROLLBACK")


def outcome_names(codes: np.ndarray) -> np.ndarray:
    return np.array(OUTCOMES)[codes]

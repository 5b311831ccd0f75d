"""The results database: one SQLite file (WAL), the sweep driver its only writer.

A run is stored whole, in one transaction, when it has finished: its settings and their
hash, seed, package version, times, summary, and its per-trial records as one compressed
blob. A run is identified by (settings hash, seed) and is never stored twice. A killed
sweep therefore loses at most the runs in flight, and the file is never left holding a
partial run.
"""

from __future__ import annotations

import collections
import hashlib
import io
import json
import os
import socket
import sqlite3
import stat
import time
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from ...model.errors import SettingsError
from ...model.files import check_path_text, one_line
from ...model.words import OUTCOMES
from . import integrity
from .integrity import BadValue

APP = "bodyexp"
SCHEMA_VERSION = 6
#: Older schemas this bodyexp reads, each brought to this one when its file is opened
#: for writing: 5 is 6 without the verified table (no run recorded as replayed); 4 is 5
#: with keys of version 1 (every setting in a run's key, read or not: :mod:`.migrate`) and
#: an evaluations table of one play a run; 3 is 4 without the evaluations table (read as
#: a file whose runs have no evaluation).
OLDER = ("3", "4", "5")
#: The tables each older schema lacks (made empty when it is migrated).
UPGRADES = {"3": ("evaluations", "verified"), "4": ("verified",), "5": ("verified",)}
#: The schemas whose evaluations table has no ``play`` column (one play a run, the
#: one of ``run.evaluation_temperature``): rebuilt with it when migrated.
ONE_PLAY = ("4",)
#: The schemas whose runs' keys are of version 1 (read as their keys of version 2).
KEYS_V1 = ("3", "4")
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
    robots INTEGER NOT NULL,
    scenario TEXT NOT NULL,
    UNIQUE (settings_hash, seed)
);
CREATE TABLE trials (run_id INTEGER PRIMARY KEY REFERENCES runs(id), records BLOB NOT NULL);
CREATE TABLE evaluations (
    run_id INTEGER NOT NULL REFERENCES runs(id),
    play TEXT NOT NULL,
    trials INTEGER NOT NULL,
    goals INTEGER NOT NULL,
    steps REAL,
    PRIMARY KEY (run_id, play)
);
CREATE TABLE sweeps (name TEXT PRIMARY KEY, spec TEXT NOT NULL, created TEXT NOT NULL);
CREATE TABLE sweep_runs (
    sweep TEXT NOT NULL REFERENCES sweeps(name),
    settings_hash TEXT NOT NULL,
    seed INTEGER NOT NULL,
    PRIMARY KEY (sweep, settings_hash, seed)
);
CREATE INDEX sweep_runs_run ON sweep_runs (settings_hash, seed);
CREATE TABLE verified (
    run_id INTEGER PRIMARY KEY REFERENCES runs(id),
    version TEXT NOT NULL,
    at TEXT NOT NULL,
    digest TEXT NOT NULL
);
CREATE TABLE lock (
    id INTEGER PRIMARY KEY CHECK (id = 1),
    pid INTEGER NOT NULL,
    host TEXT NOT NULL,
    command TEXT NOT NULL,
    since TEXT NOT NULL
);
"""

#: Summary columns of the runs table, in the order of ``Store.runs()`` rows.
RUN_COLUMNS = (
    "id", "settings_hash", "seed", "version", "started", "finished", "status", "world",
    "width", "case_name", "rule", "converged", "trials_to_convergence",
    "steps_at_convergence", "trials_run", "env_steps", "decisions", "requests_sent",
    "requests_accepted", "outcomes", "request_types", "seconds", "robots",
)  # fmt: skip
#: The evaluation of a run (``run.evaluation_trials``), as the columns of its row: None
#: where the run has none. ``eval_*`` is the play of ``run.evaluation_temperature`` (its
#: most probable or highest-valued action at 0: "greedy"; else "boltzmann"),
#: ``eval_sampled_*`` a policy learner's own draws ("sampled").
EVALUATION_COLUMNS = ("eval_trials", "eval_goals", "eval_steps", "eval_sampled_trials",
                      "eval_sampled_goals", "eval_sampled_steps")  # fmt: skip
#: Seconds a writer waits for another one to finish its transaction.
BUSY_TIMEOUT = 30.0


#: The evaluations table of schema 4: one play a run, keyed by the run.
EVALUATIONS_4 = """CREATE TABLE evaluations (
    run_id INTEGER PRIMARY KEY REFERENCES runs(id),
    trials INTEGER NOT NULL,
    goals INTEGER NOT NULL,
    steps REAL
)"""


def _ddl(schema: str, table: str) -> str:
    """The CREATE statement of ``table`` in ``schema``."""
    return next(s for s in schema.split(";") if s.strip().startswith(f"CREATE TABLE {table} "))


#: The schema of each version this bodyexp reads: 6 (this one), 5 (no verified table), 4
#: (and the evaluations table of one play a run) and 3 (no evaluations table either).
_SCHEMA_5 = SCHEMA.replace(_ddl(SCHEMA, "verified") + ";", "")
_SCHEMA_4 = _SCHEMA_5.replace(_ddl(SCHEMA, "evaluations"), "\n" + EVALUATIONS_4)
SCHEMAS = {
    "6": SCHEMA,
    "5": _SCHEMA_5,
    "4": _SCHEMA_4,
    "3": _SCHEMA_4.replace(_ddl(_SCHEMA_4, "evaluations") + ";", ""),
}


def _sql_of(text: str | None) -> str | None:
    return None if text is None else " ".join(text.split())


def _master(schema: str) -> list[tuple]:
    """Every object of ``sqlite_master`` that ``schema`` makes, in the order it makes them:
    (type, name, table, SQL with its whitespace collapsed; None for SQLite's own indexes
    of keys)."""
    db = sqlite3.connect(":memory:")
    try:
        db.executescript(schema)
        return [(t, n, tb, _sql_of(sql)) for t, n, tb, sql in
                db.execute("SELECT type, name, tbl_name, sql FROM sqlite_master")]  # fmt: skip
    finally:
        db.close()


#: The objects of each schema version's file, in the order they are made, and as a whole
#: (compared with a file's before any use: a table, index, trigger or view that is not one
#: of them, whatever its name and made through ``writable_schema`` too, or one declared
#: otherwise, is refused).
ORDERS = {version: _master(text) for version, text in SCHEMAS.items()}
MASTERS = {version: collections.Counter(objs) for version, objs in ORDERS.items()}


class StoreError(Exception):
    """The database file is not a bodyexp results database, is damaged, or cannot be
    opened as asked; the message says which."""


class StoreBusy(StoreError):
    """Another live process is running a sweep into the same database."""


def pack_records(columns: dict[str, np.ndarray]) -> bytes:
    """Per-trial records (any number of robots) as a compressed ``.npz`` blob, integers
    in their smallest type, columns in their order."""
    buf = io.BytesIO()
    small = {}
    for name, a in columns.items():
        if a.dtype.kind in "iu":
            hi = int(a.max()) if len(a) else 0
            lo = int(a.min()) if len(a) else 0
            for dt in (np.uint8, np.uint16, np.uint32, np.int64):
                info = np.iinfo(dt)
                if info.min <= lo and hi <= info.max:
                    small[name] = a.astype(dt)
                    break
        else:
            small[name] = a
    np.savez_compressed(buf, **small)
    return buf.getvalue()


def _clean(text: str, limit: int = 60) -> str:
    """Text from a file on one line: control characters shown as escapes, bounded."""
    out = one_line(text)
    return out if len(out) <= limit else out[: limit - 1] + "…"


@dataclass(frozen=True)
class StoredRun:
    """One row of the runs table, with its settings."""

    row: dict
    settings: dict
    #: The text of the scenario the run was made in (a replay builds its world from it).
    scenario: str = ""

    def __getitem__(self, key: str):
        return self.row[key]


class Store:
    """A bodyexp results database.

    Args:
        path: the SQLite file. Opened for writing (the default) it is created if missing;
            a foreign, damaged or unreadable file is refused untouched.
        readonly: open for reading only: the file must exist, and nothing is ever
            written to it or beside it.
    """

    def __init__(self, path: str | Path, *, readonly: bool = False):
        self.path = Path(path)
        self.readonly = readonly
        existed = _check_path(self.path, readonly)
        beside = {p for p in _siblings(self.path) if p.exists()}
        self._beside = beside
        self.db: sqlite3.Connection | None = None
        self.schema = str(SCHEMA_VERSION)
        #: What the database's runs hold: version 1 keys are read as their version 2 keys
        #: (old key -> key, filled as rows are read).
        self._rekeyed: dict[str, str] = {}
        try:
            if existed:
                # look before touching: read-only, so a foreign file stays byte-identical
                self.db = _connect_ro(self.path)
                try:
                    # a database with no table yet is one another sweep is creating this
                    # moment (or an empty file): for writing, it is created or checked below
                    blank = not readonly and self._blank()
                    if not blank:
                        self._check()
                    if not blank and not readonly and self.schema in KEYS_V1:
                        self._migratable()
                except sqlite3.DatabaseError as e:
                    raise StoreError(f"{self.path} is damaged or not a database: {e}") from None
                if readonly:
                    return
                self.db.close()
                self.db = None
                existed = not blank
            self.db = sqlite3.connect(self.path, timeout=BUSY_TIMEOUT, isolation_level=None)
            _retry_locked(lambda: self.db.execute("PRAGMA journal_mode=WAL"))
            self.db.execute("PRAGMA synchronous=NORMAL")
            with self.transaction():
                # created inside one immediate transaction: two processes that start at
                # once never both create the schema
                exists = self.db.execute(
                    "SELECT count(*) FROM sqlite_master WHERE name = 'meta'"
                ).fetchone()[0]
                if not exists:
                    self._create()
            if exists and not existed:  # made by another process a moment ago
                self._check()
            if self.schema != str(SCHEMA_VERSION):
                self._upgrade()
        except (sqlite3.DatabaseError, StoreError) as e:
            self._abandon(beside)
            if isinstance(e, StoreError):
                raise
            raise StoreError(_explain(self.path, e)) from None
        except BaseException:
            self._abandon(beside)
            raise

    def _abandon(self, beside: set[Path]) -> None:
        """Close, and remove the -wal and -shm files this object created."""
        if self.db is not None:
            self.db.close()
            self.db = None
        for p in _siblings(self.path):
            if p not in beside and p.exists():
                try:
                    p.unlink()
                except OSError:  # pragma: no cover
                    pass

    def _create(self) -> None:
        for stmt in SCHEMA.split(";"):
            if stmt.strip():
                self.db.execute(stmt)
        self.db.execute("INSERT INTO meta VALUES ('app', ?), ('schema', ?)",
                        (APP, str(SCHEMA_VERSION)))  # fmt: skip
        self.schema = str(SCHEMA_VERSION)

    def _migratable(self) -> None:
        """Refuse, before anything is written, a file whose keys cannot be migrated."""
        from .migrate import MigrationError, migrate_keys

        try:
            migrate_keys(self.db, write=False)
        except MigrationError as e:
            raise StoreError(f"{self.path}: {e}") from None

    @property
    def keys(self) -> int:
        """The version of the keys the file's runs are stored under (1 or 2)."""
        return 1 if self.schema in KEYS_V1 else 2

    def _upgrade(self) -> None:
        """An older schema's file brought to this one (in one transaction: another
        process may be doing the same at this moment): the table it lacks, and its runs'
        keys migrated to version 2 (:func:`.migrate.migrate_keys`)."""
        from .migrate import MigrationError, migrate_keys

        with self.transaction():
            schema = self.db.execute("SELECT value FROM meta WHERE key = 'schema'").fetchone()[0]
            for table in UPGRADES.get(schema, ()):
                self.db.execute(_ddl(SCHEMA, table))
            if schema in ONE_PLAY:  # the table rebuilt with each row's play named
                self.db.execute("ALTER TABLE evaluations RENAME TO evaluations_one_play")
                self.db.execute(_ddl(SCHEMA, "evaluations"))
                self.db.execute(
                    "INSERT INTO evaluations SELECT e.run_id, CASE WHEN coalesce(json_extract("
                    "r.settings, '$.run.evaluation_temperature'), 0) = 0 THEN 'greedy' ELSE "
                    "'boltzmann' END, e.trials, e.goals, e.steps FROM evaluations_one_play e "
                    "JOIN runs r ON r.id = e.run_id"
                )  # fmt: skip
                self.db.execute("DROP TABLE evaluations_one_play")
            if schema in KEYS_V1:
                try:
                    migrate_keys(self.db)
                except MigrationError as e:
                    raise StoreError(f"{self.path}: {e}") from None
            if schema in OLDER:
                self.db.execute("UPDATE meta SET value = ? WHERE key = 'schema'",
                                (str(SCHEMA_VERSION),))  # fmt: skip
        self.schema = str(SCHEMA_VERSION)

    @property
    def _evaluations(self) -> bool:
        """Whether the file has the evaluations table (not one of schema 3 read only)."""
        return self.db.execute("SELECT count(*) FROM sqlite_master WHERE type = 'table' AND "
                               "name = 'evaluations'").fetchone()[0] > 0  # fmt: skip

    def _blank(self) -> bool:
        """Whether the database has no table, index or view at all."""
        return self.db.execute("SELECT count(*) FROM sqlite_master").fetchone()[0] == 0

    def _check(self) -> None:
        try:
            meta = dict(self.db.execute("SELECT key, value FROM meta").fetchall())
        except sqlite3.OperationalError as e:
            if "no such table" not in str(e):
                raise StoreError(_explain(self.path, e)) from None
            meta = {}
        if meta.get("app") != APP:
            raise StoreError(
                f"{self.path} is an SQLite database but not a bodyexp results database; "
                "refusing to touch it (name another database)"
            )
        self.schema = meta.get("schema")
        if self.schema != str(SCHEMA_VERSION) and self.schema not in OLDER:
            raise StoreError(
                f"{self.path} has schema {meta.get('schema')} (an older bodyexp, whose runs "
                f"differ); this bodyexp reads schema {SCHEMA_VERSION}: name another database"
            )
        ok = self.db.execute("PRAGMA quick_check").fetchone()[0]
        if ok != "ok":
            raise StoreError(f"{self.path} failed its integrity check: {' '.join(ok.split())}")
        self._check_objects()

    def _check_objects(self) -> None:
        """Every object of the file's ``sqlite_master`` against those its schema version
        makes (:data:`MASTERS`): type, name, table and SQL, as a whole."""
        have = collections.Counter(
            (t, n, tb, _sql_of(sql)) for t, n, tb, sql in
            self.db.execute("SELECT type, name, tbl_name, sql FROM sqlite_master"))  # fmt: skip
        want = MASTERS[self.schema]
        if have == want:
            return
        names = {(obj[0], obj[1]) for obj in want}
        for kind, name, *_ in sorted(have - want, key=repr):
            if (kind, name) not in names:
                # a trigger or a view could change what is written or read: only the
                # schema's own objects (and SQLite's) are allowed
                raise StoreError(
                    f"{self.path}: has a {_clean(str(kind))} {_clean(str(name))!r} that a "
                    "bodyexp database does not have (it could change what is stored or read): "
                    "refusing to use it"
                )
        order = {obj[:2]: k for k, obj in enumerate(ORDERS[self.schema])}
        for kind, name, *_ in sorted(want - have, key=lambda o: order[o[:2]]):
            if not any(h[0] == kind and h[1] == name for h in have):
                raise StoreError(f"{self.path}: {kind} {name} is missing (a damaged or altered "
                                 "database)")  # fmt: skip
            if kind == "table":
                expected = self._columns_of(SCHEMAS[self.schema], name)
                got = [(c[1], c[2], c[3]) for c in self.db.execute(f"PRAGMA table_info({name})")]
                missing = [c[0] for c in expected if c not in got]
                extra = [c[0] for c in got if c not in expected]
                if missing or extra:
                    raise StoreError(
                        f"{self.path}: table {name} does not have the columns of a bodyexp "
                        f"database (missing or of another type: {', '.join(missing) or 'none'}"
                        f"; unknown: {', '.join(extra) or 'none'})"
                    )
            raise StoreError(
                f"{self.path}: {kind} {name} is not declared as in a bodyexp database (its keys "
                "or constraints differ: a table recreated without them could hold duplicated "
                "or unrelated rows); refusing to use it"
            )

    @staticmethod
    def _columns_of(schema: str, table: str) -> list[tuple]:
        """(name, type, not null) of each column of ``table`` in ``schema``."""
        db = sqlite3.connect(":memory:")
        try:
            db.executescript(schema)
            return [(c[1], c[2], c[3]) for c in db.execute(f"PRAGMA table_info({table})")]
        finally:
            db.close()

    def transaction(self):
        return _Transaction(self.db)

    def close(self) -> None:
        if self.db is not None:
            self.db.close()
            self.db = None

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # --- writing -------------------------------------------------------------------
    def add_run(self, payload: dict) -> bool:
        """Store one finished run (see :func:`bodyexp.experiments.sweeps.sweep.execute`);
        False if it was already there. Checked first as a reader checks a stored run (its row, its
        evaluations, its records): what a reading command would refuse is not stored."""
        s = payload["summary"]
        st = payload["settings"]
        self._checked(_as_read, payload)
        with self.transaction():
            cur = self.db.execute(
                "INSERT OR IGNORE INTO runs (settings_hash, seed, settings, version, started,"
                " finished, status, world, width, case_name, rule, converged,"
                " trials_to_convergence, steps_at_convergence, trials_run, env_steps,"
                " decisions, requests_sent, requests_accepted, outcomes, request_types, seconds,"
                " robots, scenario)"
                " VALUES (?,?,?,?,?,?,'done',?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)",
                (
                    s["settings_hash"], s["seed"], json.dumps(st, sort_keys=True),
                    s["version"], payload["started"], payload["finished"],
                    st["world"]["name"], st["world"]["width"], st["case"]["name"],
                    st["adjustment"]["rule"], int(s["converged"]),
                    s["trials_to_convergence"], s["steps_at_convergence"], s["trials_run"],
                    s["env_steps"], s["decisions"], s["requests_sent"],
                    s["requests_accepted"], json.dumps(s["outcomes"]),
                    json.dumps(s["request_types"]), s["seconds"], s["robots"],
                    payload["scenario"],
                ),
            )  # fmt: skip
            if cur.rowcount == 0:
                return False
            self.db.execute("INSERT INTO trials VALUES (?, ?)",
                            (cur.lastrowid, payload["records"]))  # fmt: skip
            ev = s.get("evaluation")
            if ev is not None:
                play = integrity.primary_play(st["run"].get("evaluation_temperature", 0.0))
                row = (cur.lastrowid, play, ev["trials"], ev["goals"], ev["steps"])
                self.db.execute("INSERT INTO evaluations VALUES (?, ?, ?, ?, ?)", row)
            sampled = s.get("sampled")
            if sampled is not None:
                row = (cur.lastrowid, integrity.SAMPLED, sampled["trials"], sampled["goals"],
                       sampled["steps"])  # fmt: skip
                self.db.execute("INSERT INTO evaluations VALUES (?, ?, ?, ?, ?)", row)
        return True

    def add_sweep(self, name: str, spec: dict, created: str,
                  keys: Iterable[tuple[str, int]]) -> None:  # fmt: skip
        """Record a sweep and the (settings hash, seed) of every run it holds; checked first
        as a reader checks a stored sweep. A sweep of that name of other runs is refused
        (the record would say another sweep's runs were its own); one of the same runs
        written otherwise takes the new spec."""
        text = json.dumps(spec, sort_keys=True)
        self._checked(integrity.sweep_spec, name, text, created)
        keys = set(keys)
        if self.db.execute("SELECT 1 FROM sweeps WHERE name = ?", (name,)).fetchone():
            old = {(h, seed) for _, h, seed in self._members(name)}
            if old != keys:
                raise StoreError(
                    f"{self.path} holds a sweep {_clean(name)!r} of other runs ({len(old)} runs; "
                    f"this one has {len(keys)}: other axes, seeds or settings): give this one "
                    "another name (sweep.name), or another database"
                )
        with self.transaction():
            self.db.execute("INSERT OR REPLACE INTO sweeps VALUES (?, ?, ?)",
                            (name, json.dumps(spec, sort_keys=True), created))  # fmt: skip
            self.db.execute("DELETE FROM sweep_runs WHERE sweep = ?", (name,))
            self.db.executemany("INSERT OR IGNORE INTO sweep_runs VALUES (?, ?, ?)",
                                [(name, h, seed) for h, seed in keys])  # fmt: skip

    def record_verified(self, run_ids: Iterable[int], version: str) -> None:
        """Mark runs as verified by replay (by bodyexp ``version``, now), each with the
        digest of what was verified (:meth:`digest`)."""
        at = _now()
        with self.transaction():
            rows = [(rid, version, at, self.digest(rid)) for rid in run_ids]
            self.db.executemany("INSERT OR REPLACE INTO verified VALUES (?, ?, ?, ?)", rows)

    def digest(self, run_id: int) -> str:
        """A digest of everything stored of a run: its row, its records, its evaluations."""
        h = hashlib.sha256()
        row = self.db.execute("SELECT * FROM runs WHERE id = ?", (run_id,)).fetchone()
        rec = self.db.execute("SELECT records FROM trials WHERE run_id = ?", (run_id,)).fetchone()
        h.update(json.dumps(row, default=str).encode())
        h.update(rec[0] if rec and isinstance(rec[0], bytes) else b"")
        if self._evaluations:
            evs = self.db.execute("SELECT * FROM evaluations WHERE run_id = ? ORDER BY rowid",
                                  (run_id,)).fetchall()  # fmt: skip
            h.update(json.dumps(evs, default=str).encode())
        return h.hexdigest()

    def verified(self) -> dict[int, dict[str, str]]:
        """The runs marked as verified by replay whose stored row, records and
        evaluations are still those that were verified: id -> {version, at}. A mark is
        what the bodyexp that replayed said; in a file from someone else, only a replay
        of one's own proves a run."""
        if self.schema in OLDER:
            return {}
        out = {}
        for rid, version, at, digest in self.db.execute("SELECT * FROM verified"):
            if isinstance(rid, int) and isinstance(version, str) and isinstance(at, str) \
                    and digest == self.digest(rid):  # fmt: skip
                out[rid] = {"version": _clean(version, 40), "at": _clean(at, 40)}
        return out

    def claim(self, command: str) -> None:
        """Mark the database as written by this process (``command`` says by what).

        Raises:
            StoreBusy: another live process holds it; the message names that process.
        """
        host = socket.gethostname()
        with self.transaction():
            row = self.db.execute("SELECT pid, host, command, since FROM lock").fetchone()
            if row is not None and not (row[0] == os.getpid() and row[1] == host):
                pid, other_host, other, since = row
                if other_host != host or _alive(pid):
                    where = f"pid {pid}" + (f" on {other_host}" if other_host != host else "")
                    raise StoreBusy(
                        f"{self.path} is in use by `{other}` ({where}, since {since}); wait "
                        "for it to finish or give another --db"
                        + ("" if other_host == host else
                           f"; if nothing runs on {other_host} any more: "
                           f"sqlite3 {self.path} 'DELETE FROM lock'")
                    )  # fmt: skip
            self.db.execute("INSERT OR REPLACE INTO lock VALUES (1, ?, ?, ?, ?)",
                            (os.getpid(), host, command, _now()))  # fmt: skip

    def release(self) -> None:
        """Undo :meth:`claim` (nothing if this process does not hold the database)."""
        with self.transaction():
            self.db.execute("DELETE FROM lock WHERE pid = ? AND host = ?",
                            (os.getpid(), socket.gethostname()))  # fmt: skip

    # --- reading -------------------------------------------------------------------
    def _checked(self, check, *args):
        """``check(*args)``; a bad value read is a StoreError naming the file, table, row
        and column."""
        try:
            return check(*args)
        except BadValue as e:
            raise StoreError(f"{self.path}: {e}") from None

    def done_keys(self) -> set[tuple[str, int]]:
        if self.keys != 2:
            return {(r["settings_hash"], r["seed"]) for r in self.runs()}
        rows = self.db.execute("SELECT id, settings_hash, seed FROM runs WHERE status = 'done'")
        out = set()
        for rid, h, seed in rows:
            self._checked(integrity.text, "runs", rid, "settings_hash", h, r"[0-9a-f]{16}")
            self._checked(integrity.integer, "runs", rid, "seed", seed, 0, 2**63 - 1)
            out.add((h, seed))
        return out

    def runs(self, keys: Iterable[tuple[str, int]] | None = None, *,
             against_records: bool = False) -> list[StoredRun]:  # fmt: skip
        """Stored runs: all (in the order they were stored), or those with the given
        (settings hash, seed) keys, ordered by settings hash, then seed. Each row is
        checked on its own and against its settings; ``against_records`` checks it
        against its per-trial records too (its totals, its convergence: what is shown of
        the run is what its trials hold), at the cost of reading them."""
        sql = self._select()
        want = set(keys) if keys is not None else None
        params: list = []
        if want is not None and self.keys == 2:
            hashes = sorted({h for h, _ in want})
            sql += f" WHERE runs.settings_hash IN ({', '.join('?' * len(hashes))})"
            params = hashes
        rows = self.db.execute(sql + " ORDER BY runs.id", params).fetchall()
        plays = self._plays()
        runs = [self._stored(r, plays) for r in rows]
        if self.keys != 2:  # runs that are one under today's keys: the first stored
            first: dict[tuple[str, int], StoredRun] = {}
            for r in runs:
                first.setdefault((r["settings_hash"], r["seed"]), r)
            runs = [r for r in runs if first[r["settings_hash"], r["seed"]] is r]
        if want is not None:
            runs = [r for r in runs if (r["settings_hash"], r["seed"]) in want]
        if against_records:
            for r in runs:
                self._records(r)
        if want is None:
            return runs
        # in an order of their own, not of when they were stored (which depends on the
        # workers): every number computed from them is the same in any database
        return sorted(runs, key=lambda r: (r["settings_hash"], r["seed"]))

    def _select(self) -> str:
        """SELECT of the runs' rows: RUN_COLUMNS, settings, scenario."""
        cols = ", ".join(f"runs.{c}" for c in (*RUN_COLUMNS, "settings", "scenario"))
        return f"SELECT {cols} FROM runs"

    def _plays(self, run_id: int | None = None) -> dict[int, list[tuple]]:
        """The evaluations table's rows (of one run, or all), by run: (rowid, play,
        trials, goals, steps); a file of one play a run (schema 3, 4) names none."""
        if not self._evaluations:
            return {}
        play = "play" if self.schema not in ONE_PLAY else "NULL"
        sql = f"SELECT rowid, run_id, {play}, trials, goals, steps FROM evaluations"
        where = "" if run_id is None else " WHERE run_id = ?"
        args = () if run_id is None else (run_id,)
        rows = self.db.execute(f"{sql}{where} ORDER BY rowid", args)
        out: dict[int, list[tuple]] = {}
        for rowid, rid, *rest in rows:
            out.setdefault(rid, []).append((rowid, *rest))
        return out

    def run(self, run_id: int) -> StoredRun:
        r = self.db.execute(self._select() + " WHERE runs.id = ?", (run_id,)).fetchone()
        if r is None:
            raise StoreError(f"no run with id {run_id} in {self.path}")
        return self._stored(r, self._plays(run_id))

    def _stored(self, r: tuple, plays: dict[int, list[tuple]]) -> StoredRun:
        """A runs-table row as a StoredRun, checked (with its key of version 2) with its
        evaluations."""
        run = self._checked(_stored, r, plays.get(r[0], []), self.keys)
        if self.keys != 2:
            self._rekeyed[r[RUN_COLUMNS.index("settings_hash")]] = run["settings_hash"]
        return run

    def scenario(self, run_id: int) -> str:
        """The text of the scenario file the run was made in."""
        row = self.db.execute("SELECT scenario FROM runs WHERE id = ?", (run_id,)).fetchone()
        if row is None:
            raise StoreError(f"no run with id {run_id} in {self.path}")
        return self._checked(integrity.text, "runs", run_id, "scenario", row[0], None, 10**7)

    def records(self, run_id: int) -> dict[str, np.ndarray]:
        """The per-trial records of a run, checked against its row (see
        :func:`bodyexp.experiments.storage.integrity.records`)."""
        return self._records(self.run(run_id))

    def _records(self, run: StoredRun) -> dict[str, np.ndarray]:
        from ...model.runs.memory import available_memory

        row = self.db.execute("SELECT records FROM trials WHERE run_id = ?",
                              (run["id"],)).fetchone()  # fmt: skip
        if row is None:
            raise StoreError(f"{self.path}: table trials has no row for run {run['id']}")
        return self._checked(integrity.records, row[0], run["id"], run["trials_run"],
                             run["robots"], available_memory(), run)  # fmt: skip

    def sweeps(self) -> dict[str, dict]:
        rows = self.db.execute("SELECT name, spec, created FROM sweeps ORDER BY created").fetchall()
        return {name: self._checked(integrity.sweep_spec, name, spec, created)
                for name, spec, created in rows}  # fmt: skip

    def _members(self, sweep: str | None = None) -> list[tuple[str, str, int]]:
        """The rows of sweep_runs (of one sweep, or all), checked: (sweep, settings hash,
        seed); with all, each must name a sweep of the database (the sweeps are checked
        first: a reference is checked after what it refers to)."""
        names = set(self.sweeps()) if sweep is None else None
        sql = "SELECT rowid, sweep, settings_hash, seed FROM sweep_runs"
        rows = self.db.execute(sql + (" WHERE sweep = ?" if sweep is not None else "")
                               + " ORDER BY rowid", () if sweep is None else (sweep,))  # fmt: skip
        out = []
        for rowid, name, h, seed in rows:
            if names is not None and name not in names:
                raise StoreError(f"{self.path}: table sweep_runs, row {rowid}, column sweep: "
                                 f"{repr(name)[:40]} is not a sweep of this database")  # fmt: skip
            out.append((name, *self._checked(integrity.sweep_member, rowid, h, seed)))
        return out

    def sweep_keys(self, name: str) -> set[tuple[str, int]]:
        """(settings hash, seed) of every run of sweep ``name`` (stored or not), under
        today's keys; where its spec expands here, they must be the spec's runs (a sweep
        whose members and spec disagree is refused: what is shown of it would be
        neither's)."""
        members = {(h, seed) for _, h, seed in self._members(name)}
        if self.keys == 2:
            from .migrate import spec_members

            spec = self.db.execute("SELECT spec FROM sweeps WHERE name = ?", (name,)).fetchone()
            now = spec_members(spec[0]) if spec is not None else None
            if now is not None and now != members:
                raise StoreError(
                    f"{self.path}: table sweep_runs: the {len(members)} runs of sweep "
                    f"{_clean(name)!r} are not the {len(now)} its spec gives (table sweeps, row "
                    f"{_clean(name)!r}, column spec): one of them was changed"
                )
            return members
        from .migrate import spec_members

        self.runs()  # every stored run's old key and its key now
        spec = self.db.execute("SELECT spec FROM sweeps WHERE name = ?", (name,)).fetchone()
        now = spec_members(spec[0]) if spec is not None else None
        if now is not None:
            return now
        return {(self._rekeyed.get(h, h), seed) for h, seed in members}

    def memberships(self) -> dict[int, list[str]]:
        """Run id -> the sweeps it belongs to, in the order they were recorded."""
        created = {n: c for n, c in self.db.execute("SELECT name, created FROM sweeps")}
        ids = {(h, seed): rid for rid, h, seed in
               self.db.execute("SELECT id, settings_hash, seed FROM runs")}  # fmt: skip
        out: dict[int, list[str]] = {}
        for sweep, h, seed in sorted(self._members(), key=lambda m: str(created[m[0]])):
            if (h, seed) in ids:
                out.setdefault(ids[h, seed], []).append(sweep)
        return dict(sorted(out.items()))

    def iter_trials(self) -> Iterator[tuple[int, dict[str, np.ndarray]]]:
        """Every stored run's id and records, in the order of the ids."""
        for run in self.runs():
            yield run["id"], self._records(run)


def _as_read(payload: dict) -> None:
    """A finished run's row, evaluations and records, checked as a reader checks them
    once stored (BadValue naming what is wrong)."""
    from ...model.runs.memory import available_memory

    s, st = payload["summary"], payload["settings"]
    row = {"id": 1, "settings_hash": s["settings_hash"], "seed": s["seed"],
           "version": s["version"], "started": payload["started"],
           "finished": payload["finished"], "status": "done", "world": st["world"]["name"],
           "width": st["world"]["width"], "case_name": st["case"]["name"],
           "rule": st["adjustment"]["rule"], "converged": int(s["converged"]),
           "trials_to_convergence": s["trials_to_convergence"],
           "steps_at_convergence": s["steps_at_convergence"], "trials_run": s["trials_run"],
           "env_steps": s["env_steps"], "decisions": s["decisions"],
           "requests_sent": s["requests_sent"], "requests_accepted": s["requests_accepted"],
           "outcomes": json.dumps(s["outcomes"]), "request_types": json.dumps(s["request_types"]),
           "seconds": s["seconds"], "robots": s["robots"]}  # fmt: skip
    row, settings = integrity.run_row(row, json.dumps(st, sort_keys=True), payload["scenario"])
    plays = []
    for k, (key, play) in enumerate(
        (
            ("evaluation", integrity.primary_play(st["run"].get("evaluation_temperature", 0.0))),
            ("sampled", integrity.SAMPLED),
        )
    ):
        ev = s.get(key)
        if ev is not None:
            plays.append((k + 1, play, ev["trials"], ev["goals"], ev["steps"]))
    row.update(integrity.evaluations(1, settings, row["case_name"], plays))
    integrity.records(
        payload["records"],
        1,
        row["trials_run"],
        row["robots"],
        available_memory(),
        StoredRun(row, settings, payload["scenario"]),
    )


def _stored(r: tuple, plays: list[tuple], keys: int = 2) -> StoredRun:
    """A runs-table row (RUN_COLUMNS, settings, scenario) and its evaluations (rowid,
    play, trials, goals, steps) as a StoredRun, checked; its key of version ``keys``
    given as of version 2."""
    k = len(RUN_COLUMNS)
    row = dict(zip(RUN_COLUMNS, r[:k], strict=True))
    row, settings = integrity.run_row(row, r[k], r[k + 1], keys)
    row.update(integrity.evaluations(row["id"], settings, row["case_name"], plays))
    return StoredRun(row, settings, r[k + 1])


class _Transaction:
    def __init__(self, db: sqlite3.Connection):
        self.db = db

    def __enter__(self):
        _retry_locked(lambda: self.db.execute("BEGIN IMMEDIATE"))
        return self.db

    def __exit__(self, typ, value, tb):
        self.db.execute("COMMIT" if typ is None else "ROLLBACK")


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def _retry_locked(fn, timeout: float = BUSY_TIMEOUT):
    """``fn()``, retried while SQLite says the database is locked (its busy handler does
    not cover every statement, e.g. switching the journal mode)."""
    t0 = time.monotonic()
    while True:
        try:
            return fn()
        except sqlite3.OperationalError as e:
            if "locked" not in str(e) or time.monotonic() - t0 > timeout:
                raise
            time.sleep(0.05)


def _alive(pid: int) -> bool:
    """Whether process ``pid`` of this host is running (and, where the system says,
    is a Python process)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        cmd = Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return True
    return b"python" in cmd or b"bodyexp" in cmd


def _siblings(path: Path) -> list[Path]:
    return [path.with_name(path.name + suffix) for suffix in ("-wal", "-shm", "-journal")]


def _check_path(path: Path, readonly: bool) -> bool:
    """Refuse a path that cannot be a database file as asked; True if the file exists
    and is not empty."""
    try:
        check_path_text(path, "the database")
    except SettingsError as e:
        raise StoreError(str(e)) from None
    try:
        return _check_path_unguarded(path, readonly)
    except OSError as e:
        raise StoreError(f"{path} cannot be used: {e.strerror or e}") from None


def _check_path_unguarded(path: Path, readonly: bool) -> bool:
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise StoreError(f"{path}: {parent} is a file, not a folder")
            break
    if path.is_dir():
        raise StoreError(f"{path} is a folder, not a database file")
    exists = path.exists()
    if exists and not stat.S_ISREG(os.stat(path).st_mode):
        raise StoreError(f"{path} is not a regular file (a FIFO, a device or a socket): not a "
                         "database file")  # fmt: skip
    if readonly:
        if not exists:
            raise StoreError(f"database {str(path)!r} does not exist")
        if path.stat().st_size == 0:
            raise StoreError(f"{path} is empty: not a bodyexp results database")
    if exists and not os.access(path, os.R_OK):
        raise StoreError(f"{path} cannot be read (permission denied)")
    if exists and path.stat().st_size > 0:
        with open(path, "rb") as f:
            if f.read(16) != SQLITE_HEADER:
                raise StoreError(
                    f"{path} is not an SQLite database; refusing to touch it (name another one)"
                )
    if not readonly:
        if exists and not os.access(path, os.W_OK):
            raise StoreError(f"{path} is read-only: runs cannot be stored in it")
        folder = next(p for p in path.parents if p.exists())
        if not os.access(folder, os.W_OK | os.X_OK):
            raise StoreError(
                f"cannot write in {folder} (read-only folder): the database and its "
                "-wal and -shm files live there"
            )
        if not exists:
            path.parent.mkdir(parents=True, exist_ok=True)
    return exists and path.stat().st_size > 0


def _connect_ro(path: Path) -> sqlite3.Connection:
    """A connection that reads the database and never changes, creates or deletes a file:
    of the file alone (SQLite's ``immutable``) where no write-ahead log with content lies
    beside it; else of the file and its log, through the shared-memory index beside them
    (a sweep writing it now, or killed). A log without its index is refused: reading it
    would make the index (open the database for writing once, as a sweep or ``bodyexp
    verify --record`` does, to bring the log in)."""
    uri = path.resolve().as_uri()
    wal, shm = (path.with_name(path.name + s) for s in ("-wal", "-shm"))
    try:
        logged = _log_has_frames(wal)
        indexed = shm.exists()
    except OSError as e:
        raise StoreError(f"{path} cannot be used: {e.strerror or e}") from None
    if not logged:
        return sqlite3.connect(f"{uri}?immutable=1", uri=True)
    if not indexed:
        raise StoreError(
            f"{path} has a write-ahead log ({wal.name}, {wal.stat().st_size} bytes) beside it "
            f"but no {shm.name}: its last writes are in the log, and reading them would make "
            "a file; a command that reads only leaves it so: open it for writing once (a "
            "sweep, or `bodyexp verify --record`) or read a copy made with `sqlite3 .backup`"
        )
    db = sqlite3.connect(f"{uri}?mode=ro", uri=True, timeout=BUSY_TIMEOUT)
    db.execute("PRAGMA query_only = ON")
    return db


#: The first four bytes of a write-ahead log SQLite wrote (its two byte orders).
WAL_MAGIC = (b"\x37\x7f\x06\x82", b"\x37\x7f\x06\x83")


def _log_has_frames(wal: Path) -> bool:
    """Whether a write-ahead log beside a database can hold writes: it exists, is longer
    than its header and begins as SQLite begins one (a log of anything else has no frame
    SQLite would read: the database is the file alone)."""
    if not wal.exists() or wal.stat().st_size <= 32:
        return False
    with open(wal, "rb") as f:
        return f.read(4) in WAL_MAGIC


def _explain(path: Path, e: sqlite3.Error) -> str:
    text = str(e)
    if "readonly" in text or "read-only" in text:
        return f"{path} cannot be written: {text}"
    if "unable to open" in text:
        return f"{path} cannot be opened: {text}"
    return f"{path} is damaged or not a database: {text}"


def outcome_names(codes: np.ndarray) -> np.ndarray:
    return np.array(OUTCOMES)[codes]

"""Results databases from anyone: a cell of a real database is set to a value its column
does not allow, and every reading command either succeeds with output equal to the
unmutated one (the cell was not used) or exits 2 naming the table, the row and the
column; never a traceback, never a wrong value shown as right."""

import io
import re
import shutil
import sqlite3
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from bodyexp.interfaces.cli import main

pytest.importorskip("matplotlib")
pytestmark = pytest.mark.slow

SWEEP = """
[sweep]
name = "sim1"
world = "straightway"
widths = [800, 1200]
cases = ["A", "C"]
runs = 2
trials = 200
[settings]
"run.evaluation_trials" = 10
"""


def _npz(**cols) -> bytes:
    buf = io.BytesIO()
    np.savez_compressed(buf, **cols)
    return buf.getvalue()


def _records_like(blob: bytes, **changes) -> bytes:
    with np.load(io.BytesIO(blob)) as z:
        cols = {k: z[k] for k in z.files}
    cols.update(changes)
    return _npz(**cols)


def _bomb(blob: bytes) -> bytes:
    """A small blob whose columns decompress to far more rows than the run holds."""
    with np.load(io.BytesIO(blob)) as z:
        cols = {k: np.zeros(5_000_000, dtype=np.uint8) for k in z.files}
    return _npz(**cols)


def _truncated(blob: bytes) -> bytes:
    return blob[: len(blob) // 2]


def _wrong_columns(blob: bytes) -> bytes:
    with np.load(io.BytesIO(blob)) as z:
        cols = {k: z[k] for k in z.files if k != "steps"}
    return _npz(**cols)


#: Per table and column: values its column does not allow (or functions of the stored
#: value that make one). SQLite's type affinity may turn some into an allowed value;
#: the property below holds either way.
TEXT_BAD = ["", "maybe", "x" * 20_000, "\x00\n../../etc/passwd"]
INT_BAD = [-1, "maybe", 1.5, 2**62 * 3 // 2, float("inf")]
MUTATIONS = {
    "runs": {
        "settings_hash": ["zz", "ABCDEF0123456789", *TEXT_BAD],
        # a seed may be any integer in [0, 2**63): the large one of INT_BAD is a seed
        "seed": [v for v in INT_BAD if v != 2**62 * 3 // 2] + [2.0**63],
        "settings": [
            "{",
            "[]",
            '{"world": 5}',
            '{"run": {"trials": -5}}',
            "NaN",
            '{"world": {"name": "crossroad"}}',
            '{"bogus": {"x": 1}}',
            "null",
        ],
        "version": ["", "a b", "x" * 100, "\n"],
        "started": ["maybe", "", "2026-13-45T99:00"],
        "finished": ["maybe", ""],
        "status": ["running", "", "maybe"],
        "world": ["crossroad", "", "x" * 5000],
        "width": [-1, 0, "wide", float("inf"), 1e30, 900],
        "case_name": ["Z", "", "a", "ORCA"],
        "rule": ["x", "", "always"],
        "converged": [2, -1, "maybe", 0.5],
        "trials_to_convergence": [-1, 0, "x", 10**12, 1.5],
        "steps_at_convergence": [-1, "x", float("inf")],
        "trials_run": [0, -1, "x", 10**12, 10**6],
        "env_steps": INT_BAD,
        "decisions": INT_BAD,
        "requests_sent": INT_BAD,
        "requests_accepted": INT_BAD,
        "outcomes": [
            "{",
            '{"goal": -1}',
            '{"bogus": 1}',
            "[]",
            '{"goal": 1e400}',
            '{"goal": 1}',
            '{"goal": NaN}',
        ],
        "request_types": [
            "{",
            '{"keep": 1}',
            '{"keep": {"sent": -1, "seen": 0, "accepted": 0}}',
            '{"jump": {"sent": 1, "seen": 0, "accepted": 0}}',
        ],
        "seconds": [-1, "x", float("inf")],
        "robots": [1, 17, "x", 2.5, 3],
    },
    "trials": {
        "records": [
            b"garbage",
            "text",
            _bomb,
            _truncated,
            _wrong_columns,
            lambda b: _records_like(b, outcome=np.full(200, 9, dtype=np.uint8)),
            lambda b: _records_like(b, return_0=np.full(200, np.nan)),
            lambda b: _records_like(b, steps=np.full(3, 1, dtype=np.uint8)),
        ],
        "run_id": [999],
    },
    "evaluations": {
        "run_id": [999],
        "trials": [*INT_BAD, 0, 11],
        "goals": [*INT_BAD, 11],
        "steps": [-1, "x", float("inf"), 0, 1e9],
    },
    "sweeps": {
        "name": ["other", "", "../x"],
        "spec": ["{", '{"name": "sim1"}', "[]"],
        "created": ["maybe", ""],
    },
    "sweep_runs": {
        "sweep": ["ghost", ""],
        "settings_hash": ["zz", ""],
        "seed": [-1, "x"],
    },
    "meta": {"value": ["other", "", "99"]},
}
COMMANDS = {
    "runs": lambda db, out: ["runs", db],
    "runs-json": lambda db, out: ["runs", db, "--json"],
    "export-csv": lambda db, out: ["export", db, "--format", "csv", "--out", out],
    "export-parquet": lambda db, out: ["export", db, "--format", "parquet", "--out", out],
    "plot": lambda db, out: ["plot", "--db", db, "--run", "1", "--out", out],
    "animate": lambda db, out: [
        "animate",
        "--db",
        db,
        "--run",
        "1",
        "--trial",
        "last",
        "--out",
        f"{out}/a.gif",
    ],
    "report": lambda db, out: ["report", db, "--out", out, "--sim2", "none"],
}


CHEAP = ["export-csv", "export-parquet", "runs", "runs-json"]


def _outputs(out: Path) -> dict[str, object]:
    """What a command wrote that must not change: tables and text, not pictures."""
    found: dict[str, object] = {}
    if not out.exists():
        return found
    for p in sorted(out.rglob("*")):
        if p.suffix in (".csv", ".md"):
            text = p.read_text().replace(str(out.parent), "<work>")  # a hint names the db
            found[p.name] = re.sub(r"took \d+ s", "took N s", text)
        elif p.suffix == ".parquet":
            import pyarrow.parquet as pq

            found[p.name] = pq.read_table(p).to_pydict()
        elif p.suffix in (".png", ".gif", ".svg", ".html"):
            found[p.name] = "drawn"
    return found


def _call(argv, capsys) -> tuple[int, str, str]:
    capsys.readouterr()
    code = main(argv)
    cap = capsys.readouterr()
    return code, cap.out, cap.err


@pytest.fixture(scope="module")
def source(sweep_db):
    return sweep_db(SWEEP)


@pytest.fixture(scope="module")
def baseline(source, tmp_path_factory):
    """Each command's exit code, stdout and outputs on the unmutated database."""
    import contextlib

    work = tmp_path_factory.mktemp("base")
    db = work / "db.sqlite"
    out = work / "out"
    got = {}
    for name, argv in COMMANDS.items():
        shutil.copy(source, db)
        if out.exists():
            shutil.rmtree(out)
        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            code = main(argv(str(db), str(out)))
        got[name] = (code, buf.getvalue().replace(str(work), "<work>"), _outputs(out))
        assert code == 0, name
    return got


@st.composite
def mutations(draw, rows):
    table = draw(st.sampled_from(sorted(MUTATIONS)))
    column = draw(st.sampled_from(sorted(MUTATIONS[table])))
    value = draw(st.sampled_from(MUTATIONS[table][column]))
    rowid = draw(st.sampled_from(rows[table]))
    # the commands that only read and write tables are drawn three times as often as
    # those that also draw (which cost a second an example)
    command = draw(st.sampled_from([*CHEAP * 3, *sorted(set(COMMANDS) - set(CHEAP))]))
    return table, column, value, rowid, command


def test_a_mutated_cell_is_named_or_unused(source, baseline, tmp_path_factory, capsys):
    with sqlite3.connect(source) as con:
        rows = {t: [r[0] for r in con.execute(f"SELECT rowid FROM {t}")] for t in MUTATIONS}
    work = tmp_path_factory.mktemp("mutated")
    db = work / "db.sqlite"
    out = work / "out"

    @settings(max_examples=200, deadline=None, derandomize=True,
              suppress_health_check=[HealthCheck.function_scoped_fixture,
                                     HealthCheck.too_slow])  # fmt: skip
    @given(mutations(rows))
    def check(m):
        table, column, value, rowid, command = m
        shutil.copy(source, db)
        if out.exists():
            shutil.rmtree(out)
        with sqlite3.connect(db) as con:
            if callable(value):
                (old,) = con.execute(f"SELECT {column} FROM {table} WHERE rowid = ?",
                                     (rowid,)).fetchone()  # fmt: skip
                value = value(old)
            try:
                con.execute(f"UPDATE {table} SET {column} = ? WHERE rowid = ?", (value, rowid))
            except sqlite3.IntegrityError:
                return  # the schema itself refuses it
        code, stdout, err = _call(COMMANDS[command](str(db), str(out)), capsys)
        stdout = stdout.replace(str(work), "<work>")
        assert "Traceback" not in err, err
        _, want_out, want_files = baseline[command]
        if code == 0:
            assert stdout == want_out, (m, stdout[:300])
            assert _outputs(out) == want_files, m
        else:
            assert code == 2, (m, err)
            if table == "meta":
                assert "not a bodyexp results database" in err or "schema" in err, err
            else:
                assert f"table {table}" in err or (table == "trials" and "table trials" in err), (
                    m,
                    err,
                )
                if table == "runs":
                    assert re.search(rf"row {rowid}\b", err) and f"column {column}" in err, (
                        m, err)  # fmt: skip
            files = [p for p in out.rglob("*") if p.is_file()] if out.exists() else []
            assert not [p for p in files if p.name.startswith(".")], files  # nothing partial

    check()


def test_a_records_bomb_is_refused_before_it_is_decompressed(source, tmp_path, capsys):
    import tracemalloc

    db = tmp_path / "db.sqlite"
    shutil.copy(source, db)
    with sqlite3.connect(db) as con:
        (blob,) = con.execute("SELECT records FROM trials WHERE run_id = 1").fetchone()
        with np.load(io.BytesIO(blob)) as z:
            names = z.files
        bomb = _npz(**{k: np.zeros(50_000_000, dtype=np.uint8) for k in names})
        con.execute("UPDATE trials SET records = ? WHERE run_id = 1", (bomb,))
    assert len(bomb) < 3_000_000
    tracemalloc.start()
    code, _, err = _call(["export", str(db), "--format", "csv", "--out", str(tmp_path / "o")],
                         capsys)  # fmt: skip
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert code == 2 and "table trials, row 1, column records" in err
    assert "holds more than the run's 200 trials" in err
    assert peak < 200 * 2**20  # never the 50 MB per column it would decompress to


def test_a_converged_flag_that_is_not_0_or_1_is_refused_not_shown_as_yes(source, tmp_path, capsys):
    db = tmp_path / "db.sqlite"
    shutil.copy(source, db)
    with sqlite3.connect(db) as con:
        con.execute("UPDATE runs SET converged = 'maybe' WHERE id = 2")
    code, out, err = _call(["runs", str(db)], capsys)
    assert code == 2 and out == ""
    assert "table runs, row 2, column converged: 'maybe' is not an integer in [0, 1]" in err


def test_a_huge_trial_count_is_refused_before_any_replay(source, tmp_path, capsys):
    db = tmp_path / "db.sqlite"
    shutil.copy(source, db)
    with sqlite3.connect(db) as con:
        con.execute("UPDATE runs SET trials_run = 999999999 WHERE id = 1")
    code, _, err = _call(["animate", "--db", str(db), "--run", "1", "--trial", "last",
                          "--out", str(tmp_path / "a.gif")], capsys)  # fmt: skip
    assert code == 2 and "table runs, row 1, column trials_run" in err
    assert not (tmp_path / "a.gif").exists()


def test_a_missing_table_or_column_is_refused_naming_it(source, tmp_path, capsys):
    db = tmp_path / "db.sqlite"
    shutil.copy(source, db)
    with sqlite3.connect(db) as con:
        con.execute("ALTER TABLE runs DROP COLUMN robots")
    code, _, err = _call(["runs", str(db)], capsys)
    assert code == 2 and "table runs does not have the columns" in err and "robots" in err
    shutil.copy(source, db)
    with sqlite3.connect(db) as con:
        con.execute("DROP TABLE sweep_runs")
    code, _, err = _call(["runs", str(db)], capsys)
    assert code == 2 and "table sweep_runs is missing" in err


@pytest.mark.parametrize("obj", [
    "CREATE TRIGGER rewrite AFTER INSERT ON runs BEGIN UPDATE runs SET converged = 1; END",
    "CREATE VIEW runs_seen AS SELECT * FROM runs",
    "CREATE TABLE notes (x)",
    "CREATE INDEX runs_seed ON runs (seed)",
    # named like the schema's own objects: compared whole (type, name, table, SQL)
    "CREATE TRIGGER trials AFTER INSERT ON runs BEGIN DELETE FROM sweeps; END",
    "CREATE TRIGGER sweep_runs_run BEFORE INSERT ON sweep_runs BEGIN SELECT 1; END",
    "CREATE VIEW meta_rows AS SELECT * FROM meta",
    # made through writable_schema, under the name of an index SQLite makes itself
    "PRAGMA writable_schema = ON; INSERT INTO sqlite_master VALUES ('trigger', "
    "'sqlite_autoindex_lock_9', 'runs', 0, 'CREATE TRIGGER sqlite_autoindex_lock_9 AFTER "
    "INSERT ON runs BEGIN DELETE FROM sweeps; END'); PRAGMA writable_schema = OFF",
])  # fmt: skip
def test_a_database_with_objects_the_schema_lacks_is_refused_before_writing_or_reading(
        tmp_path, capsys, obj):  # fmt: skip
    """A trigger could rewrite the runs a sweep stores (or hang it), a view or another
    object could change what is read: such a file is refused untouched, naming it."""
    from bodyexp.experiments.storage.store import Store, StoreError

    db = tmp_path / "r.db"
    Store(db).close()
    con = sqlite3.connect(db)
    con.executescript(obj)
    con.commit()
    con.close()
    before = db.read_bytes()
    name = obj.split()[2] if not obj.startswith("PRAGMA") else "sqlite_autoindex_lock_9"
    for readonly in (False, True):
        with pytest.raises(StoreError, match=rf"has a \w+ '{name}' that a bodyexp database"):
            Store(db, readonly=readonly)
    sweep = tmp_path / "s.toml"
    sweep.write_text('[sweep]\nname = "x"\nworld = "straightway"\nwidths = [2400]\n'
                     'cases = ["C"]\nruns = 1\ntrials = 5\n')  # fmt: skip
    assert main(["sweep", str(sweep), "--db", str(db), "--workers", "1", "--no-progress"]) == 2
    assert main(["runs", str(db)]) == 2
    err = capsys.readouterr().err
    assert f"'{name}'" in err and "Traceback" not in err
    assert db.read_bytes() == before


@pytest.mark.parametrize("name", ["runs", "export-csv", "plot", "report"])
def test_a_read_only_command_leaves_nothing_beside_the_database(source, tmp_path, capsys, name):
    """A WAL database read by a read-only command keeps its bytes and gets no -wal or
    -shm file beside it; with a writer connected, the writer's files stay and it goes on."""
    db = tmp_path / "w.db"
    shutil.copy(source, db)
    with sqlite3.connect(db) as con:
        con.execute("PRAGMA journal_mode=WAL")
    con.close()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["w.db"]
    before = db.read_bytes()
    code, _, err = _call(COMMANDS[name](str(db), str(tmp_path / "out")), capsys)
    assert code == 0, err
    assert sorted(p.name for p in tmp_path.iterdir() if p.name != "out") == ["w.db"]
    assert db.read_bytes() == before
    writer = sqlite3.connect(db)
    writer.execute("UPDATE meta SET value = value WHERE 0")
    writer.commit()
    code, _, err = _call(COMMANDS["runs"](str(db), str(tmp_path / "out")), capsys)
    assert code == 0, err
    assert (tmp_path / "w.db-wal").exists()  # the writer's, left to it
    writer.execute("UPDATE meta SET value = value WHERE 0")
    writer.commit()
    writer.close()


def test_text_from_a_database_reaches_the_terminal_on_one_line(tmp_path, capsys):
    """A sweep name with an ANSI escape and a newline is listed, and named in an error,
    with both shown as escapes: nothing recolours the terminal or starts a line."""
    sweep = tmp_path / "s.toml"
    sweep.write_text('[sweep]\nname = "x\\u001b[31my\\nz"\nworld = "straightway"\n'
                     'widths = [2400]\ncases = ["C"]\nruns = 1\ntrials = 5\n')  # fmt: skip
    db = tmp_path / "e.db"
    assert main(["sweep", str(sweep), "--db", str(db), "--workers", "1", "--no-progress"]) == 0
    code, out, err = _call(["runs", str(db)], capsys)
    assert code == 0 and "\x1b" not in out and "x\\x1b[31my\\nz" in out
    assert not any(line.startswith("z") for line in out.splitlines())
    code, out, err = _call(["runs", str(db), "--sweep", "other"], capsys)
    assert code == 2 and "\x1b" not in err and len(err.strip().splitlines()) == 1, err


@pytest.mark.parametrize(("name", "inside"), [("plot", "run1"), ("report", "sim1")])
def test_a_symbolic_link_inside_the_output_folder_is_not_written_through(
        source, tmp_path, capsys, name, inside):  # fmt: skip
    db = tmp_path / "db.sqlite"
    shutil.copy(source, db)
    out, elsewhere = tmp_path / "out", tmp_path / "elsewhere"
    out.mkdir()
    elsewhere.mkdir()
    (out / inside).symlink_to(elsewhere)
    code, _, err = _call(COMMANDS[name](str(db), str(out)), capsys)
    assert code == 2 and "symbolic link" in err and inside in err, err
    assert list(elsewhere.iterdir()) == []


# --- rows whose cells are each valid but disagree with each other or their records ---

CONVERGED = """
[sweep]
name = "short"
world = "straightway"
widths = [1500]
cases = ["C"]
runs = 2
trials = 400
[settings]
"run.convergence_streak" = 10
"""


@pytest.fixture(scope="module")
def converged(sweep_db):
    """A database of two runs that converge (a streak of 10)."""
    db = sweep_db(CONVERGED)
    with sqlite3.connect(db) as con:
        assert con.execute("SELECT count(*) FROM runs WHERE converged = 1").fetchone()[0] == 2
    return db


def _records_of(con, run_id: int) -> dict:
    (blob,) = con.execute("SELECT records FROM trials WHERE run_id = ?", (run_id,)).fetchone()
    with np.load(io.BytesIO(blob)) as z:
        return {k: z[k] for k in z.files}


def _set_records(con, run_id: int, cols: dict) -> None:
    con.execute("UPDATE trials SET records = ? WHERE run_id = ?", (_npz(**cols), run_id))


def _reversed_records(con):
    cols = _records_of(con, 1)
    _set_records(con, 1, {k: v[::-1].copy() for k, v in cols.items()})


def _steps_beyond_the_limit(con):
    cols = _records_of(con, 1)
    cols["steps"] = cols["steps"].astype(np.int64)
    cols["steps"][0] = 3001  # run.max_steps is 3000; env_steps follows, so the sums agree
    _set_records(con, 1, cols)
    con.execute("UPDATE runs SET env_steps = ? WHERE id = 1", (int(cols["steps"].sum()),))


def _goal_counted_as_timeout(con):
    (text,) = con.execute("SELECT outcomes FROM runs WHERE id = 1").fetchone()
    import json

    o = json.loads(text)
    o["goal"] -= 1
    o["timeout"] = o.get("timeout", 0) + 1  # the counts still add up to the trials
    con.execute("UPDATE runs SET outcomes = ? WHERE id = 1", (json.dumps(o),))


def _recreated_without_keys(con):
    """The runs table made again with the same columns but no UNIQUE key; a row twice."""
    from bodyexp.experiments.storage.store import SCHEMA

    create = next(t for t in SCHEMA.split(";") if "CREATE TABLE runs (" in t)
    keyless = create.replace(",\n    UNIQUE (settings_hash, seed)", "")
    assert keyless != create
    cols = ", ".join(r[1] for r in con.execute("PRAGMA table_info(runs)") if r[1] != "id")
    con.executescript(f"""
        ALTER TABLE runs RENAME TO old_runs;
        {keyless};
        INSERT INTO runs SELECT * FROM old_runs;
        DROP TABLE old_runs;
        INSERT INTO runs ({cols}) SELECT {cols} FROM runs WHERE id = 1;
    """)


OTHER_HASH = ("(SELECT settings_hash FROM runs AS o WHERE o.settings_hash != runs.settings_hash "
              "LIMIT 1)")  # fmt: skip

#: (database, change, what the refusal names): each change leaves every cell valid on
#: its own.
DISAGREEING = {
    "a hash of another row's settings": (
        "source", f"UPDATE runs SET settings_hash = {OTHER_HASH}, seed = 77 WHERE id = 1",
        "table runs, row 1, column settings_hash"),
    "settings of another row under this row's hash": (
        "source", "UPDATE runs SET settings = (SELECT settings FROM runs WHERE id = 5), "
        "width = 1200 WHERE id = 1",
        "table runs, row 1, column settings_hash"),
    "a convergence at trial 1 with a streak of 100": (
        "source", "UPDATE runs SET converged = 1, trials_to_convergence = 1, "
        "steps_at_convergence = 50, trials_run = 200 WHERE id = 1",
        "table runs, row 1, column trials_to_convergence"),
    "a convergence before the run's last trial": (
        "converged", "UPDATE runs SET trials_to_convergence = trials_to_convergence - 5 "
        "WHERE id = 1", "table runs, row 1, column trials_run"),
    "a run that did not converge, stopped before its budget": (
        "source", "UPDATE runs SET trials_run = 150 WHERE id = 1",
        "table runs, row 1, column trials_run"),
    "environment steps that are not the records' sum": (
        "source", "UPDATE runs SET env_steps = env_steps + 1 WHERE id = 1",
        "table runs, row 1, column env_steps"),
    "decisions that are not the records' sum": (
        "source", "UPDATE runs SET decisions = decisions - 1 WHERE id = 1",
        "table runs, row 1, column decisions"),
    "outcome counts that are not the records'": (
        "source", _goal_counted_as_timeout, "table runs, row 1, column outcomes"),
    "records out of order": (
        "converged", _reversed_records, "table runs, row 1, column trials_to_convergence"),
    "a trial longer than run.max_steps": (
        "source", _steps_beyond_the_limit, "table trials, row 1, column records"),
    "a start in year 1": (
        "source", "UPDATE runs SET started = '0001-01-01T00:00:00+00:00' WHERE id = 1",
        "table runs, row 1, column started"),
    "a finish in year 9999": (
        "source", "UPDATE runs SET finished = '9999-12-31T00:00:00+00:00' WHERE id = 1",
        "table runs, row 1, column finished"),
    "a time without its UTC offset": (
        "source", "UPDATE runs SET started = '2026-01-01T00:00:00' WHERE id = 1",
        "table runs, row 1, column started"),
    "a finish before the start": (
        "source", "UPDATE runs SET finished = '2021-01-01T00:00:00+00:00' WHERE id = 1",
        "table runs, row 1, column finished"),
    "a table recreated without its keys, a row duplicated": (
        "source", _recreated_without_keys, "table runs is not declared as in a bodyexp database"),
}  # fmt: skip


@pytest.mark.parametrize("case", sorted(DISAGREEING))
@pytest.mark.parametrize("command", ["runs", "report"])
def test_cells_that_each_pass_but_disagree_are_refused_naming_the_cell(
    source, converged, tmp_path, capsys, case, command
):
    which, change, named = DISAGREEING[case]
    db = tmp_path / "db.sqlite"
    shutil.copy(source if which == "source" else converged, db)
    with sqlite3.connect(db) as con:
        change(con) if callable(change) else con.execute(change)
    out = tmp_path / "out"
    sweep = "sim1" if which == "source" else "short"
    argv = ["runs", str(db)] if command == "runs" else [
        "report", str(db), "--out", str(out), "--sim1", sweep, "--sim2", "none"]  # fmt: skip
    code, stdout, err = _call(argv, capsys)
    assert "Traceback" not in err
    assert code == 2, (case, stdout[:300])
    assert named in err, (case, err)
    assert len(err.strip().splitlines()) == 1, err
    assert not out.exists() or not [p for p in out.rglob("*") if p.is_file()]


def test_a_seed_that_does_not_replay_the_stored_trial_is_refused(source, tmp_path, capsys):
    db = tmp_path / "db.sqlite"
    shutil.copy(source, db)
    with sqlite3.connect(db) as con:
        con.execute("UPDATE runs SET seed = 41 WHERE id = 1")  # the same settings, another seed
    gif = tmp_path / "a.gif"
    code, _, err = _call(["animate", "--db", str(db), "--run", "1", "--trial", "last",
                          "--out", str(gif)], capsys)  # fmt: skip
    assert code == 2 and not gif.exists()
    assert "table runs, row 1, column seed" in err and "not the stored" in err, err
    # the unaltered run replays
    shutil.copy(source, db)
    code, _, err = _call(["animate", "--db", str(db), "--run", "1", "--trial", "last",
                          "--out", str(gif)], capsys)  # fmt: skip
    assert code == 0 and gif.exists(), err


@pytest.mark.parametrize("world", ["/etc/passwd", "secret.toml", "../secret.toml"])
def test_a_file_a_stored_spec_names_is_neither_read_nor_quoted(source, tmp_path, capsys, world,
                                                               monkeypatch):  # fmt: skip
    import json

    from bodyexp.model.world import scenario

    real = scenario.resolve

    def resolve(name):
        assert name in scenario.shipped(), f"the report looked for the file {name!r}"
        return real(name)

    monkeypatch.setattr(scenario, "resolve", resolve)

    (tmp_path / "secret.toml").write_text("[topsecret_section]\nkey = 'hunter2'\n")
    db = tmp_path / "db.sqlite"
    shutil.copy(source, db)
    with sqlite3.connect(db) as con:
        (spec,) = con.execute("SELECT spec FROM sweeps WHERE name = 'sim1'").fetchone()
        d = json.loads(spec)
        d["axes"]["world.name"] = [world if world.startswith("/") else str(tmp_path / world)]
        con.execute("UPDATE sweeps SET spec = ? WHERE name = 'sim1'", (json.dumps(d),))
    code, _, err = _call(["report", str(db), "--out", str(tmp_path / "o"), "--sim2", "none"],
                         capsys)  # fmt: skip
    assert code == 2 and "table sweeps, row 'sim1', column spec" in err, err
    assert "is not a shipped scenario" in err and len(err.strip().splitlines()) == 1, err
    assert "topsecret" not in err and "hunter2" not in err and "root:" not in err


# --- several cells of one row at once, each valid alone ------------------------------


def _edit(con, rid: int, kind: str, k: int) -> None:
    """One edit of run ``rid`` that leaves every cell valid on its own (``k`` its size)."""
    import json

    if kind in ("env_steps", "decisions", "requests_sent", "requests_accepted"):
        con.execute(f"UPDATE runs SET {kind} = max(0, {kind} + ?) WHERE id = ?",
                    (k if k else 1, rid))  # fmt: skip
    elif kind == "outcomes":
        (text,) = con.execute("SELECT outcomes FROM runs WHERE id = ?", (rid,)).fetchone()
        o = json.loads(text)
        src = max(o, key=o.get)
        dst = next(n for n in ("goal", "robot_collision", "wall_collision", "timeout") if n != src)
        o[src], o[dst] = o[src] - 1, o.get(dst, 0) + 1  # still adds up to the trials
        con.execute("UPDATE runs SET outcomes = ? WHERE id = ?", (json.dumps(o), rid))
    elif kind == "settings_hash":
        con.execute(f"UPDATE runs SET settings_hash = {OTHER_HASH}, seed = seed + 1000 + ? "
                    "WHERE id = ?", (k, rid))  # fmt: skip
    elif kind == "finished":
        con.execute("UPDATE runs SET finished = '2021-01-01T00:00:00+00:00' WHERE id = ?", (rid,))
    elif kind == "converged":
        con.execute("UPDATE runs SET converged = 1, trials_to_convergence = ?, "
                    "steps_at_convergence = 60 WHERE id = ?", (max(1, 200 - k), rid))  # fmt: skip
    elif kind.startswith("records"):
        cols = _records_of(con, rid)
        if kind == "records-steps":
            cols["steps"] = cols["steps"].astype(np.int64)
            cols["steps"][k % len(cols["steps"])] += 1
        elif kind == "records-outcome":
            cols["outcome"] = cols["outcome"].astype(np.int64)
            i = k % len(cols["outcome"])
            cols["outcome"][i] = (cols["outcome"][i] + 1) % 4
        else:  # reversed: an order the row cannot see (it did not converge)
            cols = {n: v[::-1].copy() for n, v in cols.items()}
        _set_records(con, rid, cols)


#: Edits that make a row disagree with itself or its records; "records-reversed" alone
#: changes nothing the row says (a run that did not converge has no order to check).
EDITS = ["env_steps", "decisions", "requests_sent", "requests_accepted", "outcomes",
         "settings_hash", "finished", "converged", "records-steps", "records-outcome",
         "records-reversed"]  # fmt: skip


def test_several_cells_of_a_row_changed_at_once_are_refused_or_unused(
    source, baseline, tmp_path_factory, capsys
):
    work = tmp_path_factory.mktemp("several")
    db = work / "db.sqlite"
    _, want_out, _ = baseline["runs"]

    @settings(max_examples=150, deadline=None, derandomize=True,
              suppress_health_check=[HealthCheck.function_scoped_fixture])  # fmt: skip
    @given(st.integers(1, 8), st.lists(st.sampled_from(EDITS), min_size=1, max_size=3,
                                       unique=True), st.integers(0, 150))  # fmt: skip
    def check(rid, edits, k):
        shutil.copy(source, db)
        with sqlite3.connect(db) as con:
            for kind in edits:
                _edit(con, rid, kind, k)
        code, stdout, err = _call(["runs", str(db)], capsys)
        assert "Traceback" not in err, err
        if edits == ["records-reversed"]:
            assert code == 0 and stdout.replace(str(work), "<work>") == want_out
            return
        assert code == 2, (rid, edits, k, stdout[:200])
        assert f"row {rid}" in err and "table " in err, (edits, err)
        assert len(err.strip().splitlines()) == 1, err

    check()

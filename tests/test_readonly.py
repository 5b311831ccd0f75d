"""Read-only is read-only: a command that reads a results database never changes, creates
or deletes a file (the database, its write-ahead log and the folder they are in hold the
same bytes and names before and after), whatever lies beside it."""

from __future__ import annotations

import hashlib
import shutil
import sqlite3

import pytest

from bodyexp.interfaces.cli import main

SWEEP = """
[sweep]
name = "r"
world = "straightway"
widths = [2400]
cases = ["C"]
runs = 2
trials = 30
"""

READERS = [
    ["runs", "{db}"],
    ["runs", "{db}", "--json"],
    ["export", "{db}", "--format", "csv", "--out", "{out}"],
    ["verify", "{db}", "--workers", "1", "--no-progress"],
]


def _state(folder):
    """Every file of the folder (but the outputs) and a digest of its bytes."""
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.iterdir()) if p.is_file()}  # fmt: skip


@pytest.fixture
def logged(sweep_db, tmp_path):
    """A database whose last writes are still in its -wal, with a writer connected (its
    -shm beside): as while a sweep runs, or after one was killed."""
    folder = tmp_path / "data"
    folder.mkdir()
    db = folder / "r.db"
    shutil.copy(sweep_db(SWEEP), db)
    con = sqlite3.connect(db, isolation_level=None)
    con.execute("PRAGMA journal_mode=WAL")
    con.execute("PRAGMA wal_autocheckpoint=0")
    con.execute("INSERT INTO meta VALUES ('note', 'x')")  # a commit that stays in the log
    assert (folder / "r.db-wal").stat().st_size > 0 and (folder / "r.db-shm").exists()
    yield db, con
    con.close()


@pytest.mark.parametrize("argv", READERS)
def test_a_reader_leaves_a_database_and_its_log_as_they_are(logged, tmp_path, capsys, argv):
    db, _ = logged
    before = _state(db.parent)
    before.pop("r.db-shm")  # SQLite's shared index: every reader marks its reads in it
    args = [a.format(db=db, out=tmp_path / "out") for a in argv]
    assert main(args) == 0, capsys.readouterr().err
    after = _state(db.parent)
    after.pop("r.db-shm")
    assert after == before


def test_a_log_without_its_index_is_refused_and_left_as_it_is(logged, tmp_path, capsys):
    db, _ = logged
    copy = tmp_path / "copy"
    copy.mkdir()
    shutil.copy(db, copy / "r.db")
    shutil.copy(db.parent / "r.db-wal", copy / "r.db-wal")  # the log, not its index
    before = _state(copy)
    for argv in READERS:
        code = main([a.format(db=copy / "r.db", out=tmp_path / "out") for a in argv])
        err = capsys.readouterr().err
        assert code == 2 and "write-ahead log (r.db-wal" in err and "Traceback" not in err
        assert _state(copy) == before  # nothing made, nothing deleted


def test_a_garbage_log_and_index_are_neither_read_as_data_nor_deleted(sweep_db, tmp_path,
                                                                       capsys):  # fmt: skip
    db = tmp_path / "r.db"
    shutil.copy(sweep_db(SWEEP), db)
    (tmp_path / "r.db-wal").write_bytes(b"\x00garbage" * 512)
    (tmp_path / "r.db-shm").write_bytes(b"\xffnoise" * 4096)
    before = _state(tmp_path)
    code = main(["runs", str(db)])
    err = capsys.readouterr().err
    assert code in (0, 2) and "Traceback" not in err
    assert _state(tmp_path) == before


def test_a_refused_file_gets_nothing_beside_it(tmp_path, capsys):
    foreign = tmp_path / "foreign.db"
    with sqlite3.connect(foreign) as con:
        con.execute("PRAGMA journal_mode=WAL")
        con.execute("CREATE TABLE t (x)")
    con.close()
    before = _state(tmp_path)
    assert main(["runs", str(foreign)]) == 2
    assert "not a bodyexp results database" in capsys.readouterr().err
    assert _state(tmp_path) == before

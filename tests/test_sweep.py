import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from bodyexp import SettingsError
from bodyexp.experiments.spec import load_spec, parse_spec
from bodyexp.experiments.storage.store import Store, StoreError
from bodyexp.experiments.sweeps.sweep import run_sweep

SWEEP = """
[sweep]
name = "small"
world = "straightway"
widths = [800, 1500]
cases = ["A", "C"]
runs = 2
trials = 400
seed = 10
"""

# runs of even length that never converge, for killing a sweep mid-way
SLOW = """
[sweep]
name = "slow"
world = "straightway"
widths = {{ start = 800, stop = 800, step = 100 }}
cases = ["C"]
runs = {runs}
trials = 100000
[settings.run]
stop_at_convergence = false
"""


def content(path) -> dict:
    """Everything a database holds about its runs, except wall times."""
    with Store(path) as st:
        out = {}
        for r in st.runs():
            row = {k: v for k, v in r.row.items()
                   if k not in ("id", "started", "finished", "seconds")}  # fmt: skip
            recs = st.records(r["id"])
            out[(r["settings_hash"], r["seed"])] = (
                row, {k: v.tobytes() for k, v in recs.items()})  # fmt: skip
        return out


def write(tmp_path, text, name="s.toml") -> Path:
    f = tmp_path / name
    f.write_text(text)
    return f


def test_spec_grid_seeds_and_overrides(tmp_path):
    text = SWEEP + '\n[overrides."case.name=A"]\n"adjustment.rule" = "greedy"\n'
    spec = load_spec(write(tmp_path, text))
    tasks = spec.tasks()
    assert len(tasks) == 2 * 2 * 2
    assert [seed for _, seed in tasks[:2]] == [10, 11]
    rules = {(s.case.name, s.adjustment.rule) for s, _ in tasks}
    assert rules == {("A", "greedy"), ("C", "boltzmann")}
    assert all(s.run.trials == 400 for s, _ in tasks)
    rng = parse_spec({"sweep": {"name": "x", "world": "crossroad",
                                "widths": {"start": 600, "stop": 3000, "step": 200}}})  # fmt: skip
    assert rng.axes["world.width"] == [600.0 + 200 * k for k in range(13)]


def test_shipped_experiments_match_the_paper():
    from bodyexp.experiments.spec import config_path

    s1 = load_spec(config_path("sim1"))
    assert s1.axes["world.width"] == [800.0 + 100 * k for k in range(23)]
    assert s1.runs == 4 and s1.axes["case.name"] == ["A", "B", "C"]
    assert s1.points()[0].run.trials == 30000 and s1.points()[0].world.name == "straightway"
    s2 = load_spec(config_path("sim2"))
    assert s2.axes["world.width"] == [600.0 + 200 * k for k in range(13)]
    assert s2.points()[0].run.trials == 100000 and s2.points()[0].world.name == "crossroad"
    assert len(load_spec(config_path("sim1"), quick=True).axes["world.width"]) < 23


@pytest.mark.parametrize(
    ("text", "words"),
    [
        (SWEEP.replace("runs = 2", "rnus = 2"), "sweep.rnus"),
        (SWEEP.replace("[800, 1500]", "[200, 1500]"), "world.width"),
        (SWEEP.replace('["A", "C"]', '["A", "Z"]'), "case.name"),
        (SWEEP + "\n[setings]\n", "[setings]"),
        (SWEEP + "\n[settings.learning]\nalpha = 7\n", "learning.alpha"),
        (SWEEP + '\n[overrides."learning.alpha=1"]\n', "AXIS=VALUE"),
        (SWEEP.replace("trials = 400", "trials = -4"), "sweep.trials"),
        (SWEEP.replace("[800, 1500]", '"wide"'), "sweep.widths"),
        (SWEEP.replace('name = "small"', ""), "sweep.name is missing"),
        (SWEEP.replace('world = "straightway"', "world = 3"), "sweep.world"),
        (SWEEP.replace('world = "straightway"', 'world = ["straightway", "maze"]'), "world.name"),
        (SWEEP + "robots = [2, 1]\n", "sweep.robots"),
        ("[sweep\n", "not valid TOML"),
    ],
)
def test_bad_sweep_files_fail_with_the_key_named(tmp_path, text, words):
    with pytest.raises(SettingsError) as e:
        load_spec(write(tmp_path, text))
    assert words in str(e.value)


def test_bad_execution_options_exit_2(tmp_path, capsys, monkeypatch):
    from bodyexp.experiments.sweeps import sweep
    from bodyexp.interfaces.cli import main

    monkeypatch.setattr(sweep, "SCHEDULER_TIMEOUT", 2)
    f = write(tmp_path, SWEEP)
    db = tmp_path / "x.db"
    assert main(["sweep", str(f), "--db", str(db), "--workers", "0", "--no-progress"]) == 2
    assert "--workers 0" in capsys.readouterr().err
    assert not db.exists()  # refused before the database is made
    pytest.importorskip("dask.distributed")
    argv = ["sweep", str(f), "--db", str(db), "--scheduler", "tcp://127.0.0.1:9", "--no-progress"]
    assert main(argv) == 2
    assert "cannot connect" in capsys.readouterr().err
    assert not db.exists()


def test_bad_sweep_file_exits_2_on_the_cli(tmp_path, capsys):
    from bodyexp.interfaces.cli import main

    f = write(tmp_path, SWEEP.replace("runs = 2", "runs = 0"))
    assert main(["sweep", str(f), "--db", str(tmp_path / "x.db")]) == 2
    assert "sweep.runs" in capsys.readouterr().err
    assert not (tmp_path / "x.db").exists()


@pytest.mark.slow
def test_one_and_two_workers_give_identical_databases_and_resume_runs_nothing(tmp_path):
    spec = load_spec(write(tmp_path, SWEEP))
    for n in (1, 2):
        with Store(tmp_path / f"w{n}.db") as st:
            rep = run_sweep(spec, st, workers=n, progress=False)
            assert rep.ran == 8 and rep.already == 0
    assert content(tmp_path / "w1.db") == content(tmp_path / "w2.db")
    with Store(tmp_path / "w1.db") as st:
        rep = run_sweep(spec, st, workers=2, progress=False)
        assert rep.ran == 0 and rep.already == 8
        assert len(st.runs()) == 8


@pytest.mark.slow
def test_runs_of_another_version_are_not_mixed_in(tmp_path, capsys):
    from bodyexp.interfaces.cli import main

    f = write(tmp_path, SWEEP)
    db = tmp_path / "old.db"
    assert main(["sweep", str(f), "--db", str(db), "--workers", "1", "--no-progress"]) == 0
    con = sqlite3.connect(db)
    con.execute("UPDATE runs SET version = '0.0.1' WHERE id = 1")
    con.commit()
    con.close()
    assert main(["sweep", str(f), "--db", str(db), "--no-progress"]) == 2
    assert "bodyexp 0.0.1" in capsys.readouterr().err


def test_sweep_runs_equal_single_runs(tmp_path):
    from bodyexp import run

    spec = load_spec(write(tmp_path, SWEEP))
    with Store(tmp_path / "a.db") as st:
        run_sweep(spec, st, workers=1, progress=False)
        s, seed = spec.tasks()[3]
        stored = next(r for r in st.runs() if (r["settings_hash"], r["seed"]) == (s.hash, seed))
        recs = st.records(stored["id"])
    direct = run(s, seed)
    for name, col in direct.records.columns.items():
        np.testing.assert_array_equal(recs[name], col)
    assert stored["trials_to_convergence"] == direct.trials_to_convergence


@pytest.mark.slow
def test_dask_cluster_gives_identical_records(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    spec = load_spec(write(tmp_path, SWEEP))
    with Store(tmp_path / "local.db") as st:
        run_sweep(spec, st, workers=2, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:  # fmt: skip
        with Store(tmp_path / "dask.db") as st:
            rep = run_sweep(spec, st, scheduler=cluster.scheduler_address, progress=False)
            assert rep.ran == 8
    assert content(tmp_path / "local.db") == content(tmp_path / "dask.db")


def _start_sweep(f, db, workers: int = 1) -> subprocess.Popen:
    """A sweep in a process group of its own, with Ctrl-C delivered as from a terminal
    (a background job of a shell would start with SIGINT ignored)."""
    return subprocess.Popen(
        [sys.executable, "-m", "bodyexp", "sweep", str(f), "--db", str(db),
         "--workers", str(workers), "--no-progress"],
        start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )  # fmt: skip


def _children(pid: int) -> list[int]:
    out = subprocess.run(["pgrep", "-P", str(pid)], capture_output=True, text=True).stdout
    return [int(x) for x in out.split()]


def _running(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _stored(db) -> int:
    try:
        con = sqlite3.connect(db, timeout=5)
        try:
            return con.execute("SELECT count(*) FROM runs").fetchone()[0]
        finally:
            con.close()
    except sqlite3.OperationalError:
        return 0


def _wait_for_runs(proc, db, n, timeout=120.0) -> int:
    t0 = time.time()
    while time.time() - t0 < timeout:
        k = _stored(db)
        if k >= n or proc.poll() is not None:
            return k
        time.sleep(0.02)
    raise AssertionError("sweep made no progress")


@pytest.mark.slow
def test_kill_9_mid_sweep_then_resume_equals_an_uninterrupted_sweep(tmp_path):
    f = write(tmp_path, SLOW.format(runs=12))
    db = tmp_path / "killed.db"
    proc = _start_sweep(f, db)
    k = _wait_for_runs(proc, db, 3)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.communicate()
    assert 0 < k < 12, "the sweep must be killed mid-way"
    con = sqlite3.connect(db)
    assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    stored = con.execute("SELECT count(*) FROM runs").fetchone()[0]
    blobs = con.execute("SELECT count(*) FROM trials").fetchone()[0]
    con.close()
    assert stored == blobs and 0 < stored < 12  # whole runs only
    spec = load_spec(f)
    with Store(db) as st:
        rep = run_sweep(spec, st, workers=2, progress=False)
    assert rep.already == stored and rep.ran == 12 - stored
    with Store(tmp_path / "whole.db") as st:
        run_sweep(spec, st, workers=2, progress=False)
    assert content(db) == content(tmp_path / "whole.db")


@pytest.mark.slow
def test_ctrl_c_stops_within_two_seconds_and_keeps_finished_runs(tmp_path):
    f = write(tmp_path, SLOW.format(runs=12))
    db = tmp_path / "int.db"
    proc = _start_sweep(f, db, workers=2)
    _wait_for_runs(proc, db, 2)
    workers = _children(proc.pid)
    t0 = time.monotonic()
    os.killpg(proc.pid, signal.SIGINT)
    time.sleep(0.2)
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)  # a second Ctrl-C while it stops: no hang
    _, err = proc.communicate(timeout=60)
    assert time.monotonic() - t0 < 2.0, "the sweep must stop within 2 s of Ctrl-C"
    assert proc.returncode == 130, err.decode()
    assert b"interrupted" in err and b"Traceback" not in err
    time.sleep(0.5)
    assert not [w for w in workers if _running(w)]  # runs in flight were abandoned
    n = _stored(db)
    assert 2 <= n < 12
    with Store(db) as st:
        assert len(st.runs()) == n
        assert all(len(st.records(r["id"])["outcome"]) == 100000 for r in st.runs())


@pytest.mark.slow
def test_workers_stop_when_the_sweep_process_dies(tmp_path):
    f = write(tmp_path, SLOW.format(runs=12))
    db = tmp_path / "dead.db"
    proc = _start_sweep(f, db, workers=2)
    _wait_for_runs(proc, db, 1)
    workers = _children(proc.pid)
    assert workers
    os.kill(proc.pid, signal.SIGKILL)  # the driver only, not its group
    _, err = proc.communicate()
    t0 = time.monotonic()
    while any(_running(w) for w in workers) and time.monotonic() - t0 < 10:
        time.sleep(0.1)
    assert not [w for w in workers if _running(w)], "workers outlived their sweep"
    assert time.monotonic() - t0 < 5
    time.sleep(1)  # the resource tracker, which outlives the driver, says nothing of it
    assert b"leaked semaphore" not in (err or b"")


@pytest.mark.slow
def test_a_second_sweep_into_a_busy_database_is_refused_naming_the_first(tmp_path, capsys):
    from bodyexp.interfaces.cli import main

    f = write(tmp_path, SLOW.format(runs=12))
    db = tmp_path / "busy.db"
    proc = _start_sweep(f, db)
    try:
        _wait_for_runs(proc, db, 1)
        before = _stored(db)
        assert main(["sweep", str(f), "--db", str(db), "--no-progress"]) == 2
        err = capsys.readouterr().err
        assert f"pid {proc.pid}" in err and "in use by `bodyexp sweep slow`" in err
        assert _stored(db) >= before  # nothing computed twice, nothing lost
    finally:
        os.killpg(proc.pid, signal.SIGINT)
        proc.communicate(timeout=60)
    # the lock went with the first sweep: the second now resumes
    with Store(db) as st:
        n = len(st.runs())
        rep = run_sweep(load_spec(write(tmp_path, SWEEP)), st, workers=1, progress=False)
        assert rep.ran == 8 and len(st.runs()) == n + 8


@pytest.mark.slow
def test_two_sweeps_started_together_never_see_a_false_error(tmp_path):
    f = write(tmp_path, SWEEP.replace("trials = 400", "trials = 50"))
    for k in range(3):
        db = tmp_path / f"race{k}.db"
        procs = [_start_sweep(f, db) for _ in range(2)]
        errs = [p.communicate(timeout=120)[1].decode() for p in procs]
        codes = [p.returncode for p in procs]
        for code, err in zip(codes, errs, strict=True):
            assert code in (0, 2), err
            assert "damaged" not in err and "locked" not in err and "Traceback" not in err, err
            if code == 2:
                assert "in use by" in err
        assert 0 in codes
        with Store(db) as st:
            keys = [(r["settings_hash"], r["seed"]) for r in st.runs()]
            assert len(keys) == len(set(keys)) == 8


def test_a_database_another_sweep_is_creating_is_not_called_foreign(tmp_path):
    # the state a second sweep can see while the first creates the file: an SQLite
    # header and no table yet
    db = tmp_path / "new.db"
    con = sqlite3.connect(db)
    con.execute("PRAGMA journal_mode=WAL")
    con.close()
    with pytest.raises(StoreError, match="not a bodyexp results database"):
        Store(db, readonly=True)  # reading: still nothing to read
    with Store(db) as st:  # writing: it becomes (or is found to be) a results database
        assert st.runs() == []
    with Store(db, readonly=True) as st:
        assert st.sweeps() == {}


def test_corrupt_or_foreign_databases_are_refused_untouched(tmp_path, capsys):
    from bodyexp.interfaces.cli import main

    junk = tmp_path / "junk.db"
    junk.write_bytes(b"not a database at all" * 10)
    before = junk.read_bytes()
    with pytest.raises(StoreError, match="not an SQLite database"):
        Store(junk)
    foreign = tmp_path / "foreign.db"
    con = sqlite3.connect(foreign)
    con.execute("CREATE TABLE people (name TEXT)")
    con.execute("INSERT INTO people VALUES ('ada')")
    con.commit()
    con.close()
    fbefore = foreign.read_bytes()
    with pytest.raises(StoreError, match="not a bodyexp results database"):
        Store(foreign)
    f = write(tmp_path, SWEEP)
    assert main(["sweep", str(f), "--db", str(junk), "--no-progress"]) == 2
    assert main(["sweep", str(f), "--db", str(foreign), "--no-progress"]) == 2
    assert "refusing" in capsys.readouterr().err
    assert junk.read_bytes() == before and foreign.read_bytes() == fbefore
    assert sorted(p.name for p in tmp_path.iterdir()) == ["foreign.db", "junk.db", "s.toml"]
    # a damaged bodyexp database: header intact, pages overwritten
    good = tmp_path / "good.db"
    Store(good).close()
    data = bytearray(good.read_bytes())
    data[100:4096] = b"\xff" * (4096 - 100)
    good.write_bytes(bytes(data))
    with pytest.raises(StoreError):
        Store(good)


@pytest.mark.slow
def test_sweep_axes_over_scenarios_and_numbers_of_robots(tmp_path):
    f = write(tmp_path, '[sweep]\nname = "beyond"\nworld = ["straightway", "circle-6"]\n'
                        'robots = [2, 3]\ncases = ["A"]\nruns = 1\ntrials = 20\n')  # fmt: skip
    spec = load_spec(f)
    combos = {(s.world.name, s.world.robots) for s, _ in spec.tasks()}
    assert combos == {("straightway", 2), ("straightway", 3), ("circle-6", 2), ("circle-6", 3)}
    with Store(tmp_path / "b.db") as st:
        rep = run_sweep(spec, st, workers=1, progress=False)
        assert rep.ran == 4
        assert sorted(r["robots"] for r in st.runs()) == [2, 2, 3, 3]
        three = next(r for r in st.runs() if r["robots"] == 3)
        assert "decisions_2" in st.records(three["id"])
        assert "[each_robot]" in st.scenario(three["id"])  # the scenario's text is kept


@pytest.mark.slow
def test_numbers_from_a_database_do_not_depend_on_the_order_runs_were_stored(tmp_path):
    import shutil
    import sqlite3

    from bodyexp.experiments.analysis.points import sweep_points
    from bodyexp.experiments.spec import load_spec
    from bodyexp.experiments.storage.store import Store
    from bodyexp.interfaces.cli import main

    f = tmp_path / "s.toml"
    f.write_text('[sweep]\nname = "o"\nworld = "straightway"\nwidths = [3000]\ncases = ["C"]\n'
                 'runs = 16\ntrials = 3000\n')  # fmt: skip
    db = tmp_path / "a.db"
    assert main(["sweep", str(f), "--db", str(db), "--no-progress"]) == 0
    other = tmp_path / "b.db"
    shutil.copy(db, other)
    with sqlite3.connect(other) as con:  # the same runs, stored in the reverse order
        con.execute("PRAGMA foreign_keys = OFF")
        n = con.execute("SELECT max(id) FROM runs").fetchone()[0]
        con.execute("UPDATE runs SET id = id + 1000")
        con.execute("UPDATE trials SET run_id = run_id + 1000")
        con.execute(f"UPDATE runs SET id = {n + 1} + 1000 - (id - 1000) - 1000")
        con.execute(f"UPDATE trials SET run_id = {n + 1} + 1000 - (run_id - 1000) - 1000")
    spec = load_spec(f, runs=16)
    with Store(db, readonly=True) as a, Store(other, readonly=True) as b:
        assert [r["seed"] for r in a.runs()] != [r["seed"] for r in b.runs()]
        assert sweep_points(a, spec) == sweep_points(b, spec)


# three runs of 50 trials, then three that would take minutes
BUDGET = """
[sweep]
name = "budget"
world = "straightway"
widths = [800]
cases = ["C"]
runs = 3
[sweep.axes]
"run.trials" = [50, 2000000]
[settings.run]
stop_at_convergence = false
"""


@pytest.mark.slow
def test_a_sweep_stops_at_its_time_budget_keeps_its_finished_runs_and_resumes(tmp_path):
    fast = load_spec(write(tmp_path, BUDGET.replace("2000000", "60"), "fast.toml"))
    with Store(tmp_path / "fast.db") as st:
        one = run_sweep(fast, st, workers=1, progress=False).seconds  # the pool's start
    budget = one + 8
    spec = load_spec(write(tmp_path, BUDGET))
    db = tmp_path / "budget.db"
    with Store(db) as st:
        t0 = time.perf_counter()
        rep = run_sweep(spec, st, workers=1, progress=False, seconds=budget)
        took = time.perf_counter() - t0
        # the short runs are stored; the long one in flight is abandoned, not waited for
        assert rep.timed_out and not rep.interrupted and rep.ran == 3
        assert took < budget + 5
        assert sorted(r["trials_run"] for r in st.runs()) == [50, 50, 50]
        again = run_sweep(spec, st, workers=1, progress=False, seconds=budget)
        assert again.timed_out and again.already == 3 and again.ran == 0
        # nothing left of a budget: nothing runs
        none = run_sweep(spec, st, workers=1, progress=False, seconds=0)
        assert none.timed_out and none.ran == 0 and len(st.runs()) == 3


def test_a_sweep_names_the_extras_its_learners_need():
    from bodyexp.experiments.spec import parse_spec

    def spec(cases, learner=None):
        sweep = {"name": "x", "world": "straightway", "widths": [1500], "cases": cases}
        data = {"sweep": sweep}
        if learner:
            data["settings"] = {"learning.learner": learner}
        return parse_spec(data, source="test")

    assert spec(["A", "C"]).extras() == []
    assert spec(["A", "ORCA"]).extras() == ["orca"]
    assert spec(["A"], "dqn").extras() == ["deep"]
    assert spec(["B", "ORCA"], "ppo").extras() == ["deep", "orca"]
    per_case = parse_spec({"sweep": {"name": "x", "world": "straightway", "widths": [1500],
                                     "cases": ["A", "C"]},
                           "overrides": {"case.name=C": {"learning.learner": "dqn"}}},
                          source="test")  # fmt: skip
    assert per_case.extras() == ["deep"]

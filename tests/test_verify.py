"""Trust by replay: `bodyexp verify` replays stored runs and finds what reading cannot (a row
forged whole, its key computed again), names every disagreement, records what agrees,
and the reading commands say which runs were verified."""

from __future__ import annotations

import csv
import io
import json
import shutil
import sqlite3

import numpy as np
import pytest

from bodyexp.interfaces.cli import main
from bodyexp.model.config import from_dict
from bodyexp.model.keys import key

SWEEP = """
[sweep]
name = "v"
world = "straightway"
widths = [1500]
cases = ["A", "C"]
runs = 2
trials = 150
seed = 3

[settings]
"run.evaluation_trials" = 4
"run.stop_at_convergence" = false
"""


@pytest.fixture
def db(sweep_db, tmp_path):
    out = tmp_path / "v.db"
    shutil.copy(sweep_db(SWEEP), out)
    return out


def _verify(db, capsys, *more):
    code = main(["verify", str(db), "--no-progress", "--workers", "1", *more])
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def _rekey(con, rid, change):
    """Change run ``rid``'s stored settings with ``change`` and compute its key again, as
    a forger would: every reading check then passes."""
    settings, scenario, old, seed = con.execute(
        "SELECT settings, scenario, settings_hash, seed FROM runs WHERE id = ?", (rid,)
    ).fetchone()
    d = json.loads(settings)
    change(d)
    new = key(from_dict(d, world=False), scenario)
    con.execute("UPDATE runs SET settings = ?, settings_hash = ?, width = ? WHERE id = ?",
                (json.dumps(d, sort_keys=True), new, d["world"]["width"], rid))  # fmt: skip
    con.execute("UPDATE sweep_runs SET settings_hash = ? WHERE settings_hash = ? AND seed = ?",
                (new, old, seed))  # fmt: skip


def test_a_database_as_stored_replays_exactly_and_is_recorded_verified(db, capsys, tmp_path):
    code, out, err = _verify(db, capsys)
    assert code == 0 and out == "" and "4 of 4 runs replayed agree, 0 disagree" in err
    assert main(["runs", str(db), "--json"]) == 0
    assert all(r["verified"] is None for r in json.loads(capsys.readouterr().out)["runs"])
    before = db.read_bytes()
    code, _, err = _verify(db, capsys, "--record")
    assert code == 0 and "4 runs recorded as verified by this bodyexp" in err
    assert db.read_bytes() != before  # --record writes; verify alone does not (below)
    assert main(["runs", str(db), "--json"]) == 0
    marks = [r["verified"] for r in json.loads(capsys.readouterr().out)["runs"]]
    assert all(m is not None and m["version"] for m in marks)
    assert main(["export", str(db), "--format", "csv", "--out", str(tmp_path / "e")]) == 0
    capsys.readouterr()
    with open(tmp_path / "e" / "runs.csv", newline="") as f:
        assert all(r["verified_version"] for r in csv.DictReader(f))
    # a change after the replay takes the mark away: what was verified is no longer there
    with sqlite3.connect(db) as con:
        con.execute("UPDATE runs SET seconds = seconds + 1 WHERE id = 1")
    assert main(["runs", str(db), "--json"]) == 0
    marks = {r["id"]: r["verified"] for r in json.loads(capsys.readouterr().out)["runs"]}
    assert marks[1] is None and all(marks[k] for k in (2, 3, 4))


def test_verify_alone_reads_only(db, capsys):
    before = db.read_bytes()
    assert _verify(db, capsys)[0] == 0
    assert db.read_bytes() == before
    assert sorted(p.name for p in db.parent.iterdir() if p.name.startswith("v.db")) == ["v.db"]


def _seed(con):
    con.execute("UPDATE runs SET seed = seed + 100 WHERE id = 2")
    con.execute("UPDATE sweep_runs SET seed = seed + 100 WHERE rowid = "
                "(SELECT s.rowid FROM sweep_runs s JOIN runs r ON r.settings_hash = "
                "s.settings_hash WHERE r.id = 2 AND s.seed = r.seed - 100)")  # fmt: skip


def _width(con):
    _rekey(con, 2, lambda d: d["world"].update(width=1400.0))


def _temperature(con):
    _rekey(con, 2, lambda d: d["learning"].update(temperature=0.3))


def _swapped_trials(con):
    """Two trials of a run swapped: every sum and count of the row still holds."""
    blob = con.execute("SELECT records FROM trials WHERE run_id = 2").fetchone()[0]
    z = np.load(io.BytesIO(blob))
    cols = {k: z[k].copy() for k in z.files}
    order = np.arange(len(cols["steps"]))
    k = int(np.flatnonzero(cols["steps"] != cols["steps"][0])[0])
    order[0], order[k] = k, 0
    buf = io.BytesIO()
    np.savez_compressed(buf, **{c: v[order] for c, v in cols.items()})
    con.execute("UPDATE trials SET records = ? WHERE run_id = 2", (buf.getvalue(),))


def _steps(con):
    con.execute("UPDATE evaluations SET goals = trials - goals WHERE run_id = 2")
    con.execute("UPDATE evaluations SET steps = NULL WHERE run_id = 2 AND goals = 0")
    con.execute("UPDATE evaluations SET steps = 40 WHERE run_id = 2 AND goals > 0 AND "
                "steps IS NULL")  # fmt: skip


@pytest.mark.parametrize("forge", ["seed", "width", "temperature"])
def test_a_forged_run_whose_sweep_record_stays_is_refused_on_reading(db, capsys, forge):
    with sqlite3.connect(db) as con:
        {"seed": _seed, "width": _width, "temperature": _temperature}[forge](con)
    assert main(["runs", str(db)]) == 2
    assert "are not the 4 its spec gives" in capsys.readouterr().err


@pytest.mark.parametrize(("forge", "where"), [
    (_seed, "table trials, row 2, column records."),
    (_width, "table trials, row 2, column records."),
    (_temperature, "table "),
    (_swapped_trials, "table trials, row 2, column records.steps (trial 1)"),
    (_steps, "table evaluations, row 2, column evaluation.goals"),
])  # fmt: skip
def test_a_forged_run_reads_as_right_and_the_replay_names_it(db, capsys, forge, where):
    with sqlite3.connect(db) as con:
        forge(con)
        # its sweep's record would name other runs than its members (refused on reading):
        # a forger drops the record, and every reading check passes
        con.execute("DELETE FROM sweep_runs")
        con.execute("DELETE FROM sweeps")
    assert main(["runs", str(db)]) == 0
    capsys.readouterr()
    code, out, err = _verify(db, capsys)
    assert code == 2 and "1 disagree" in err
    lines = out.strip().splitlines()
    assert lines and all(f"{db}: table" in line and "stored" in line and "replayed" in line
                         for line in lines)  # fmt: skip
    assert any(where in line for line in lines), lines
    assert all(", row 2," in line for line in lines)  # only the forged run
    code, _, err = _verify(db, capsys, "--record")
    assert code == 2 and "nothing recorded" in err


def test_a_run_trained_on_a_cuda_device_is_not_replayed_and_says_so(db, capsys):
    with sqlite3.connect(db) as con:
        dqn = {"learner": "dqn"}
        _rekey(con, 1, lambda d: d.update(deep={"device": "cuda"}, learning={**d["learning"],
                                                                            **dqn}))  # fmt: skip
    code, out, err = _verify(db, capsys)
    assert code == 0 and "run 1: not replayed: trained on cuda (deep.device)" in out
    assert "3 of 4 runs replayed agree, 0 disagree, 1 not replayed" in err


def test_verify_takes_some_runs_or_a_seeded_sample(db, capsys):
    code, _, err = _verify(db, capsys, "--runs", "1,3-4")
    assert code == 0 and "3 of 3 runs" in err
    code, _, err = _verify(db, capsys, "--sample", "2", "--seed", "5")
    assert code == 0 and "2 of 2 runs" in err
    for bad, words in ((["--runs", "1,x"], "--runs '1,x'"), (["--runs", "9"], "no run with id 9"),
                       (["--sample", "0"], "--sample 0"),
                       (["--runs", "1", "--sample", "1"], "not both")):  # fmt: skip
        code, _, err = _verify(db, capsys, *bad)
        assert code == 2 and words in err and "Traceback" not in err


def test_a_path_named_by_the_data_is_never_opened(db, tmp_path, capsys):
    """A row whose world.name is a path (its key computed again): animate, plot and verify
    play the run in the scenario of its stored text, and never open or quote that file."""
    pytest.importorskip("matplotlib")
    secret = tmp_path / "private.toml"
    secret.write_text("not a scenario SECRET-CONTENT\n")
    with sqlite3.connect(db) as con:
        _rekey(con, 1, lambda d: d["world"].update(name=str(secret)))
        con.execute("UPDATE runs SET world = ? WHERE id = 1", (str(secret),))
    code, _, err = _verify(db, capsys, "--runs", "1")
    assert code == 0 and "1 of 1 runs replayed agree" in err
    gif = tmp_path / "a.gif"
    code = main(["animate", "--db", str(db), "--run", "1", "--out", str(gif), "--no-progress",
                 "--trial", "3"])  # fmt: skip
    cap = capsys.readouterr()
    assert code == 0, cap.out + cap.err
    assert "SECRET" not in cap.out + cap.err and gif.exists()  # never parsed nor quoted


def test_report_verify_replays_first_and_refuses_a_forged_run(tmp_path, capsys):
    pytest.importorskip("markdown_it")
    from bodyexp.experiments.spec import config_path

    db = tmp_path / "r.db"
    sweep = tmp_path / "sim1-quick.toml"
    text = config_path("sim1").read_text().replace("runs = 4", "runs = 1")
    sweep.write_text(
        text.replace(
            "widths = [800, 900, 1000, 1200, 1500, 2000, 2500, 3000]", "widths = [800, 2400]"
        ).replace("trials = 10000", "trials = 300")
    )
    assert main(["sweep", str(sweep), "--quick", "--db", str(db), "--no-progress"]) == 0
    capsys.readouterr()
    out = tmp_path / "rep"
    assert main(["report", str(db), "--out", str(out), "--no-animations", "--verify"]) == 0
    err = capsys.readouterr().err
    assert "every one of 6 runs replayed and agrees" in err
    assert "every one replayed now and agreeing" in (out / "reproduction.md").read_text()
    with sqlite3.connect(db) as con:
        _seed(con)
    assert main(["report", str(db), "--out", str(tmp_path / "rep2"), "--no-animations",
                 "--verify"]) == 2  # fmt: skip
    err = capsys.readouterr().err
    assert "runs do not replay as stored (no report written)" in err and "table " in err
    assert not (tmp_path / "rep2" / "reproduction.md").exists()

"""Every setting says who reads it: a run refuses a changed setting it does not read, its
key holds only what it reads, a sweep runs once what differs only in unread settings, and
a database keyed the old way (every setting) is read as it is and migrated when written."""

from __future__ import annotations

import hashlib
import json
import shutil
import sqlite3
from pathlib import Path

import numpy as np
import pytest

from bodyexp import Settings, SettingsError, run
from bodyexp.experiments.spec import parse_spec
from bodyexp.experiments.storage.store import SCHEMA_VERSION, Store, StoreError
from bodyexp.experiments.sweeps.sweep import run_sweep
from bodyexp.interfaces.cli import main
from bodyexp.model import readers
from bodyexp.model.config import describe, flat_dict
from bodyexp.model.keys import key, key_v1
from bodyexp.model.registered import DECLARED
from bodyexp.model.schemes.registry import NAMES as SCHEMES

DATA = Path(__file__).parent / "data"
#: A database made by bodyexp 0.3.0 (keys of version 1, schema 4) from the sweep files
#: beside it: cases A-E at two hearing ranges (only E reads it) with C under another
#: adjustment rule (C reads none), ORCA, and dqn at two values of learning.temperature
#: (dqn reads deep.temperature instead).
OLD_DB = DATA / "keys-v1.db"


def _s(**changes) -> Settings:
    return Settings().replace(**changes)


# --- who reads what -------------------------------------------------------------------
def test_every_setting_declares_a_reader_that_names_something_that_exists():
    for key_, *_ in describe():
        text = readers.readers_of(Settings(), key_)
        assert any(w in text for w in ("learner", "run", "scheme", "baseline")), (key_, text)
    named = {k for d in DECLARED.values() for k in d.reads}
    for k in named:  # a learner reads only settings declared as read by the declaring ones
        assert readers.declaration(Settings(), k)["by"] == "declared", k
    for d in DECLARED.values():
        for i in d.instead:
            assert i.model in flat_dict(Settings()) and i.own.startswith(d.section + "."), i


@pytest.mark.parametrize(("changes", "words"), [
    ({"case.name": "C", "case.hearing_range": 500.0},
     ["case.hearing_range = 500.0 is not read by this run (case C, learner q-table)",
      "heard within case.hearing_range (case E)"]),
    ({"case.name": "C", "adjustment.rule": "greedy"},
     ["adjustment.rule = 'greedy' is not read", "requests (case A, D, E)"]),
    ({"case.name": "C", "case.request_lifetime": 3}, ["case.request_lifetime", "sends messages"]),
    ({"case.name": "B", "case.speaker_body": "last-move"}, ["speech actions"]),
    ({"learning.learner": "dqn", "learning.temperature": 0.1},
     ["learning.temperature = 0.1 is not read", "the learner q-table",
      "dqn explores at deep.temperature"]),
    ({"learning.learner": "vdn", "learning.alpha": 0.1}, ["vdn learns at the rate vdn.lr"]),
    ({"learning.learner": "ppo", "adjustment.rule": "greedy"}, ["the learners q-table, dqn, vdn"]),
    ({"deep.hidden": 32}, ["deep.hidden = 32 is not read", "the learner dqn"]),
    ({"case.name": "ORCA", "learning.gamma": 0.5}, ["case ORCA, a baseline", "not case ORCA"]),
    ({"orca.margin": 1.0}, ["the orca baseline (case.name = 'ORCA')"]),
    ({"run.evaluation_temperature": 0.1}, ["when run.evaluation_trials > 0"]),
    ({"world.name": "circle-6", "world.length": 3000.0, "world.width": 900.0},
     ["the scenario circle-6 does not use the parameter width"]),
])  # fmt: skip
def test_a_run_refuses_a_changed_setting_it_does_not_read_naming_what_reads_it(changes, words):
    s = _s(**{"run.trials": 5, **changes})
    with pytest.raises(SettingsError) as e:
        run(s, 0)
    for w in words:
        assert w in str(e.value), str(e.value)


@pytest.mark.parametrize("argv", [
    ["run", "--case", "C", "--set", "case.hearing_range=500", "--trials", "5"],
    ["run", "--set", "learning.learner=dqn", "--set", "learning.temperature=0.1", "--trials",
     "5"],
])  # fmt: skip
def test_the_command_line_refuses_it_in_one_line(argv, capsys):
    if "learning.learner=dqn" in argv:
        pytest.importorskip("torch")
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is not read by this run" in err[0]


def test_what_a_run_reads_it_is_keyed_by_and_what_it_does_not_read_changes_nothing():
    base = _s(**{"run.trials": 200, "run.stop_at_convergence": False, "world.width": 800.0})
    for case in SCHEMES:
        s = base.replace(**{"case.name": case})
        other = s.replace(**{"case.hearing_range": 500.0})
        if case == "E":  # it reads the range: another run
            assert other.hash != s.hash and not other.unread()
            continue
        assert other.hash == s.hash and other.unread() == ["case.hearing_range"]
        assert other.normalised() == s
        a, b = run(s, 1), run(other.normalised(), 1)
        assert all(np.array_equal(a.records[c], b.records[c]) for c in a.records.columns)


def test_a_network_learner_fills_the_temperature_slot_once_with_its_own():
    from bodyexp.model.loop.layout import ALPHA, GREEDY, TEMP, pack

    assert pack(Settings())[TEMP] == 0.2
    dqn = _s(**{"learning.learner": "dqn", "deep.temperature": 0.05})
    assert pack(dqn)[TEMP] == 0.05 and pack(dqn)[ALPHA] == Settings().learning.alpha
    assert pack(_s(**{"learning.learner": "vdn"}))[TEMP] == 0.02
    ev = pack(_s(**{"run.evaluation_trials": 5}), evaluation=True)
    assert ev[TEMP] == GREEDY and ev[ALPHA] == 0.0


def test_an_unread_setting_that_cannot_return_to_its_default_is_not_refused():
    # ORCA reads robot.speed_max but not robot.initial_speed, which must stay below it
    s = _s(**{"case.name": "ORCA", "robot.speed_max": 30.0, "robot.initial_speed": 30.0})
    assert s.unread() == [] and s.normalised() == s
    assert s.hash != Settings().replace(**{"case.name": "ORCA"}).hash  # speed_max is read


# --- sweeps -------------------------------------------------------------------------------
SWEEP = {
    "sweep": {"name": "hear", "world": "straightway", "widths": [800], "cases": ["A", "C", "E"],
              "runs": 2, "trials": 60, "axes": {"case.hearing_range": [500.0, 1000.0, 3000.0]}},
    "settings": {"run.stop_at_convergence": False},
}  # fmt: skip


def test_a_sweep_runs_once_what_differs_only_in_settings_its_runs_do_not_read(tmp_path):
    spec = parse_spec(SWEEP)
    assert len(spec.tasks()) == 18
    assert spec.notes == ("case.hearing_range is not read by the runs of case A, learner "
                          "q-table; case C, learner q-table: each of those is one run for all "
                          "its values",)  # fmt: skip
    with Store(tmp_path / "x.db") as st:
        report = run_sweep(spec, st, workers=1, progress=False)
        assert report.total == 10 and report.ran == 10  # A and C twice each, E six times
        runs = st.runs()
        assert len(st.sweep_keys("hear")) == 10
    stored = {r["case_name"]: json.loads(json.dumps(r.settings)) for r in runs}
    assert stored["C"]["case"]["hearing_range"] == 1000.0  # stored as run: at its default
    for r in runs:
        s = Settings().replace(**flat_dict(r.settings))
        assert r["settings_hash"] == s.hash and s.unread() == []


def test_a_sweep_setting_that_no_run_reads_is_refused_naming_it():
    bad = {**SWEEP, "sweep": {**SWEEP["sweep"], "cases": ["A", "C"]}}
    with pytest.raises(SettingsError, match=r"no run of the sweep reads case\.hearing_range"):
        parse_spec(bad)
    bad = {**SWEEP, "overrides": {"case.name=C": {"adjustment.rule": "greedy"}}}
    with pytest.raises(SettingsError, match=r"no run of the sweep reads adjustment\.rule"):
        parse_spec(bad)


def test_the_hearing_study_computes_each_a_and_c_run_once():
    from bodyexp.experiments.spec import study_variant
    from bodyexp.model.tomlfile import read_toml
    from bodyexp.studies.learners import parse_learners

    data = read_toml(Path(__file__).parents[1] / "configs" / "hearing.toml", "study file")
    specs = parse_learners(study_variant(data, False, "hearing.toml")).specs
    assert len(specs) == 3  # a scene per range
    keys: dict[str, set] = {}
    for sp in specs:
        for s, seed in sp.tasks():
            keys.setdefault(s.case.name, set()).add((s.hash, seed))
    runs = specs[0].runs
    assert len(keys["A"]) == len(keys["C"]) == runs and len(keys["E"]) == 3 * runs


# --- keys and databases of version 1 ------------------------------------------------------
def test_version_1_keys_are_those_bodyexp_0_3_made():
    text = Path(__file__).parents[1] / "src/bodyexp/model/world/scenarios/straightway.toml"
    assert key_v1(Settings(), text.read_text()) == "1e0f631b5653490e"
    with sqlite3.connect(OLD_DB) as db:
        rows = db.execute("SELECT settings_hash, settings, scenario FROM runs").fetchall()
    from bodyexp.model.config import from_dict

    for old, settings, scenario in rows:
        s = from_dict(json.loads(settings), world=False)
        assert key_v1(s, scenario) == old
        assert key(s, scenario) == key(s.normalised(), scenario)


def _copy(tmp_path) -> Path:
    db = tmp_path / "old.db"
    shutil.copy(OLD_DB, db)
    for f in DATA.glob("*.toml"):
        shutil.copy(f, tmp_path / f.name)
    return db


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_a_database_of_version_1_keys_is_read_as_it_is_under_todays_keys(tmp_path, capsys):
    db = _copy(tmp_path)
    before = _digest(db)
    with Store(db, readonly=True) as st:
        assert st.schema == "4" and st.keys == 1
        runs = st.runs()
        # A-D at two ranges are one run each; dqn at two learning.temperature values too
        assert len(runs) == 16
        for r in runs:
            assert r["settings_hash"] == Settings().replace(**flat_dict(r.settings)).hash
        assert len(st.sweep_keys("keys-v1-tables")) == 12
        assert len(st.sweep_keys("keys-v1-dqn")) == 2
        assert st.done_keys() == {(r["settings_hash"], r["seed"]) for r in runs}
    assert main(["runs", str(db)]) == 0
    assert "16 runs match" in capsys.readouterr().out
    assert _digest(db) == before and sorted(p.name for p in tmp_path.glob("old.db*")) == ["old.db"]


def test_a_database_of_version_1_keys_is_migrated_when_written_losing_no_run(tmp_path):
    db = _copy(tmp_path)
    with sqlite3.connect(db) as con:
        blobs = {json.dumps(json.loads(s), sort_keys=True): b for s, b in con.execute(
            "SELECT settings, records FROM runs JOIN trials ON id = run_id")}  # fmt: skip
    with Store(db, readonly=True) as st:
        seen = {(r["settings_hash"], r["seed"]): r["id"] for r in st.runs()}
    with Store(db) as st:
        assert st.schema == str(SCHEMA_VERSION) and st.keys == 2
        runs = st.runs()
        assert {(r["settings_hash"], r["seed"]): r["id"] for r in runs} == seen
        for r in runs:  # stored as run: nothing it does not read off its default
            s = Settings().replace(**flat_dict(r.settings))
            assert s.unread() == [] and key(s, st.scenario(r["id"])) == r["settings_hash"]
        kept = {r["id"]: st._records(r) for r in runs}
        assert len(kept) == 16
    with sqlite3.connect(db) as con:
        for rid, b in con.execute("SELECT run_id, records FROM trials"):
            assert b in blobs.values(), rid  # every kept record is one stored before
        assert con.execute("PRAGMA integrity_check").fetchone() == ("ok",)
        # the evaluations table of schema 4 (one play a run) gained each row's play
        plays = con.execute("SELECT play, count(*) FROM evaluations GROUP BY play").fetchall()
        assert plays == [("greedy", 12)]  # the 12 table runs kept, evaluated greedily
    # every sweep of the files resumed: nothing to compute, every run already there
    import tomllib

    for name in ("tables", "orca", "dqn"):
        data = tomllib.loads((tmp_path / f"{name}.toml").read_text())
        if name == "tables":  # today that file is refused: C reads no adjustment rule
            with pytest.raises(SettingsError, match="no run of the sweep reads adjustment"):
                parse_spec(data)
            del data["overrides"]
        if name == "orca":  # likewise: ORCA plays one trial, whatever run.trials says
            with pytest.raises(SettingsError, match=r"no run of the sweep reads run\.trials"):
                parse_spec(data)
            del data["sweep"]["trials"]
        if name == "dqn":  # and dqn explores at deep.temperature, not learning.temperature
            with pytest.raises(SettingsError, match=r"dqn explores at deep\.temperature"):
                parse_spec(data)
            del data["sweep"]["axes"]
        spec = parse_spec(data)
        if spec.extras():
            pytest.importorskip({"deep": "torch", "orca": "pyrvo"}[spec.extras()[0]])
        with Store(db) as st:
            report = run_sweep(spec, st, workers=1, progress=False)
        assert report.ran == 0 and report.already == report.total, name


def test_a_row_whose_old_key_is_not_its_own_refuses_the_migration_untouched(tmp_path):
    db = _copy(tmp_path)
    with sqlite3.connect(db) as con:
        con.execute("UPDATE runs SET settings_hash = '0123456789abcdef' WHERE id = 3")
        con.execute("UPDATE sweep_runs SET settings_hash = '0123456789abcdef' WHERE rowid = 1")
    before = _digest(db)
    with pytest.raises(StoreError, match=r"table runs, row 3, column settings_hash"):
        Store(db)
    assert _digest(db) == before


def test_two_runs_that_become_one_with_different_records_refuse_the_migration(tmp_path):
    db = _copy(tmp_path)
    with sqlite3.connect(db) as con:
        # run 2 (case A at the default range) is one run with run 1 (A at 500 mm)
        con.execute("UPDATE trials SET records = (SELECT records FROM trials WHERE run_id = 10) "
                    "WHERE run_id = 2")  # fmt: skip
    before = _digest(db)
    with pytest.raises(StoreError, match=r"runs 1 and 2 are one run .* their trials differ"):
        Store(db)
    assert _digest(db) == before

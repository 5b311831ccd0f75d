"""A run's learned values played without learning (run.evaluation_trials): greedy,
leaving the values as learned, a function of settings and seed, stored with the run, and
read from databases of the schema before it."""

import json
import shutil
import sqlite3
from dataclasses import replace

import numpy as np
import pytest

import bodyexp
from bodyexp.experiments.spec import parse_spec
from bodyexp.experiments.storage.store import SCHEMA_VERSION, Store, StoreError
from bodyexp.experiments.sweeps.sweep import run_sweep
from bodyexp.interfaces.cli import main
from bodyexp.model.config import from_dict
from bodyexp.model.learners.play import evaluate_values, play_values
from bodyexp.model.loop.model import Model
from bodyexp.model.loop.rng import seed_state


def _settings(**run):
    return from_dict({"world": {"width": 1500}, "run": {"evaluation_trials": 50, **run}})


@pytest.mark.parametrize("case", ["A", "C"])
def test_a_greedy_evaluation_draws_nothing_where_no_two_values_tie(case):
    """Q-values without ties: at temperature 0 every choice (and, in case A, every
    answer to a request) is the best one, so generators in different states play the
    same trials; at the learning temperature they do not."""
    for temperature, same in ((0.0, True), (0.2, False)):
        s = from_dict({"world": {"width": 1500}, "case": {"name": case},
                       "run": {"evaluation_trials": 30, "max_steps": 300,
                               "evaluation_temperature": temperature}})  # fmt: skip
        model = Model.build(s)
        q = np.random.default_rng(7).normal(size=model.new_q().shape)
        a, _ = play_values(model, q, seed_state(1), 30)
        b, _ = play_values(model, q, seed_state(2), 30)
        assert np.array_equal(a, b) is same, temperature


def test_an_evaluation_leaves_the_values_as_learned_and_repeats():
    s = _settings()
    model = Model.build(s)
    q = np.random.default_rng(3).normal(size=model.new_q().shape)
    kept = q.copy()
    first, _ = play_values(model, q, seed_state(5), 50)
    assert np.array_equal(q, kept)
    again, _ = play_values(model, q, seed_state(5), 50)
    assert np.array_equal(again, first)
    assert first.shape[0] == 50


def test_a_converged_run_is_evaluated_and_its_untrained_values_are_not_as_good():
    s = _settings()
    result = bodyexp.run(s, 0)
    assert result.converged and result.evaluation is not None
    assert result.evaluation.trials == 50
    assert result.evaluation.rate >= 0.9  # the learned passing, played greedily
    assert result.evaluation.steps is not None and result.evaluation.steps > 0
    model = Model.build(s)
    untrained = evaluate_values(model, replace(result, q=model.new_q()), seed_state(0))
    assert untrained.goals < result.evaluation.goals
    assert bodyexp.run(s, 0).evaluation == result.evaluation  # settings and seed decide it
    assert bodyexp.run(from_dict({"world": {"width": 1500}}), 0).evaluation is None
    assert result.summary()["evaluation"] == result.evaluation.to_dict()


def test_the_settings_of_the_evaluation_are_checked_and_in_the_hash():
    with pytest.raises(bodyexp.SettingsError, match=r"run\.evaluation_trials"):
        from_dict({"run": {"evaluation_trials": -1}})
    with pytest.raises(bodyexp.SettingsError, match=r"run\.evaluation_temperature"):
        from_dict({"run": {"evaluation_temperature": -0.5}})
    default = from_dict({}).hash
    assert from_dict({"run": {"evaluation_trials": 0}}).hash == default
    assert from_dict({"run": {"evaluation_trials": 100}}).hash != default
    assert _settings(evaluation_temperature=0.1).hash != _settings().hash


SWEEP = {"sweep": {"name": "ev", "world": "straightway", "widths": [1500], "cases": ["C"],
                   "runs": 2, "trials": 300},
         "settings": {"run.evaluation_trials": 20}}  # fmt: skip


@pytest.fixture(scope="module")
def evaluated_source(tmp_path_factory):
    db = tmp_path_factory.mktemp("evaluated") / "ev.db"
    with Store(db) as st:
        run_sweep(parse_spec(SWEEP), st, workers=1, progress=False)
    with sqlite3.connect(db) as con:
        con.execute("PRAGMA journal_mode=DELETE")  # one file to copy
    return db


@pytest.fixture
def evaluated_db(evaluated_source, tmp_path):
    db = tmp_path / "ev.db"
    shutil.copy(evaluated_source, db)
    return db


def test_a_sweep_stores_each_run_s_evaluation_and_the_commands_show_it(evaluated_db, tmp_path,
                                                                      capsys):  # fmt: skip
    spec = parse_spec(SWEEP)
    with Store(evaluated_db, readonly=True) as st:
        runs = st.runs()
    assert len(runs) == 2
    for r, (settings, seed) in zip(sorted(runs, key=lambda r: r["seed"]), spec.tasks(),
                                   strict=True):  # fmt: skip
        ev = bodyexp.run(settings, seed).evaluation
        assert (r["eval_trials"], r["eval_goals"], r["eval_steps"]) == (ev.trials, ev.goals,
                                                                       ev.steps)  # fmt: skip
    assert main(["runs", str(evaluated_db), "--json"]) == 0
    shown = json.loads(capsys.readouterr().out)
    assert [row["eval_trials"] for row in shown["runs"]] == [20, 20]
    assert main(["runs", str(evaluated_db)]) == 0
    assert "greedy" in capsys.readouterr().out
    out = tmp_path / "x"
    assert main(["export", str(evaluated_db), "--format", "csv", "--out", str(out)]) == 0
    header = (out / "runs.csv").read_text().splitlines()[0].split(",")
    assert {"eval_trials", "eval_goals", "eval_steps"} <= set(header)


def _as_schema_3(db):
    with sqlite3.connect(db) as con:
        con.execute("PRAGMA journal_mode=DELETE")
        con.execute("DROP TABLE evaluations")
        con.execute("DROP TABLE verified")  # nor the verified table of schema 6
        con.execute("UPDATE meta SET value = '3' WHERE key = 'schema'")
        con.execute("UPDATE runs SET settings = json_remove(settings, '$.run.evaluation_trials')")
        # a run of schema 3 had the key (of version 1) of its settings, which had no
        # evaluation
        import json

        from bodyexp.model.config import from_dict
        from bodyexp.model.keys import key_v1

        rows = con.execute("SELECT id, settings_hash, settings, scenario FROM runs").fetchall()
        for rid, old, settings, scenario in rows:
            new = key_v1(from_dict(json.loads(settings), world=False), scenario)
            con.execute("UPDATE runs SET settings_hash = ? WHERE id = ?", (new, rid))
            con.execute("UPDATE sweep_runs SET settings_hash = ? WHERE settings_hash = ?",
                        (new, old))  # fmt: skip


def test_a_schema_3_database_is_read_as_it_is_and_upgraded_when_written(evaluated_db):
    db = evaluated_db  # made a file of schema 3: no evaluations, nor their setting
    _as_schema_3(db)
    before = db.read_bytes()
    with Store(db, readonly=True) as st:
        assert st.schema == "3"
        assert [r["eval_trials"] for r in st.runs()] == [None, None]
    assert db.read_bytes() == before  # read only: untouched
    with Store(db) as st:
        assert st.schema == str(SCHEMA_VERSION)
        assert len(st.runs()) == 2
        later = {**SWEEP, "sweep": {**SWEEP["sweep"], "seed": 2, "name": "ev-later"}}
        run_sweep(parse_spec(later), st, workers=1, progress=False)  # evaluated runs join
        assert sorted(r["eval_trials"] is None for r in st.runs()) == [False, False, True, True]
    with sqlite3.connect(db) as con:
        assert con.execute("SELECT value FROM meta WHERE key = 'schema'").fetchone() == (
            str(SCHEMA_VERSION),
        )


@pytest.mark.parametrize("sql, words", [
    ("UPDATE evaluations SET goals = 21", "table evaluations, row 1, column goals"),
    ("UPDATE evaluations SET trials = 5", "table evaluations, row 1, column trials"),
    ("UPDATE evaluations SET steps = 'x'", "table evaluations, row 1, column steps"),
    ("DELETE FROM evaluations WHERE run_id = 1", "table evaluations has no row for run 1"),
])  # fmt: skip
def test_a_bad_evaluation_row_is_refused_naming_it(evaluated_db, capsys, sql, words):
    with sqlite3.connect(evaluated_db) as con:
        assert con.execute("SELECT goals FROM evaluations WHERE run_id = 1").fetchone()[0] > 0
        con.execute(sql)
    assert main(["runs", str(evaluated_db)]) == 2
    assert words in capsys.readouterr().err


def test_a_database_of_an_unknown_schema_is_still_refused(evaluated_db):
    with sqlite3.connect(evaluated_db) as con:
        con.execute("UPDATE meta SET value = '2' WHERE key = 'schema'")
    with pytest.raises(StoreError, match="schema 2"):
        Store(evaluated_db, readonly=True)


def test_bodyexp_run_says_how_the_learned_policy_plays(capsys):
    argv = ["run", "--width", "1500", "--set", "run.evaluation_trials=20"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    ev = bodyexp.run(_settings(evaluation_trials=20), 0).evaluation
    assert (f"learned policy played without learning: every robot at its goal in {ev.goals} "
            f"of 20 trials") in out  # fmt: skip
    assert main(["run", "--width", "1500"]) == 0
    assert "learned policy" not in capsys.readouterr().out


@pytest.mark.parametrize(("sql", "words"), [
    ("INSERT INTO evaluations SELECT run_id, 'sampled', trials, goals, steps FROM evaluations "
     "WHERE run_id = 1", "table evaluations, row 3, column play: 'sampled'"),
    ("UPDATE evaluations SET play = 'boltzmann' WHERE run_id = 1",
     "table evaluations, row 1, column play: 'boltzmann'"),
    ("UPDATE evaluations SET play = 'cheat' WHERE run_id = 2", "column play: 'cheat'"),
])  # fmt: skip
def test_an_evaluation_of_a_play_the_run_has_not_is_refused(evaluated_db, capsys, sql, words):
    """A table's run has one play, its run.evaluation_temperature's (greedy at 0): a row of
    another play, or a second one, is not one of its evaluations."""
    with sqlite3.connect(evaluated_db) as con:
        con.execute(sql)
    assert main(["runs", str(evaluated_db)]) == 2
    assert words in capsys.readouterr().err

"""The search over readings: its file, its space, and a tiny search run end to end and
resumed."""

import pytest

from bodyexp.experiments.search import parse_search
from bodyexp.experiments.spec import config_path, study_variant
from bodyexp.model.config import SettingsError
from bodyexp.model.tomlfile import read_toml

TINY = """
[study]
kind = "search"
name = "tiny-search"
cases = ["A", "C"]
runs = 4
seed = 0
trials = 3
best = 1
heldout_seeds = [16]
heldout_runs = 4
heldout_quick = true

[study.worlds.straightway]
widths = [800, 3000]
trials = 300
paper = "sim1"

[space.lifetime_a]
setting = "case.request_lifetime"
values = [0, 2]
cases = ["A"]

[space.fig8_steps]
setting = "run.steps_measure"
values = ["streak-mean", "first-goal"]
"""


def test_the_shipped_search_covers_the_open_readings():
    s = parse_search(study_variant(read_toml(config_path("search")), False, "search"))
    settings = {d.setting for d in s.space}
    for key in ("case.request_lifetime", "robot.decide", "adjustment.rule", "run.steps_measure",
                "learning.distance_unit", "robot.initial_speed", "case.request_answer",
                "robot.speed_change", "case.speaker_body", "world.name",
                "learning.selection"):  # fmt: skip
        assert key in settings, key
    rules = next(d for d in s.space if d.setting == "adjustment.rule").values
    assert {"boltzmann", "greedy", "joint"} <= set(rules)  # the variants of the adjustment
    life = [d for d in s.space if d.setting == "case.request_lifetime"]
    assert {d.cases for d in life} == {("A",), ("B",)}  # separately for A and B
    assert all(len(d.values) >= 2 for d in s.space)
    # the default reading is today's settings: its runs are today's runs
    from bodyexp import Settings

    point = next(p for p in s.spec(s.default, "straightway").points()
                 if p.case.name == "A" and p.world.width == 800)  # fmt: skip
    assert point.hash == Settings().replace(**{"world.width": 800.0}).hash
    quick = parse_search(study_variant(read_toml(config_path("search")), True, "search"))
    assert quick.name == "search-quick" and quick.trials < s.trials


@pytest.mark.parametrize(("change", "message"), [
    ('values = [0, 2]\ncases = ["A"]', None),
    ('values = [0, "two"]\ncases = ["A"]', "case.request_lifetime"),
    ('values = [0, 2]\ncases = ["A"]\nbogus = 1', "unknown key space.lifetime_a.bogus"),
    ('values = [0]\ncases = ["A"]', "two or more"),
])  # fmt: skip
def test_a_search_file_with_an_unknown_reading_or_value_is_refused_naming_it(change, message):
    import tomllib

    text = TINY.replace('values = [0, 2]\ncases = ["A"]', change, 1)
    if message is None:
        parse_search(tomllib.loads(text))
        return
    with pytest.raises(SettingsError, match=message):
        parse_search(tomllib.loads(text))


def test_overlapping_seed_sets_are_refused():
    import tomllib

    with pytest.raises(SettingsError, match="must not overlap"):
        parse_search(tomllib.loads(TINY.replace("heldout_seeds = [16]", "heldout_seeds = [2]")))


@pytest.mark.slow
def test_a_tiny_search_runs_resumes_and_writes_its_tables(tmp_path, capsys):
    pytest.importorskip("optuna")
    from bodyexp.interfaces.cli import main

    f = tmp_path / "s.toml"
    f.write_text(TINY)
    db = tmp_path / "new" / "folder" / "r.db"  # made as needed, for the search's state too
    out = tmp_path / "out"
    argv = ["study", str(f), "--db", str(db), "--out", str(out), "--no-progress"]
    assert main(argv) == 0
    md = (out / "search.md").read_text()
    rows = (out / "search.csv").read_text().splitlines()
    assert rows[0].startswith("number,tag,rung,runs,lifetime_a,fig8_steps,")
    tags = [r.split(",")[1] for r in rows[1:]]
    assert len(set(tags)) == len(tags) and 2 <= len(tags) <= 3  # each reading once
    assert f"Search: {len(tags)} readings of 4 in the space" in md and "today's defaults" in md
    assert "Held out: seeds 16..19" in md
    first = (out / "search.csv").read_text()
    capsys.readouterr()
    # the same command again: nothing is run again, the same tables
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "0 run now" in err and "reading 1 of" not in err
    assert (out / "search.csv").read_text() == first


@pytest.mark.slow
def test_a_damaged_search_state_is_refused_naming_it(tmp_path, capsys):
    pytest.importorskip("optuna")
    from bodyexp.interfaces.cli import main

    f = tmp_path / "s.toml"
    f.write_text(TINY)
    db = tmp_path / "r.db"
    (tmp_path / "r.db.search.sqlite").write_bytes(b"not a database" * 100)
    assert main(["study", str(f), "--db", str(db), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "r.db.search.sqlite cannot be used" in err and "Traceback" not in err


def test_a_search_begins_no_reading_once_its_time_budget_is_spent(tmp_path):
    optuna = pytest.importorskip("optuna")
    import tomllib

    from bodyexp.experiments.search import search, spent

    text = TINY.replace("trials = 3\n", "trials = 3\nminutes = 2\n", 1)
    study = parse_search(tomllib.loads(text))
    db = tmp_path / "r.db"
    opt = optuna.create_study(study_name=study.name, storage=f"sqlite:///{db}.search.sqlite",
                              direction="maximize")  # fmt: skip
    dist = {d.name: optuna.distributions.CategoricalDistribution([0, 1]) for d in study.space}
    scores = {"score": 0.5, "all": 0.1}
    for k, seconds in enumerate((70.0, 55.0)):  # two readings, 125 s: over the 2 minutes
        opt.add_trial(optuna.trial.create_trial(
            params={d.name: k for d in study.space}, distributions=dist, value=0.5,
            user_attrs={"seconds": seconds, "scores": scores}))  # fmt: skip
    assert spent(opt.trials) == 125.0

    def run(specs, seconds):
        assert seconds == pytest.approx(180.0 - 125.0)  # what is left of the budget
        raise AssertionError("a reading was begun after the budget")

    code, rows = search(study, db, run)
    assert code == 0 and [r["number"] for r in rows] == [0, 1] and study.seconds == 125.0
    # with the budget not yet spent the search goes on (and here, asks for a run)
    study.minutes = 3
    with pytest.raises(AssertionError, match="begun after"):
        search(study, db, run)


def test_the_held_out_readings_are_the_best_others_and_the_defaults():
    import tomllib

    from bodyexp.experiments.search import best

    study = parse_search(tomllib.loads(TINY.replace("best = 1", "best = 2")))
    readings = [{"lifetime_a": a, "fig8_steps": f} for a in (0, 2)
                for f in ("streak-mean", "first-goal")]  # fmt: skip
    scores = (0.9, 0.2, 0.5, 0.7)
    rows = [{"number": k, "tag": study.tag(r), "reading": r, "score": scores[k]}
            for k, r in enumerate(readings)]  # fmt: skip
    picked = best(study, rows)
    # the defaults score best, yet two others are held out beside them
    assert picked == [readings[3], readings[2], study.default] and readings[0] == study.default


def test_a_search_whose_space_grew_reads_its_earlier_readings_with_the_new_default(tmp_path):
    optuna = pytest.importorskip("optuna")
    import tomllib

    from bodyexp.experiments.search import search

    study = parse_search(tomllib.loads(TINY.replace("trials = 3\n", "trials = 2\n", 1)))
    db = tmp_path / "r.db"
    opt = optuna.create_study(study_name=study.name, storage=f"sqlite:///{db}.search.sqlite",
                              direction="maximize")  # fmt: skip
    # two readings stored while the space had only lifetime_a
    dist = {"lifetime_a": optuna.distributions.CategoricalDistribution([0, 1])}
    for k in (1, 0):
        scores = {"score": 0.5 - k / 10, "all": 0.0}
        opt.add_trial(optuna.trial.create_trial(
            params={"lifetime_a": k}, distributions=dist, value=scores["score"],
            user_attrs={"seconds": 1.0, "scores": scores}))  # fmt: skip

    def run(specs, seconds):
        raise AssertionError("nothing is to run: the study has its two readings")

    code, rows = search(study, db, run)
    assert code == 0
    assert [r["reading"] for r in rows] == [
        {"lifetime_a": 2, "fig8_steps": "streak-mean"},
        {"lifetime_a": 0, "fig8_steps": "streak-mean"},
    ]
    assert rows[1]["tag"] == study.tag(study.default)


@pytest.mark.parametrize("entry, message", [
    ('[space.x]\nsetting = "case.request_lifetime"\nvalues = [2, 0]\n',
     "space.x.values = [2, 0] is not allowed: the first value must be today's default of "
     "case.request_lifetime, 0"),
    ('[space.x]\nsetting = "sensing.sectors_centred"\nvalues = [false, true]\n',
     "the first value must be today's default of sensing.sectors_centred, True"),
    ('[space.x]\nsetting = "world.name"\nvalues = ["crossroad", "crossroad-arms"]\n',
     "the first value must be today's default of world.name, 'straightway'"),
])  # fmt: skip
def test_an_entry_whose_first_value_is_not_the_default_is_refused(entry, message):
    import tomllib

    with pytest.raises(SettingsError) as e:
        parse_search(tomllib.loads(TINY + entry))
    assert message in str(e.value)


def _two_minute_heldout(tmp_path):
    """A search with a 2-minute held-out budget: (study, db, two readings, all picked)."""
    import tomllib

    study = parse_search(tomllib.loads(TINY.replace("best = 1", "best = 2\nheldout_minutes = 2")))
    db = tmp_path / "r.db"
    others = [{"lifetime_a": 2, "fig8_steps": "first-goal"},
              {"lifetime_a": 2, "fig8_steps": "streak-mean"}]  # fmt: skip
    picked = [*others, study.default]
    return study, db, others, picked


def test_the_held_out_stage_runs_the_defaults_first_and_begins_nothing_after_its_budget(
        tmp_path):  # fmt: skip
    pytest.importorskip("optuna")
    from bodyexp.experiments.search import _state, heldout, heldout_seconds

    study, db, others, picked = _two_minute_heldout(tmp_path)
    ran = []

    def run(specs, seconds):
        ran.append({s.name.split("/")[2] for s in specs})
        return 0

    code, done = heldout(study, db, picked, run)  # no time spent yet: every reading runs
    assert code == 0 and done == [study.default, *others]
    assert ran == [{study.tag(r)} for r in done]
    # the stage has taken 100 s: under the 2 minutes, so a resumed stage goes on; after
    # 130 s it begins no reading it has not finished, and keeps those it has
    opt = _state(study, db, 0)
    for reading, seconds in ((study.default, 60.0), (others[0], 40.0), (others[1], 0.0)):
        complete = reading is not others[1]
        opt.set_user_attr(f"heldout:{study.tag(reading)}",
                          {"seconds": seconds, "complete": complete})  # fmt: skip
    ran.clear()
    code, done = heldout(study, db, picked, run)
    assert done == [study.default, *others] and len(ran) == 3
    opt.set_user_attr(f"heldout:{study.tag(others[0])}", {"seconds": 70.0, "complete": True})
    opt.set_user_attr(f"heldout:{study.tag(others[1])}", {"seconds": 0.0, "complete": False})
    ran.clear()
    code, done = heldout(study, db, picked, run)
    assert code == 0 and done == [study.default, others[0]] and len(ran) == 2
    assert heldout_seconds(study, db) >= 130.0
    # a run that fails ends the stage with its code, keeping what was held out before it
    code, done = heldout(study, db, picked, lambda specs, seconds: 130)
    assert code == 130 and done == []


def test_the_held_out_reading_running_when_the_budget_is_spent_is_stopped_and_named(
        tmp_path):  # fmt: skip
    pytest.importorskip("optuna")
    from bodyexp.experiments.search import _state, heldout, write_tables

    study, db, others, picked = _two_minute_heldout(tmp_path)
    opt = _state(study, db, 0)
    opt.set_user_attr(f"heldout:{study.tag(study.default)}", {"seconds": 100.0, "complete": True})
    budgets = []

    def run(specs, seconds):
        budgets.append(seconds)
        return 124 if len(budgets) == 2 else 0  # the second reading outlasts the budget

    code, done = heldout(study, db, picked, run, timed_out=124)
    # the defaults, complete, run without a budget; the next gets the 20 s left, is
    # stopped, and no reading is begun after it
    assert code == 0 and done == [study.default] and study.stopped == others[0]
    assert budgets[0] is None and budgets[1] == pytest.approx(20.0, abs=1.0) and len(budgets) == 2
    record = _state(study, db, 0).user_attrs[f"heldout:{study.tag(others[0])}"]
    assert record["complete"] is False and record["seconds"] >= 0
    study.seconds = 60.0
    md = write_tables(study, [], [], tmp_path, left=others)[-1].read_text()
    assert "stopped at the budget" in md and md.count("stopped at the budget") == 1
    # without `timed_out` the code is an error that ends the stage
    budgets.clear()
    code, done = heldout(study, db, picked, run)
    assert code == 124 and study.stopped is None


def test_a_screening_reading_stopped_at_the_budget_is_not_counted(tmp_path):
    optuna = pytest.importorskip("optuna")
    import tomllib

    from bodyexp.experiments.search import search

    study = parse_search(
        tomllib.loads(TINY.replace("trials = 3\n", "trials = 3\nminutes = 2\n", 1))
    )
    db = tmp_path / "r.db"
    budgets = []

    def run(specs, seconds):
        budgets.append(seconds)
        return 124

    code, rows = search(study, db, run, timed_out=124)
    assert code == 0 and rows == [] and budgets == [120.0]
    opt = optuna.load_study(study_name=study.name, storage=f"sqlite:///{db}.search.sqlite")
    assert [t.state for t in opt.trials] == [optuna.trial.TrialState.FAIL]


@pytest.mark.slow
def test_a_sweep_of_the_command_line_stopped_at_its_budget_exits_with_124(tmp_path, capsys):
    import argparse

    from bodyexp.experiments.spec import parse_spec
    from bodyexp.interfaces.cli.experiment_commands import TIMED_OUT, _execute_sweep

    spec = parse_spec({"sweep": {"name": "b", "world": "straightway", "widths": [800],
                                 "cases": ["C"], "runs": 1, "trials": 50}})  # fmt: skip
    args = argparse.Namespace(db=str(tmp_path / "b.db"), workers=1, scheduler=None,
                              no_progress=True)  # fmt: skip
    assert _execute_sweep(spec, args, seconds=0) == TIMED_OUT == 124
    assert "stopped at its time budget; 0 finished runs are kept" in capsys.readouterr().err
    assert _execute_sweep(spec, args, seconds=None) == 0


RUNGS = (TINY.replace("runs = 4\nseed = 0\ntrials = 3", "runs = 8\nseed = 0\ntrials = 4\n"
                      "rungs = [4]\neta = 2")
         .replace("widths = [800, 3000]\n", "widths = [800, 3000]\nscreen = [800]\n")
         .replace("heldout_seeds = [16]", "heldout_seeds = [20]"))  # fmt: skip


@pytest.mark.parametrize(("change", "message"), [
    (("rungs = [4]", "rungs = [8]"), r"study\.rungs = \[8\] is not allowed: .* below study\.runs"),
    (("rungs = [4]", "rungs = [3]"), r"study\.rungs = \[3\] is not allowed: .* at least 4"),
    (("rungs = [4]", "rungs = [6, 5]"), r"study\.rungs = \[6, 5\] is not allowed: .* rising"),
    (("eta = 2", "eta = 1"), r"study\.eta = 1 is not allowed: an integer in \[2, 10\]"),
    (("screen = [800]", "screen = [900]"), r"screen = \[900\] is not allowed: a list of some"),
    (("rungs = [4]\n", ""), r"screen is given without study\.rungs"),
    (("screen = [800]", "screen = [[800], [800]]"), r"or one such list per rung \(1;"),
    (("screen = [800]", "screen = [[]]"), r"rung 1 screens no world"),
])  # fmt: skip
def test_a_bad_rung_is_refused_naming_it(change, message):
    import tomllib

    with pytest.raises(SettingsError, match=message):
        parse_search(tomllib.loads(RUNGS.replace(*change)))


def _screen(tmp_path, name, **runner):
    """The tiny search with two rungs, screened into a database of its own."""
    from bodyexp.experiments import search as sr
    from bodyexp.experiments.storage.store import Store
    from bodyexp.experiments.sweeps.sweep import run_sweep

    study = parse_search(read_toml_text(RUNGS))
    db = tmp_path / f"{name}.db"

    def run(specs, seconds):
        with Store(db) as st:
            for spec in specs:
                run_sweep(spec, st, progress=False, **runner)
        return 0

    code, rows = sr.search(study, db, run)
    assert code == 0
    return study, db, rows


def read_toml_text(text):
    import tomllib

    return tomllib.loads(text)


@pytest.mark.slow
def test_successive_halving_sends_the_best_of_a_rung_up_and_reuses_its_runs(tmp_path):
    pytest.importorskip("optuna")
    from bodyexp.experiments import search as sr
    from bodyexp.experiments.storage.store import Store

    study, db, rows = _screen(tmp_path, "one", workers=1)
    first = [r for r in rows]
    assert study.levels == 2 and {r["rung"] for r in rows} == {0, 1}
    up = [r for r in rows if r["rung"] == 1]
    assert len(up) == -(-len(rows) // 2)  # a half, rounded up
    # the readings that went up are those of the best first-rung scores
    opt = sr._state(study, db, study.sampler_seed)
    zero = {study.tag(sr._reading(study, t)): t.user_attrs["scores"]["score"]
            for t in opt.trials if t.state.name == "COMPLETE"}  # fmt: skip
    worst_up = min(zero[r["tag"]] for r in up)
    assert all(zero[r["tag"]] <= worst_up for r in rows if r["rung"] == 0)
    with Store(db, readonly=True) as st:
        for r in rows:
            low = st.runs({(s.hash, seed) for s, seed in study.spec(r["reading"], "straightway",
                                                                     rung=0).tasks()})  # fmt: skip
            assert len(low) == 4 * 2  # 4 seeds, 2 cases, at the screen width
            assert {x["width"] for x in low} == {800}
        top = up[0]["reading"]
        full = st.runs({(s.hash, seed) for s, seed in study.spec(top, "straightway").tasks()})
        low = st.runs({(s.hash, seed) for s, seed in study.spec(top, "straightway",
                                                                 rung=0).tasks()})  # fmt: skip
        assert len(full) == 8 * 2 * 2  # 8 seeds, 2 cases, 2 widths
        # the first rung's runs are the last rung's: none ran twice
        assert {x["id"] for x in low} <= {x["id"] for x in full}
    # resumed: nothing new is run, the same readings at the same rungs
    _, _, again = _screen(tmp_path, "one", workers=1)
    assert again == first
    md = sr.write_tables(study, rows, [], tmp_path / "out")[-1].read_text()
    assert "Successive halving (one reading in 2 goes up): rung 1, 4 runs per point" in md


@pytest.mark.slow
def test_a_search_with_rungs_gives_the_same_readings_on_a_dask_cluster(tmp_path):
    pytest.importorskip("optuna")
    distributed = pytest.importorskip("dask.distributed")

    _, _, local = _screen(tmp_path, "local", workers=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:  # fmt: skip
        _, _, dask = _screen(tmp_path, "dask", scheduler=cluster.scheduler_address)
    assert dask == local


def test_a_world_may_be_left_out_of_the_first_rungs():
    import tomllib

    text = RUNGS.replace("rungs = [4]", "rungs = [4, 6]").replace(
        "screen = [800]", "screen = [[800], [800, 3000]]")  # fmt: skip
    study = parse_search(tomllib.loads(text))
    assert [study.widths("straightway", k) for k in (0, 1, None)] == [[800], [800, 3000],
                                                                       [800, 3000]]  # fmt: skip
    assert study.spec(study.default, "straightway", rung=0).axes["world.width"] == [800.0]
    assert study.spec(study.default, "straightway", rung=1).runs == 6
    assert study.spec(study.default, "straightway").runs == 8
    shipped = parse_search(study_variant(read_toml(config_path("search-halving")), False, "f"))
    assert shipped.screened(0) == ["straightway"]  # the crossroad's costly runs come later
    assert shipped.screened(1) == shipped.screened() == ["straightway", "crossroad"]
    assert shipped.levels == 3 and shipped.rungs == [4, 8] and shipped.runs == 16

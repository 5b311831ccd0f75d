"""Scenes studies: cases and the ORCA baseline with more robots, with intervals."""

from __future__ import annotations

import csv

import pytest

from bodyexp import SettingsError
from bodyexp.experiments.scenes import load_scenes, parse_scenes, wilson
from bodyexp.experiments.spec import config_path
from bodyexp.interfaces.cli import main

TINY = """
[study]
kind = "scenes"
name = "tiny-beyond"
cases = ["A", "C", "ORCA"]
runs = 2
trials = 300

[[scenes]]
label = "straightway, 3 robots"
world = "straightway"
width = 1500
robots = 3

[[scenes]]
label = "doorway"
world = "doorway"
"""


def test_wilson_interval():
    lo, hi = wilson(16, 16)
    assert hi == 1.0 and lo == pytest.approx(0.8063, abs=1e-4)
    lo, hi = wilson(0, 16)
    assert lo == 0.0 and hi == pytest.approx(0.1937, abs=1e-4)
    lo, hi = wilson(8, 16)
    assert lo < 0.5 < hi and hi - 0.5 == pytest.approx(0.5 - lo)


def test_the_shipped_scenes_study():
    study = load_scenes(config_path("beyond"))
    labels = [s.label for s in study.scenes]
    assert {"4-robot crossroad", "doorway", "6-robot circle swap"} <= set(labels)
    robots = sorted(p.build_world().robots for s in study.scenes for p in s.spec.points()[:1]
                    if p.world.name == "straightway")  # fmt: skip
    assert robots == [2, 3, 4] and study.runs == 16
    assert study.cases == ["A", "B", "C", "D", "ORCA"]  # case D beside the paper's


@pytest.mark.parametrize("text, words", [
    (TINY.replace('world = "doorway"', 'world = "nowhere"'), "nowhere"),
    (TINY.replace('label = "doorway"', 'label = "straightway, 3 robots"'), "used twice"),
    (TINY.replace("robots = 3", "robots = 99"), "world.robots"),
    (TINY.replace("[[scenes]]\nlabel = \"doorway\"", "[[scenes]]\ncolour = 1\nlabel = \"d\""),
     "colour"),
    (TINY.split("[[scenes]]")[0], "no [[scenes]]"),
    (TINY.replace('cases = ["A", "C", "ORCA"]', 'cases = ["Z"]'), "case.name"),
])  # fmt: skip
def test_a_bad_scenes_file_is_refused_naming_the_problem(tmp_path, text, words):
    import tomllib

    with pytest.raises(SettingsError) as e:
        parse_scenes(tomllib.loads(text))
    assert words in str(e.value)


@pytest.mark.slow
def test_a_scenes_study_runs_and_writes_rates_with_intervals(tmp_path, capsys):
    pytest.importorskip("pyrvo")
    f = tmp_path / "b.toml"
    f.write_text(TINY)
    db, out = tmp_path / "b.db", tmp_path / "out"
    args = ["study", str(f), "--db", str(db), "--out", str(out), "--workers", "1",
            "--no-progress"]  # fmt: skip
    assert main(args) == 0
    assert "tiny-beyond: 12 of 12 runs stored" in capsys.readouterr().err
    with open(out / "tiny-beyond.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [(r["scene"], r["case"]) for r in rows][:3] == [
        ("straightway, 3 robots", "A"), ("straightway, 3 robots", "C"),
        ("straightway, 3 robots", "ORCA")]  # fmt: skip
    orca = [r for r in rows if r["case"] == "ORCA"]
    assert all(r["trials"] == "" for r in orca)  # ORCA does not learn
    for r in rows:
        assert float(r["rate_low"]) <= float(r["rate"]) <= float(r["rate_high"])
        assert r["robots"] == ("3" if r["scene"].startswith("straightway") else "2")
    assert (out / "tiny-beyond.png").exists()
    assert main(args) == 0  # resumes: nothing to run
    assert "(0 run now, 12 already there" in capsys.readouterr().err


def test_a_scenes_file_sets_settings_for_every_run():
    import tomllib

    study = parse_scenes(tomllib.loads(TINY + '\n[settings]\n"learning.gamma" = 0.5\n'))
    assert {p.learning.gamma for s in study.scenes for p in s.spec.points()} == {0.5}
    with pytest.raises(SettingsError, match=r"learning\.bogus"):
        parse_scenes(tomllib.loads(TINY + '\n[settings]\n"learning.bogus" = 1\n'))


def test_a_scene_has_settings_of_its_own_over_the_files():
    study = parse_scenes({"study": {"trials": 500, "cases": ["A", "C"]},
                          "settings": {"run.evaluation_trials": 10},
                          "scenes": [{"label": "short", "world": "straightway"},
                                     {"label": "long", "world": "straightway",
                                      "settings": {"run.trials": 900,
                                                   "learning.temperature": 0.1}}]})  # fmt: skip
    short, long = ([s for s in sc.spec.points()] for sc in study.scenes)
    assert {s.run.trials for s in short} == {500} and {s.run.trials for s in long} == {900}
    assert {s.learning.temperature for s in long} == {0.1}
    assert {s.run.evaluation_trials for s in short + long} == {10}
    with pytest.raises(SettingsError, match=r"scenes\[0\]\.settings must be a table"):
        parse_scenes({"scenes": [{"label": "x", "world": "straightway", "settings": 3}]})


@pytest.mark.parametrize(("name", "observation"), [("deep", "table-2"), ("deep-rich", "rich")])
def test_the_shipped_deep_study_uses_the_deep_learner_in_the_issue_scenes(name, observation):
    pytest.importorskip("torch")
    study = load_scenes(config_path(name))
    points = [p for s in study.scenes for p in s.spec.points()]
    assert {p.learning.learner for p in points} == {"dqn"}
    assert {p.deep.observation for p in points} == {observation}
    assert {p.run.evaluation_trials for p in points} == {100}  # the greedy policy's success
    assert study.cases == ["A", "B", "C", "D"] and study.runs >= 5
    worlds = {(p.world.name, p.world.width, p.build_world().robots) for p in points}
    assert {("straightway", 800.0, 2), ("straightway", 1500.0, 2), ("crossroad", 600.0, 2),
            ("crossroad", 1200.0, 2), ("straightway", 1200.0, 3),
            ("straightway", 1200.0, 4)} <= worlds  # fmt: skip
    assert {"crossroad-4", "doorway", "circle-6"} <= {w for w, _, _ in worlds}


def test_the_straight_line_bound_is_the_last_robot_s_straight_drive_at_full_speed():
    from bodyexp.experiments.sweeps.baseline import straight_line_bound
    from bodyexp.model.config import from_dict

    # the straightway's robots start 2000 mm apart and arrive within 150 mm: 1850 mm at
    # 40 mm per step is 46.25 steps, so the 47th step is the first within the tolerance
    assert straight_line_bound(from_dict({})) == 47
    slow = from_dict({"robot": {"speed_max": 20.0, "initial_speed": 20.0}})
    assert straight_line_bound(slow) == 93  # 1850 / 20 = 92.5
    near = from_dict({"sensing": {"goal_tolerance": 250.0}, "robot": {"dt": 2.0}})
    assert straight_line_bound(near) == 22  # 1750 mm at 80 mm per step

"""Hostile inputs, class by class: each refused with exit 2 and one line (no traceback, no
hang), or shown correctly; the documented limits finish in seconds."""

from __future__ import annotations

import os
import shutil
import time

import pytest

from bodyexp.interfaces.cli import main

SWEEP = """
[sweep]
name = "h"
world = "straightway"
widths = [1500]
cases = ["C"]
runs = 1
trials = 5
"""


def _call(argv, capsys):
    code = main([str(a) for a in argv])
    cap = capsys.readouterr()
    return code, cap.out, cap.err


def _refused(argv, capsys, words):
    code, _out, err = _call(argv, capsys)
    assert code == 2, (argv[:3], err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err[:400]
    assert words in err, err[:400]
    return err


# --- files no system takes -----------------------------------------------------------------
BIG = "9" * 5000


@pytest.mark.parametrize(("kind", "text", "argv"), [
    ("scenario", f"[scenario]\nname = \"x\"\nsize = [{BIG}, 3000]\n", ["run", "--scenario"]),
    ("config", f"[robot]\ndiameter = {BIG}\n", ["run", "--config"]),
    ("sweep", f"[sweep]\nname = \"x\"\nruns = {BIG}\n", ["sweep"]),
    ("study", f"[study]\nkind = \"learners\"\nruns = {BIG}\n", ["study"]),
])  # fmt: skip
def test_a_toml_integer_past_pythons_digit_limit_is_refused(tmp_path, capsys, kind, text, argv):
    f = tmp_path / f"{kind}.toml"
    f.write_text(text)
    _refused([*argv, f], capsys, "an integer of more than 4300 digits")


LONG = "a" * 5000


@pytest.mark.parametrize("argv", [
    ["run", "--scenario", f"{LONG}.toml"],
    ["run", "--set", f"world.name={LONG}"],
    ["sweep", f"{LONG}.toml", "--dry-run"],
    ["study", f"{LONG}.toml"],
    ["reproduce", LONG],
    ["runs", f"{LONG}.db"],
    ["export", "x.db", "--out", LONG],
])  # fmt: skip
def test_a_file_name_longer_than_a_system_takes_is_refused(capsys, argv):
    _refused(argv, capsys, "characters)")


@pytest.mark.parametrize("command", ["plot", "animate"])
def test_a_run_id_past_64_bits_is_refused(tmp_path, capsys, command):
    db = tmp_path / "x.db"
    out = ["--out", tmp_path / "a.gif"] if command == "animate" else []
    _refused([command, "--db", db, "--run", 2**64, *out], capsys, f"--run {2**64}")


# --- limits counted before anything is expanded --------------------------------------------
@pytest.mark.parametrize(("change", "words"), [
    ('widths = { start = 800, stop = 10799, step = 1 }\ncases = ["A", "B", "C"]', None),
    ("cases = [" + ", ".join(['"A"'] * 10000) + "]", "sweep.cases lists 'A' twice"),
    ("robots = [" + ", ".join(["3"] * 20000) + "]", "sweep.robots is a list of 20000"),
    ("cases = [" + ", ".join(['"A"'] * 20000) + "]", "sweep.cases is a list of 20000"),
])  # fmt: skip
def test_the_documented_limits_finish_in_seconds(tmp_path, capsys, change, words):
    f = tmp_path / "s.toml"
    f.write_text(SWEEP.replace('widths = [1500]\ncases = ["C"]', change))
    t0 = time.perf_counter()
    code, out, err = _call(["sweep", f, "--dry-run"], capsys)
    seconds = time.perf_counter() - t0
    if words is None:  # 10,000 widths, the limit, of three cases: listed
        assert code == 0 and len(out.splitlines()) == 30000
    else:
        assert code == 2 and words in err and len(err.strip().splitlines()) == 1
    assert seconds < 30, seconds  # seconds on 2 busy cores (about 5 s idle)


def test_twenty_thousand_scenes_are_refused_before_any_is_made(tmp_path, capsys):
    scenes = "".join(f'[[scenes]]\nlabel = "s{k}"\nworld = "straightway"\n' for k in range(20000))
    f = tmp_path / "s.toml"
    f.write_text('[study]\nkind = "scenes"\nruns = 1\n' + scenes)
    t0 = time.perf_counter()
    _refused(["study", f], capsys, "20000 [[scenes]]; at most 1000")
    assert time.perf_counter() - t0 < 20


def test_a_scene_label_of_a_hundred_thousand_characters_is_refused(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text(f'[study]\nkind = "scenes"\nruns = 1\n[[scenes]]\nlabel = "{"x" * 100_000}"\n'
                 'world = "straightway"\n')  # fmt: skip
    _refused(["study", f], capsys, "scenes[0].label")


# --- values checked, conflicts refused naming both ------------------------------------------
SCENARIO = """
[scenario]
name = "lanes"
size = [3000, 3000]
boundary = true
[[robots]]
start = [500, 750]
goal = [2500, 750]
[[robots]]
start = [500, 2250]
goal = [2500, 2250]
"""


@pytest.mark.parametrize(("change", "words"), [
    (("boundary = true", 'boundary = "no"'), "scenario.boundary = 'no'"),
    (('name = "lanes"', "name = 5"), "scenario.name = 5"),
])  # fmt: skip
def test_a_scenario_value_of_the_wrong_type_is_refused(tmp_path, capsys, change, words):
    f = tmp_path / "m.toml"
    f.write_text(SCENARIO.replace(*change))
    _refused(["run", "--scenario", f, "--trials", "3"], capsys, words)


def test_a_robot_count_that_is_not_whole_is_refused(tmp_path, capsys):
    f = tmp_path / "m.toml"
    f.write_text('[scenario]\nname = "c"\nsize = [3000, 3000]\n[each_robot]\ncount = 2.5\n'
                 'start = ["500 + 100 * k", 500]\ngoal = ["2500 - 100 * k", 2500]\n')  # fmt: skip
    _refused(["run", "--scenario", f, "--trials", "3"], capsys, "each_robot.count = 2.5")


@pytest.mark.parametrize(("extra", "words"), [
    ('\n[sweep.axes]\n"world.width" = [900]\n', "sweep.widths and sweep.axes.'world.width'"),
    ('\n[settings]\n"run.trials" = 9\n', "sweep.trials and [settings] 'run.trials'"),
    ('\n[settings]\n"case.name" = "A"\n', "[settings] 'case.name' and sweep.cases"),
    ('\n[overrides."case.name=A"]\n"learning.alpha" = 0.1\n', "'A' is not a value of sweep.cases"),
    ('\n[overrides."case.name=C"]\n"world.width" = 900\n', "sets world.width, which sweep.widths"),
    ('\n[quick]\nwidthz = [800]\n', "unknown key quick.widthz"),
])  # fmt: skip
def test_two_ways_of_giving_one_value_are_refused_naming_both(tmp_path, capsys, extra, words):
    f = tmp_path / "s.toml"
    f.write_text(SWEEP + extra)
    _refused(["sweep", f, "--dry-run"], capsys, words)


def test_runs_limit_below_zero_is_refused(sweep_db, capsys):
    db = sweep_db(SWEEP)
    capsys.readouterr()
    _refused(["runs", db, "--limit", "-1"], capsys, "--limit -1")


# --- the writer refuses what a reader would refuse ------------------------------------------
@pytest.mark.parametrize(("change", "words"), [
    (("runs = 1", "runs = 100001"), "sweep.runs = 100001"),
    (('name = "h"', f'name = "{"n" * 5000}"'), "sweep.name = "),
])  # fmt: skip
def test_a_sweep_a_database_could_not_hold_is_refused_before_it_runs(tmp_path, capsys, change,
                                                                      words):  # fmt: skip
    f = tmp_path / "s.toml"
    f.write_text(SWEEP.replace(*change))
    db = tmp_path / "x.db"
    _refused(["sweep", f, "--db", db], capsys, words)
    assert not db.exists()


# --- control characters are shown as escapes ------------------------------------------------
ESC = "\x1b[2J\x1b[31mred\x07"


def test_control_characters_from_files_and_databases_are_escaped(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    f = tmp_path / "s.toml"
    f.write_text(SWEEP.replace('name = "h"', 'name = "h\\u001b[2J\\u001b[31mred\\u0007"'))
    db = tmp_path / "x.db"
    code, out, err = _call(["sweep", f, "--db", db, "--no-progress"], capsys)
    assert code == 0 and "\x1b" not in out + err and "\\x1b[2J" in err
    for argv in (["runs", db], ["plot", "--db", db, "--run", "1", "--out", tmp_path / "p"],
                 ["animate", "--db", db, "--run", "1", "--out", tmp_path / "a.gif",
                  "--no-progress"]):  # fmt: skip
        code, out, err = _call(argv, capsys)
        assert code == 0 and "\x1b" not in out + err and "\x07" not in out + err, argv[0]
    m = tmp_path / "m.toml"
    m.write_text(SCENARIO.replace('name = "lanes"', 'name = "l\\u001b[2Jx"'))
    code, out, err = _call(["scenario", "show", m, "--out", tmp_path / "m.png"], capsys)
    assert code == 0 and "\x1b" not in out + err and "\\x1b" in out + err


# --- symbolic links at output paths --------------------------------------------------------
@pytest.fixture
def links(tmp_path):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    link = tmp_path / "link"
    os.symlink(elsewhere, link)
    return elsewhere, link


def _outputs(db, tmp_path, out):
    return [
        ["export", db, "--format", "csv", "--out", out],
        ["plot", "--db", db, "--run", "1", "--out", out],
        ["run", "--trials", "3", "--out", out],
        ["report", db, "--out", out, "--no-animations"],
    ]


def test_a_link_at_an_output_path_is_refused_and_nothing_is_written(sweep_db, links, tmp_path,
                                                                     capsys):  # fmt: skip
    pytest.importorskip("markdown_it")
    elsewhere, link = links
    db = tmp_path / "x.db"
    shutil.copy(sweep_db(SWEEP), db)
    for argv in _outputs(db, tmp_path, link):
        _refused(argv, capsys, "is a symbolic link")
    for argv in (["animate", "--db", db, "--run", "1", "--out", link],
                 ["scenario", "show", "straightway", "--out", link]):  # fmt: skip
        os.remove(link)
        os.symlink(elsewhere / "x.gif" if argv[0] == "animate" else elsewhere / "x.png", link)
        _refused(argv, capsys, "is a symbolic link")
    assert list(elsewhere.iterdir()) == []


def test_a_linked_folder_on_the_way_is_followed_and_said(sweep_db, links, tmp_path, capsys):
    elsewhere, link = links
    db = tmp_path / "x.db"
    shutil.copy(sweep_db(SWEEP), db)
    code, _out, err = _call(["export", db, "--format", "csv", "--out", link / "e"], capsys)
    assert code == 0 and "goes through the link" in err and str(elsewhere / "e") in err
    assert (elsewhere / "e" / "runs.csv").exists()

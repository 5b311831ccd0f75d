"""The readings study: its design resolves main effects and two-way interactions, its file
is checked before anything runs, and it runs (and resumes) as a user runs it."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from bodyexp import SettingsError
from bodyexp.experiments.readings import effects, load_readings, parse_readings
from bodyexp.experiments.spec import config_path
from bodyexp.experiments.sweeps.design import design_points, resolution
from bodyexp.interfaces.cli import main

#: The fewest points of a regular two-level design of resolution V or more.
SMALLEST = {5: 16, 6: 32, 7: 64, 8: 64, 9: 128, 10: 128, 11: 128}


@pytest.mark.parametrize("k", sorted(SMALLEST))
def test_the_fraction_resolves_main_effects_and_two_way_interactions(k):
    d = design_points(k, "fractional")
    assert d.shape == (SMALLEST[k], k)
    assert resolution(d)  # every main effect and two-way interaction column orthogonal
    assert len({tuple(r) for r in d}) == len(d) and not d[0].any()  # row 0: the defaults


def test_a_smaller_fraction_would_not_resolve_them():
    d = design_points(8, "fractional")
    half = d[(d[:, 0] ^ d[:, 1] ^ d[:, 2]) == 0]  # a further halving: 32 points
    assert not resolution(half)
    assert resolution(design_points(4, "full")) and len(design_points(6, "full")) == 64


def test_the_shipped_study_is_a_resolution_v_fraction_with_the_defaults_in_it():
    study = load_readings(config_path("readings"))
    sim = study.simulated
    assert len(sim) == 8 and len(study.readings) == 64 * 2  # x 2 Fig. 8 measures
    assert study.readings[0].label(study.factors) == "today's defaults"
    levels = np.array([[r.levels[study.factors.index(f)] for f in sim] for r in study.readings])
    assert resolution(np.unique(levels, axis=0))
    assert (study.seed, study.runs, study.heldout_seed, study.heldout_runs) == (0, 8, 16, 16)


def test_effects_recover_a_known_main_effect_and_interaction():
    study = parse_readings(_study())
    rows = []
    for r in study.readings:
        a, b, _ = r.levels
        rows.append({"reading": r.number, "holds": 2.0 * a + (1.0 if a == b else 0.0)})
    e = effects(study, rows)
    assert e["answer"] == pytest.approx(2.0) and e["starts"] == pytest.approx(0.0)
    assert e["answer x starts"] == pytest.approx(1.0) and e["fig8"] == pytest.approx(0.0)


def test_the_held_out_readings_are_the_best_of_the_screening_and_the_defaults():
    from bodyexp.experiments.readings import chosen

    study = parse_readings(_study(**{"study/best": 2}))
    rows = [{"reading": r.number, "holds": 0, "partly": 0} for r in study.readings]
    rows[5]["holds"], rows[3]["holds"], rows[6]["holds"], rows[6]["partly"] = 3, 2, 3, 1
    assert [r.number for r in chosen(study, rows)] == [6, 5, 0]
    rows[0]["holds"] = 4
    assert [r.number for r in chosen(study, rows)] == [0, 6]


def _study(**changes):
    data = {
        "study": {"name": "tiny", "cases": ["A", "B", "C"], "runs": 1, "heldout_runs": 1,
                  "heldout_seed": 5, "best": 1,
                  "worlds": {"straightway": {"widths": [800, 2400], "trials": 200,
                                             "paper": "sim1"}}},
        "readings": {
            "answer": {"setting": "case.request_answer", "values": ["each-decision", "once"],
                       "cases": ["A"]},
            "starts": {"setting": "sensing.near_distance", "values": [1000.0, 600.0]},
            "fig8": {"setting": "run.steps_measure", "values": ["streak-mean", "all-steps"]},
        },
    }  # fmt: skip
    for path, value in changes.items():
        *keys, last = path.split("/")
        d = data
        for k in keys:
            d = d[k]
        if value is None:
            del d[last]
        else:
            d[last] = value
    return data


@pytest.mark.parametrize(
    "change, words",
    [
        ({"readings/answer/setting": "case.request_anwser"}, "case.request_anwser"),
        ({"readings/answer/values": ["each-decision", "sometimes"]}, "sometimes"),
        ({"readings/answer/values": ["once"]}, "two different values"),
        ({"readings/answer/values": ["once", "once"]}, "two different values"),
        ({"readings/answer/level": 1}, "readings.answer.level"),
        ({"readings/answer/worlds": ["crossroad"]}, "crossroad"),
        ({"readings/starts/values": [1000.0, -1.0]}, "sensing.near_distance"),
        ({"study/design": "half"}, "study.design"),
        ({"study/heldout_seed": 0}, "study.heldout_seed"),
        ({"study/worlds/straightway/paper": None}, "paper"),
        ({"study/worlds/straightway/paper": "sim9"}, "sim9"),
        ({"readings": {}}, "[readings] is empty"),
        ({"study/colour": 1}, "study.colour"),
    ],
)
def test_a_bad_study_file_is_refused_naming_the_problem(change, words):
    with pytest.raises(SettingsError) as e:
        parse_readings(_study(**change))
    assert words in str(e.value)


TINY = """
[study]
kind = "readings"
name = "tiny"
runs = 1
heldout_runs = 1
heldout_seed = 5
best = 0

[study.worlds.straightway]
widths = [800, 2400]
trials = 200
paper = "sim1"

[readings.answer]
setting = "case.request_answer"
values = ["each-decision", "once"]
cases = ["A"]

[readings.starts]
setting = "sensing.near_distance"
values = [1000.0, 600.0]

[readings.fig8]
setting = "run.steps_measure"
values = ["streak-mean", "all-steps"]
"""


def test_a_bad_study_file_on_the_cli_exits_2_and_writes_nothing(tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text('[study]\nkind = "readings"\nname = "x"\n'
                 '[study.worlds.straightway]\nwidths = [800]\n'
                 'paper = "sim1"\n[readings.a]\nsetting = "case.request_answer"\n'
                 'values = ["each-decision", "always"]\n')  # fmt: skip
    db = tmp_path / "x.db"
    assert main(["study", str(f), "--db", str(db), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "case.request_answer" in err and "always" in err and "Traceback" not in err
    assert not db.exists() and not (tmp_path / "o").exists()


@pytest.mark.slow
def test_a_tiny_readings_study_runs_resumes_and_writes_its_tables(tmp_path, capsys):
    f = tmp_path / "tiny.toml"
    paper = tmp_path / "paper.toml"  # the held-out sweep: a small one of the test's own
    paper.write_text('[sweep]\nname = "p"\nwidths = [800, 900, 2400]\ntrials = 200\n')
    f.write_text(TINY.replace('paper = "sim1"', f'paper = "{paper}"'))
    db, out = tmp_path / "r.db", tmp_path / "out"
    args = ["study", str(f), "--db", str(db), "--out", str(out), "--workers", "1",
            "--no-progress"]  # fmt: skip
    assert main(args) == 0
    first = capsys.readouterr()
    # A: 4 design rows, B and C 2 each (the answer means nothing to them), x 2 widths
    assert "tiny screening: 16 of 16 runs stored" in first.err
    assert "tiny held out: 9 of 9 runs stored" in first.err  # the defaults: 3 widths x 3
    with open(out / "screening.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 8 and {r["claim2"] for r in rows} <= {"holds", "partly", "does not hold"}
    held = json.loads((out / "readings.json").read_text())["heldout"]
    assert 0 in [r["reading"] for r in held]  # today's defaults are always held out
    assert "held out: " in first.err and (out / "effects.png").exists()
    assert main(args) == 0  # a second time: everything is there already
    assert "(0 run now, 16 already there" in capsys.readouterr().err

"""What a new user meets first: messages that name what they mean, outputs under results/,
sweeps that keep their quick variant apart, files named by their kind."""

from __future__ import annotations

import json

import pytest

from bodyexp.interfaces.cli import build_parser, main

SWEEP = """
[sweep]
name = "first"
world = "straightway"
widths = [1500, 2400]
cases = ["A", "C"]
runs = 2
trials = 20

[quick]
widths = [2400]
"""


def test_run_json_names_the_request_counts_by_what_they_count(capsys):
    assert main(["run", "--trials", "40", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    keys = list(s)
    assert "requests_accepted" not in s and "requests_refused" not in s
    assert keys.index("requests_sent") < keys.index("decisions_obeying_a_request") < keys.index(
        "decisions_refusing_a_request")  # fmt: skip


def test_the_commands_write_under_results_by_default():
    p = build_parser()
    for argv in (["report", "x.db"], ["export", "x.db"], ["plot", "--db", "x.db", "--run", "1"]):
        args, _ = p.parse_known_args(argv)
        assert str(args.out).startswith("results/"), argv


def test_an_animation_without_out_goes_under_results_named_by_its_run_and_trial(
        tmp_path, monkeypatch, capsys):  # fmt: skip
    pytest.importorskip("matplotlib")
    monkeypatch.chdir(tmp_path)
    f = tmp_path / "s.toml"
    f.write_text(SWEEP)
    assert main(["sweep", str(f), "--db", "r.db", "--workers", "1", "--no-progress"]) == 0
    assert main(["animate", "--db", "r.db", "--run", "1", "--trial", "3", "--every", "5",
                 "--no-progress"]) == 0  # fmt: skip
    made = list((tmp_path / "results" / "animations").iterdir())
    assert [p.name for p in made] == ["run1-trial3.gif"]
    assert "results/animations/run1-trial3.gif" in capsys.readouterr().out


def test_a_quick_variant_without_a_name_is_stored_apart_and_the_full_one_keeps_its_own(
        tmp_path, capsys):  # fmt: skip
    f = tmp_path / "s.toml"
    f.write_text(SWEEP)
    db = tmp_path / "x.db"
    assert main(["sweep", str(f), "--quick", "--db", str(db), "--no-progress"]) == 0
    assert main(["sweep", str(f), "--db", str(db), "--no-progress"]) == 0
    capsys.readouterr()
    assert main(["runs", str(db), "--json"]) == 0
    sweeps = {s["sweep"]: s for s in json.loads(capsys.readouterr().out)["sweeps"]}
    assert set(sweeps) == {"first", "first-quick"}
    assert sweeps["first"]["stored"] == sweeps["first"]["total"] == 8
    assert sweeps["first-quick"]["total"] == 4


def test_dry_run_lists_the_values_that_tell_the_runs_apart(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text(SWEEP)
    assert main(["sweep", str(f), "--dry-run"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 8
    assert lines[0].startswith("seed 0: world.name=straightway world.width=1500 case.name=A")


@pytest.mark.parametrize(("argv", "words"), [
    (["sweep", "nofile.toml"], "sweep file 'nofile.toml' is not found"),
    (["study", "sim1"], "sim1 is a sweep file, not a study: run it with `bodyexp sweep sim1`"),
    (["sweep", "beyond"], "beyond is a study file, not a sweep"),
])  # fmt: skip
def test_a_file_is_named_by_its_kind(capsys, argv, words):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert words in err
    if argv[0] == "sweep" and "nofile" in argv[1]:
        assert "learners" not in err  # the studies are not listed as sweeps


def test_the_report_says_why_a_claim_holds():
    from bodyexp.experiments.analysis.claims import claim_c_fails_800
    from bodyexp.experiments.analysis.points import Point

    c = claim_c_fails_800([Point("C", "C", 800.0, 4, 2, 900.0, 60.0, None, None, False)])
    assert c.verdict == "holds" and "not drawn (2/4 conv., fewer than 75%)" in c.evidence


def test_points_md_says_what_its_parentheses_mean(tmp_path):
    from bodyexp.experiments.analysis.points import Point, write_tables

    _, md = write_tables([Point("A", "A", 800.0, 4, 1, 900.0, 60.0, None, None, False)],
                         tmp_path)  # fmt: skip
    text = md.read_text()
    assert "| (900.0) |" in text and "In parentheses: the mean over the runs that converged" in text


def test_a_trial_outcome_has_its_name():
    import bodyexp

    r = bodyexp.run(bodyexp.Settings().replace(**{"run.trials": 5}), 0)
    names = r.records.outcome_names()
    assert set(names) <= set(bodyexp.OUTCOMES)
    assert [bodyexp.OUTCOMES[c] for c in r.records["outcome"]] == list(names)

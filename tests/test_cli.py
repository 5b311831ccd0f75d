import json

import numpy as np
import pytest

from bodyexp.interfaces.cli import main


def test_help_explains_every_command(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for cmd in ("run", "settings", "bench", "runs"):
        assert cmd in out
    assert main(["run", "--help"]) == 0
    out = capsys.readouterr().out
    for opt in ("--world", "--width", "--case", "--seed", "--trials", "--json", "--out", "--set"):
        assert opt in out
    for cmd, words in (("sweep", "[sweep]"), ("study", "[vary]"), ("reproduce", "--runs"),
                       ("animate", "first-converged"), ("plot", "--width"),
                       ("report", "--notes"), ("export", "parquet"),
                       ("runs", "--converged")):  # fmt: skip
        assert main([cmd, "--help"]) == 0
        assert words in capsys.readouterr().out, cmd


def test_run_json_summary(capsys):
    code = main(["run", "--width", "1200", "--case", "A", "--seed", "2", "--trials", "300",
                 "--set", "learning.distance_unit=1", "--json", "--no-progress"])  # fmt: skip
    assert code == 0
    s = json.loads(capsys.readouterr().out)
    for key in ("converged", "trials_to_convergence", "steps_at_convergence", "trials_run",
                "env_steps", "outcomes", "seconds", "settings_hash"):  # fmt: skip
        assert key in s
    assert s["converged"] is True and s["trials_to_convergence"] == 190


def test_run_readable_summary_and_out(capsys, tmp_path):
    out = tmp_path / "r"
    code = main(["run", "--world", "crossroad", "--width", "1000", "--case", "C", "--trials",
                 "50", "--out", str(out), "--no-progress"])  # fmt: skip
    assert code == 0
    text = capsys.readouterr().out
    assert "crossroad width 1000 mm, case C" in text and "trials run 50" in text
    q = np.load(out / "qtables.npz", allow_pickle=False)["q"]
    assert q.shape == (2, 720, 5)


def test_config_file_and_set(capsys, tmp_path):
    f = tmp_path / "s.toml"
    f.write_text("[learning]\nalpha = 0.1\n[run]\ntrials = 20\n")
    assert main(["settings", "--config", str(f), "--set", "learning.gamma=0.5", "--json"]) == 0
    s = json.loads(capsys.readouterr().out)["settings"]
    assert s["learning"]["alpha"] == 0.1 and s["learning"]["gamma"] == 0.5
    assert s["run"]["trials"] == 20


def test_settings_lists_documentation(capsys):
    assert main(["settings", "--width", "900"]) == 0
    out = capsys.readouterr().out
    assert "world.width = 900.0" in out and "(default 1500.0)" in out
    assert "learning.alpha = 0.04" in out and "(P)" in out


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["run", "--set", "learning.temperature=0"], "learning.temperature"),
        (["run", "--set", "learning.alfa=1"], "unknown setting"),
        (["run", "--width", "100"], "world.width"),
        (["run", "--seed", "-3"], "seed"),
        (["run", "--set", "oops"], "SECTION.KEY=VALUE"),
        (["settings", "--config", "/nonexistent.toml"], "does not exist"),
        (
            ["run", "--set", "world.width=800", "--width", "1500"],
            "--set world.width=800 and --width 1500 both set world.width",
        ),
        (["run", "--case", "A", "--set", "case.name=C"], "--case A both set case.name"),
        (["settings", "--set", "run.trials=9", "--trials", "9"], "both set run.trials"),
    ],
)
def test_bad_settings_exit_2_with_the_key_named(capsys, argv, words):
    assert main(argv) == 2
    assert words in capsys.readouterr().err


def test_bad_choice_exits_2_with_one_line(capsys):
    assert main(["run", "--case", "Z"]) == 2
    err = capsys.readouterr().err
    assert "--case" in err and "'Z'" in err and len(err.strip().splitlines()) == 1


def test_out_must_not_be_a_file(capsys, tmp_path):
    f = tmp_path / "file"
    f.write_text("keep me")
    assert main(["run", "--trials", "5", "--out", str(f)]) == 2
    assert f.read_text() == "keep me"


def test_bench_json(capsys):
    code = main(["bench", "--trials", "300", "--python-trials", "5", "--json"])
    assert code == 0
    b = json.loads(capsys.readouterr().out)
    for key in ("steps_per_s", "decisions_per_s", "python_steps_per_s", "speedup"):
        assert b[key] > 0
    assert b["speedup"] == pytest.approx(b["steps_per_s"] / b["python_steps_per_s"], rel=0.01)
    assert b["python_identical"] is True
    assert b["trials"] == 300  # --trials sets the compiled run's length

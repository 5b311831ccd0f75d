"""The ORCA baseline: driven in bodyexp's worlds, judged by bodyexp's own tests, stored and
read back like a case; a missing extra is named before any work."""

from __future__ import annotations

import importlib.util
import math
import sys

import numpy as np
import pytest

from bodyexp import Settings, run
from bodyexp.experiments.storage.store import Store
from bodyexp.interfaces.cli import main
from bodyexp.model.world.geometry import wall_distance

pytest.importorskip("pyrvo")


def _orca(**changes) -> Settings:
    return Settings().replace(**{"case.name": "ORCA", **changes})


@pytest.mark.parametrize("where", [
    {"world.name": "straightway", "world.width": 800},
    {"world.name": "crossroad", "world.width": 600},
    {"world.name": "crossroad-4", "world.width": 1200},
    {"world.name": "doorway"},
    {"world.name": "corridor-3", "world.width": 1200},
    {"world.name": "t-junction", "world.width": 1000},
])  # fmt: skip
def test_orca_robots_never_overlap_where_it_succeeds(where):
    s = _orca(**where)
    w = s.build_world()
    result = run(s, 3, trajectory_of=1)
    assert result.records["outcome"][0] == 0, "ORCA reaches every goal here"
    t = result.trajectory
    n = w.robots
    xy = np.stack([np.column_stack([t[f"x_{i}"], t[f"y_{i}"]]) for i in range(n)], axis=1)
    assert len(xy) == result.records["steps"][0] + 1
    for row in xy:
        for a in range(n):
            assert wall_distance(row[a, 0], row[a, 1], w.segments) >= s.robot.diameter / 2
            for b in range(a + 1, n):
                assert math.dist(row[a], row[b]) >= s.robot.diameter
    speeds = np.stack([t[f"speed_{i}"] for i in range(n)])
    assert speeds.max() <= s.robot.speed_max + 1e-9  # the learners' speed limit


def test_orca_is_a_function_of_settings_and_seed():
    s = _orca(**{"world.name": "crossroad-4", "world.width": 1200})
    a, b, c = run(s, 1), run(s, 1), run(s, 2)
    assert a.records["steps"][0] == b.records["steps"][0]
    assert a.summary()["settings_hash"] == b.summary()["settings_hash"]
    # the perturbation comes from the seed: another seed, another trial (or the same length)
    assert c.records["outcome"][0] in (0, 1, 2, 3)


def test_a_collision_is_bodyexps_own_test(monkeypatch):
    # without the margin and with a long horizon ORCA may graze; whatever it does, a
    # trial it calls fine must pass bodyexp's test, and an ended trial names the reason
    s = _orca(**{"world.name": "straightway", "world.width": 620, "orca.margin": 0.0})
    r = run(s, 0, trajectory_of=1)
    outcome = int(r.records["outcome"][0])
    t = r.trajectory
    gap = np.hypot(t["x_0"] - t["x_1"], t["y_0"] - t["y_1"])
    if outcome == 1:  # robot_collision: the last row is the first below a diameter
        assert gap[-1] < s.robot.diameter and (gap[:-1] >= s.robot.diameter).all()
    else:
        assert (gap >= s.robot.diameter).all()


@pytest.mark.slow
def test_a_baseline_run_stored_and_read_back_equals_the_one_computed(tmp_path, capsys):
    db = tmp_path / "o.db"
    args = ["baseline", "orca", "--scenario", "doorway", "--runs", "2", "--db", str(db),
            "--workers", "1", "--no-progress"]  # fmt: skip
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "| doorway | 1500 | 2 | " in out and "straight-line bound" in out
    with Store(db, readonly=True) as st:
        runs = st.runs()
        assert len(runs) == 2 and {r["case_name"] for r in runs} == {"ORCA"}
        assert "orca-doorway-2runs" in st.sweeps()
        for r in runs:
            again = run(_orca(**{"world.name": "doorway"}), r["seed"])
            stored = st.records(r["id"])
            for col, values in again.records.columns.items():
                assert (stored[col] == values).all(), col
            assert r["converged"] == again.converged
            assert r["steps_at_convergence"] == again.steps_at_convergence
    assert main(["runs", str(db), "--json"]) == 0
    assert '"ORCA"' in capsys.readouterr().out
    assert main(["run", "--case", "ORCA", "--width", "800", "--no-progress"]) == 0
    assert "ORCA (one trial, no learning): every robot at its goal in" in capsys.readouterr().out


@pytest.mark.slow
def test_fig8_draws_orca_and_the_bound_when_the_baseline_is_stored(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    db = tmp_path / "p.db"
    sweep = tmp_path / "sim1.toml"
    sweep.write_text('[sweep]\nname = "sim1"\nworld = "straightway"\nwidths = [1500, 3000]\n'
                     'cases = ["A", "B", "C"]\nruns = 1\ntrials = 30000\n')  # fmt: skip
    assert main(["sweep", str(sweep), "--db", str(db), "--workers", "1", "--no-progress"]) == 0
    assert main(["baseline", "orca", "sim1", "--width", "1500", "--width", "3000", "--runs",
                 "1", "--db", str(db), "--workers", "1", "--no-progress"]) == 0  # fmt: skip
    out = tmp_path / "rep"
    assert main(["report", str(db), "--out", str(out), "--sim2", "none", "--no-animations"]) == 0
    svg = (out / "sim1" / "fig8.svg").read_text()
    assert "ORCA (1 runs; sweep orca-sim1-1runs)" in svg and "straight-line bound" in svg
    assert "x ORCA" in (out / "reproduction.md").read_text()
    capsys.readouterr()


def test_a_missing_extra_is_named_before_any_work(tmp_path, monkeypatch, capsys):
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "pyrvo" else real(name, *a))  # fmt: skip
    db = tmp_path / "none.db"
    assert main(["baseline", "orca", "sim1", "--db", str(db)]) == 2
    err = capsys.readouterr().err
    assert "pip install 'bodyexp[orca]'" in err and not db.exists()
    assert main(["run", "--case", "ORCA", "--no-progress"]) == 2
    assert "bodyexp[orca]" in capsys.readouterr().err
    monkeypatch.setitem(sys.modules, "pyrvo", None)  # the Python API: an ImportError naming it
    with pytest.raises(ImportError, match=r"bodyexp\[orca\]"):
        run(_orca(), 0)


def test_the_env_takes_only_the_learning_cases():
    pytest.importorskip("pettingzoo")
    from bodyexp import SettingsError
    from bodyexp.interfaces.env import parallel_env

    with pytest.raises(SettingsError, match="learning cases A, B, C"):
        parallel_env(_orca())

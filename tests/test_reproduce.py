import csv
import json
import re

import pytest

from bodyexp.interfaces.cli import main

TINY = """
[sweep]
name = "tiny"
world = "straightway"
widths = [1200, 3000]
cases = ["A", "C"]
runs = 4
trials = 300
"""


@pytest.mark.slow
def test_reproduce_writes_figures_and_tables(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    f = tmp_path / "tiny.toml"
    f.write_text(TINY)
    out = tmp_path / "out"
    db = tmp_path / "r.db"
    assert main(["reproduce", str(f), "--db", str(db), "--out", str(out), "--no-progress"]) == 0
    for name in ("fig7.png", "fig7.svg", "fig8.png", "fig8.svg", "points.csv", "points.md"):
        assert (out / name).stat().st_size > 0, name
    assert (out / "fig7.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = list(csv.DictReader((out / "points.csv").read_text().splitlines()))
    assert len(rows) == 4 and {r["case"] for r in rows} == {"A", "C"}
    for r in rows:
        drawn = int(r["converged"]) >= 3
        assert int(r["drawn"]) == drawn
        assert (r["trials_to_convergence"] != "") == (int(r["converged"]) > 0)
    assert "| series | width (mm)" in capsys.readouterr().out


@pytest.mark.slow
def test_reproduce_with_16_runs_adds_intervals(tmp_path):
    pytest.importorskip("matplotlib")
    f = tmp_path / "tiny.toml"
    f.write_text(TINY.replace("cases = [\"A\", \"C\"]", "cases = [\"A\"]").replace(
        "widths = [1200, 3000]", "widths = [3000]"))  # fmt: skip
    out = tmp_path / "out"
    assert main(["reproduce", str(f), "--runs", "16", "--db", str(tmp_path / "r.db"),
                 "--out", str(out), "--no-progress"]) == 0  # fmt: skip
    row = next(csv.DictReader((out / "points.csv").read_text().splitlines()))
    assert row["runs"] == "16"
    if int(row["converged"]) >= 2:
        lo, hi = float(row["trials_ci_low"]), float(row["trials_ci_high"])
        assert lo <= float(row["trials_to_convergence"]) <= hi


def test_unknown_experiment_is_refused(capsys):
    assert main(["reproduce", "sim9"]) == 2
    err = capsys.readouterr().err
    assert all(
        re.search(rf"[ (]{name}[,)]", err) for name in ("sim1", "sim1-d", "sim2", "three-robots")
    ), err


@pytest.mark.slow
def test_export_parquet_and_csv(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    f = tmp_path / "tiny.toml"
    f.write_text(TINY.replace("runs = 4", "runs = 1"))
    db = tmp_path / "r.db"
    assert main(["sweep", str(f), "--db", str(db), "--no-progress"]) == 0
    assert main(["export", str(db), "--format", "parquet", "--out", str(tmp_path / "p")]) == 0
    runs = pq.read_table(tmp_path / "p" / "runs.parquet").to_pylist()
    trials = pq.read_table(tmp_path / "p" / "trials.parquet")
    assert len(runs) == 4
    assert trials.num_rows == sum(r["trials_run"] for r in runs)
    assert set(trials.column("outcome").to_pylist()) <= {
        "goal", "robot_collision", "wall_collision", "timeout"}  # fmt: skip
    assert json.loads(runs[0]["settings"])["world"]["name"] == "straightway"
    assert main(["export", str(db), "--format", "csv", "--out", str(tmp_path / "c")]) == 0
    lines = (tmp_path / "c" / "trials.csv").read_text().splitlines()
    assert len(lines) == trials.num_rows + 1
    assert main(["export", str(tmp_path / "missing.db")]) == 2

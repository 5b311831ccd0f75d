"""Confirmation tables read back and drawn: every cell checked as in a file from anyone,
each hypothesis a row of the forest plot on the axis of its kind of effect."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from bodyexp import SettingsError
from bodyexp.interfaces.cli import main
from bodyexp.studies.confirmations import read_table, row_of

DOCS = Path(__file__).parent.parent / "docs"
TABLES = sorted(DOCS.glob("*/*-confirmation.csv"))
HEADER = "hypothesis,effect,low,high,confirmed,seeds,detail_rate_against,detail_explores\n"


def test_each_shipped_table_reads_back_row_for_row():
    assert TABLES
    for path in TABLES:
        with path.open(encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
        heading, read = read_table(path)
        assert rows[0]["seeds"] in heading
        assert [r["confirmed"] == "True" for r in rows] == [r["confirmed"] for r in read]
        assert [float(r["effect"]) for r in rows] == [r["effect"] for r in read]
        kinds = {"difference" if r.get("detail_rate_against") else "probability" for r in rows}
        assert {r["kind"] for r in read} == kinds


def test_a_row_names_the_temperature_before_its_learner():
    r = row_of("A > C: straightway 1200, 3 robots (q-table)", 0.1, 0.0, 0.2, True, 0.3,
               "learning.temperature = 0.2")  # fmt: skip
    assert r["label"] == "A > C: straightway 1200, 3 robots, T = 0.2 (q-table)"
    assert r["kind"] == "difference"
    named = "A > C: crossroad 600, T = 0.1 (q-table)"
    assert row_of(named, 0.1, 0.0, 0.2, True, 0.3, "learning.temperature = 0.1")["label"] == named
    assert row_of("c-fastest-wide under defaults", 0.9, 0.8, 1.0, True)["kind"] == "probability"


@pytest.mark.parametrize(("body", "words"), [
    ("", "holds no hypothesis"),
    ("x,0.5,0.6,0.7,True,1-2,,\n", "not within its interval"),
    ("x,nan,0.6,0.7,True,1-2,,\n", "column effect"),
    ("x,abc,0.6,0.7,True,1-2,,\n", "'abc' is not a number"),
    ("x,0.5,0.4,7,True,1-2,,\n", "column high: 7.0 is not in [-1, 1]"),
    ("x,0.5,0.4,0.6,yes,1-2,,\n", "'yes' is not True or False"),
])  # fmt: skip
def test_a_bad_table_is_refused_naming_the_line_and_column(tmp_path, body, words):
    f = tmp_path / "t-confirmation.csv"
    f.write_text(HEADER + body)
    with pytest.raises(SettingsError, match=r"t-confirmation\.csv") as e:
        read_table(f)
    assert words in str(e.value)


def test_a_file_without_the_columns_or_not_a_file_is_refused(tmp_path):
    (tmp_path / "a.csv").write_text("a,b\n1,2\n")
    with pytest.raises(SettingsError, match="lacks the columns hypothesis, effect"):
        read_table(tmp_path / "a.csv")
    with pytest.raises(SettingsError, match="is a folder"):
        read_table(tmp_path)


def test_bodyexp_forest_writes_both_files_and_refuses_a_bad_table_writing_nothing(
        tmp_path, capsys):  # fmt: skip
    pytest.importorskip("matplotlib")
    out = tmp_path / "fig"
    assert main(["forest", *map(str, TABLES), "--out", str(out), "--name", "answer"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["answer.png", "answer.svg"]
    bad = tmp_path / "bad.csv"
    bad.write_text(HEADER + "x,0.5,0.6,0.7,True,1-2,,\n")
    other = tmp_path / "other"
    assert main(["forest", str(TABLES[0]), str(bad), "--out", str(other)]) == 2
    assert "bad.csv', line 2" in capsys.readouterr().err
    assert not other.exists() or not any(other.iterdir())

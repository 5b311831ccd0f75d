"""Files written safely: names from data never leave the folder, outputs never follow a
link, a folder never holds a partial file; CSV safe for spreadsheets."""

import csv
import os

import pytest

from bodyexp.interfaces.cli import main
from bodyexp.model.errors import SettingsError
from bodyexp.model.files import csv_cell, json_text, safe_name, write_csv, write_text


@pytest.mark.parametrize("name", ["../../etc/passwd", "a/b\\c", "x\ny", "..", ".", "", "/abs",
                                  "\x00\x1b[31m", "é" * 200, "sim1 quick"])  # fmt: skip
def test_a_safe_name_is_one_plain_file_name(name):
    s = safe_name(name)
    assert s and len(s) <= 80 and not s.startswith(".") and ".." not in s
    assert all(c.isascii() and (c.isalnum() or c in "._-") for c in s)


def test_an_output_that_is_a_symbolic_link_is_refused_and_its_target_untouched(tmp_path):
    target = tmp_path / "precious.txt"
    target.write_text("keep me")
    link = tmp_path / "out.csv"
    link.symlink_to(target)
    with pytest.raises(SettingsError, match="symbolic link"):
        write_csv(link, ["a"], [[1]])
    assert target.read_text() == "keep me" and link.is_symlink()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv", "precious.txt"]


def test_a_predictable_temporary_name_cannot_redirect_a_write(tmp_path):
    target = tmp_path / "precious.txt"
    target.write_text("keep me")
    # the names an older writer used beside its output
    for name in (".points.csv.tmp", ".points.tmp.csv", ".points.csv"):
        (tmp_path / name).symlink_to(target)
    write_csv(tmp_path / "points.csv", ["a"], [[1]])
    assert target.read_text() == "keep me"
    assert (tmp_path / "points.csv").read_text().splitlines() == ["a", "1"]


def test_a_failed_write_leaves_nothing(tmp_path):
    def boom(rows):
        yield [1]
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        write_csv(tmp_path / "t.csv", ["a"], boom(None))
    assert list(tmp_path.iterdir()) == []


def test_csv_cells_that_a_spreadsheet_would_run_are_neutralised(tmp_path):
    for cell in ('=HYPERLINK("http://x")', "+1+1", "-2+3", "@SUM(A1)", "\tx", "\rx"):
        assert csv_cell(cell) == "'" + cell
    assert csv_cell(-2.5) == -2.5 and csv_cell("plain") == "plain"
    path = write_csv(tmp_path / "t.csv", ["=x"], [["=1+1", -3, "ok"]])
    with path.open() as f:
        assert list(csv.reader(f)) == [["'=x"], ["'=1+1", "-3", "ok"]]


def test_json_text_is_strict_json():
    import json

    text = json_text({"a": float("nan"), "b": [float("inf"), 1.0], "c": "x"})
    assert json.loads(text, parse_constant=lambda c: pytest.fail(c)) == {
        "a": None, "b": [None, 1.0], "c": "x"}  # fmt: skip


@pytest.mark.slow
def test_a_sweep_name_with_a_path_in_it_writes_only_inside_the_folder(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    work = tmp_path / "work"
    work.mkdir()
    f = work / "s.toml"
    f.write_text('[sweep]\nname = "../../escaped\\nnew"\nworld = "straightway"\nwidths = [1200]'
                 '\ncases = ["C"]\nruns = 1\ntrials = 50\n')  # fmt: skip
    before = set(tmp_path.rglob("*"))
    cwd = os.getcwd()
    os.chdir(work)
    try:
        assert main(["reproduce", "s.toml", "--db", "r.db", "--no-progress"]) == 0
    finally:
        os.chdir(cwd)
    made = set(tmp_path.rglob("*")) - before
    assert made and all(work in p.parents for p in made), sorted(map(str, made))
    assert not any("\n" in p.name for p in made)
    assert (work / "results" / "escaped_new" / "fig7.png").exists()


def test_write_text_replaces_whole(tmp_path):
    p = write_text(tmp_path / "a.md", "one")
    write_text(p, "two")
    assert p.read_text() == "two" and [x.name for x in tmp_path.iterdir()] == ["a.md"]


def test_a_sweep_grid_is_counted_before_it_is_expanded(tmp_path, capsys):
    import time

    f = tmp_path / "huge.toml"
    f.write_text('[sweep]\nname = "huge"\nworld = "straightway"\nwidths = { start = 800, '
                 'stop = 3000, step = 0.2 }\ncases = ["A", "B", "C"]\nruns = 4\n')  # fmt: skip
    t0 = time.perf_counter()
    assert main(["sweep", str(f), "--dry-run"]) == 2
    assert "at most 10000 widths" in capsys.readouterr().err
    f.write_text('[sweep]\nname = "huge"\nworld = "straightway"\nwidths = { start = 800, '
                 'stop = 3000, step = 1 }\ncases = ["A", "B", "C"]\nruns = 1000\n'
                 '[sweep.axes]\n"learning.q_init" = [0.0, 1.0, 2.0]\n')  # fmt: skip
    assert main(["sweep", str(f), "--dry-run"]) == 2
    assert "runs; at most 1000000 are allowed" in capsys.readouterr().err
    # lists are counted as ranges are, and not echoed back
    many = ", ".join(str(800 + k) for k in range(20_000))
    f.write_text(f'[sweep]\nname = "huge"\nwidths = [{many}]\nruns = 1\n')
    assert main(["sweep", str(f), "--dry-run"]) == 2
    err = capsys.readouterr().err
    assert "a list of 20000 widths; at most 10000" in err and len(err) < 300
    f.write_text('[sweep]\nname = "huge"\nwidths = [800]\nruns = 1\n[sweep.axes]\n'
                 f'"learning.q_init" = [{many}]\n')  # fmt: skip
    assert main(["sweep", str(f), "--dry-run"]) == 2
    err = capsys.readouterr().err
    assert "sweep.axes.learning.q_init is a list of 20000 values" in err and len(err) < 300
    assert time.perf_counter() - t0 < 5


@pytest.mark.parametrize(("href", "ok"), [
    ("https://example.org/a", True), ("http://x.org", True), ("mailto:a@b.org", True),
    ("sim1/points.md", True), ("fig.png", True), ("javascript:alert(1)", False),
    ("JaVaScRiPt:alert(1)", False), ("data:text/html,x", False), ("file:///etc/passwd", False),
    ("/etc/passwd", False), ("../x", False), ("a/../../x", False), ("//evil.org/x", False),
    ("\\\\evil\\x", False), ("java\nscript:x", False), ("vbscript:x", False), ("http:", False),
    # percent-encoded, as a browser decodes them: "..", "/", "\\", twice encoded, too often
    ("%2e%2e/x", False), ("sub/%2E%2E/%2e%2e/x", False), ("%2e./x", False), ("%2fetc", False),
    ("a%5c..%5cx", False), ("%252e%252e/x", False), ("%25252525252e", False),
    ("a%20b.md", True), ("sim1/fig%207.png", True),
])  # fmt: skip
def test_the_report_keeps_only_safe_links(href, ok):
    from bodyexp.views.page import safe_link

    assert safe_link(href) is ok


@pytest.mark.parametrize("umask", [0o022, 0o027, 0o077])
def test_an_output_gets_the_mode_of_any_new_file(tmp_path, umask):
    """Outputs are created through a temporary file (mode 0600) and get the mode the
    umask gives a new file, as the folders and the database do."""
    old = os.umask(umask)
    try:
        text = write_text(tmp_path / "a.md", "one")
        table = write_csv(tmp_path / "t.csv", ["x"], [[1]])
        plain = tmp_path / "plain"
        plain.write_text("")
    finally:
        os.umask(old)
    want = plain.stat().st_mode & 0o777
    assert want == 0o666 & ~umask
    assert text.stat().st_mode & 0o777 == want and table.stat().st_mode & 0o777 == want


def test_a_study_s_values_are_counted_before_they_are_expanded(tmp_path, capsys):
    many = ", ".join(f"{k * 0.001:.3f}" for k in range(20_000))
    f = tmp_path / "s.toml"
    f.write_text('[study]\nkind = "sensitivity"\nname = "s"\nruns = 1\n'
                 '[study.worlds.straightway]\nwidths = [800]\ntrials = 5\n'
                 f'[vary]\n"learning.q_init" = [{many}]\n')  # fmt: skip
    assert main(["study", str(f), "--db", str(tmp_path / "s.db")]) == 2
    err = capsys.readouterr().err
    assert "[vary] makes more than 10000 sweeps" in err and len(err) < 300
    assert not (tmp_path / "s.db").exists()

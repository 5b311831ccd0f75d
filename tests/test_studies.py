"""Studies as modules: a file declares its kind, the registry looks it up (never by the
file's other keys), the command line is one thin layer over it, and a study runs from
Python with a LocalRunner. The learners study on a tiny scene."""

import sys
import types

import pytest

from bodyexp.experiments.spec import config_path
from bodyexp.interfaces.cli import main
from bodyexp.model.errors import SettingsError
from bodyexp.model.tomlfile import read_toml
from bodyexp.studies import KINDS, LocalRunner, Options, Outcome, Study, registry, run_study

SHIPPED = ["sensitivity", "readings", "search", "beyond", "beyond-100k", "deep", "deep-rich",
           "learners"]  # fmt: skip


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_study_declares_a_registered_kind(name):
    path = config_path(name)
    found, _data, study_name = registry.load(path)
    assert found.kind in KINDS and read_toml(path, "x")["study"]["kind"] == found.kind
    assert found.format and study_name


def test_a_file_without_a_kind_or_with_another_is_refused_naming_the_kinds(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('[study]\nname = "x"\n[[scenes]]\nlabel = "a"\nworld = "straightway"\n')
    with pytest.raises(SettingsError, match=r"declares no kind.*sensitivity, readings"):
        registry.load(f)
    f.write_text('[study]\nkind = "beyond"\nname = "x"\n')
    with pytest.raises(SettingsError, match=r"study\.kind = 'beyond' is not allowed: one of"):
        registry.load(f)


def test_the_kind_is_the_declared_one_not_read_from_the_keys(tmp_path):
    """A scenes file that declares another kind is read by that kind's parser, which
    refuses its [[scenes]]: nothing guesses the kind from them."""
    f = tmp_path / "s.toml"
    f.write_text('[study]\nkind = "readings"\nname = "x"\n[[scenes]]\nlabel = "a"\n'
                 'world = "straightway"\n')  # fmt: skip
    found, data, _ = registry.load(f)
    assert found.kind == "readings"
    with pytest.raises(SettingsError, match=r"unknown section \[scenes\]|scenes"):
        found.run(data, str(f), tmp_path / "out", None, Options())


def test_an_option_a_study_does_not_take_is_refused_on_the_command_line(tmp_path, capsys):
    db = tmp_path / "x.db"
    assert main(["study", "beyond", "--runs", "3", "--db", str(db)]) == 2
    err = capsys.readouterr().err
    assert "--runs: not an option of a scenes study" in err and not db.exists()


def test_a_new_kind_is_one_module_and_one_line(tmp_path, monkeypatch, capsys):
    """A kind registered by one line runs from ``bodyexp study`` with no other change."""
    seen = {}

    def run(data, source, out, runner, options):
        out.mkdir(parents=True, exist_ok=True)
        table = out / "echo.md"
        table.write_text(f"echo of {data['study']['name']}\n")
        seen["runner"] = runner
        return Outcome(0, [table], table)

    module = types.ModuleType("bodyexp.studies.echo")
    module.STUDY = Study(kind="echo", title="prints its name", run=run)
    monkeypatch.setitem(sys.modules, "bodyexp.studies.echo", module)
    monkeypatch.setitem(registry.REGISTERED, "echo", "echo")
    f = tmp_path / "e.toml"
    f.write_text('[study]\nkind = "echo"\nname = "hello"\n')
    assert main(["study", str(f), "--out", str(tmp_path / "o"), "--db",
                 str(tmp_path / "x.db")]) == 0  # fmt: skip
    assert "echo of hello" in capsys.readouterr().out
    assert str(seen["runner"].db) == str(tmp_path / "x.db")


TINY = """
[study]
kind = "learners"
name = "tiny-learners"
cases = ["A", "C"]
learners = ["q-table", "ppo"]
runs = 2
trials = 300
baseline = false
solved = 0.9

[settings]
"run.evaluation_trials" = 10

[[scenes]]
label = "wide straightway"
world = "straightway"
width = 2400
"""


@pytest.mark.slow
def test_the_learners_study_runs_from_python_and_writes_its_tables_and_curves(tmp_path):
    pytest.importorskip("torch")
    pytest.importorskip("matplotlib")
    f = tmp_path / "l.toml"
    f.write_text(TINY)
    said = []
    runner = LocalRunner(tmp_path / "r.db", workers=1, say=said.append)
    out = run_study(f, runner, out=tmp_path / "out")
    assert out.code == 0 and out.summary.name == "tiny-learners.md"
    names = {p.name for p in out.files}
    assert {"tiny-learners.csv", "tiny-learners-vs-c.md", "tiny-learners-curves-frames.png",
            "tiny-learners-curves-time.svg"} <= names  # fmt: skip
    text = out.summary.read_text()
    for learner, explores in (("q-table", "learning.temperature = 0.2"),
                              ("ppo", "ppo.entropy = 0.01")):  # fmt: skip
        for case in ("A", "C"):
            assert f"| wide straightway | 2 | {learner} ({explores}) | {case} | 2 |" in text
    assert said == ["tiny-learners: 8 of 8 runs stored (8 run now)"]
    # run again: every run is stored, nothing is computed again
    said.clear()
    again = run_study(f, runner, out=tmp_path / "out")
    assert again.code == 0 and said == ["tiny-learners: 8 of 8 runs stored (0 run now)"]


def test_every_shipped_study_has_a_quick_variant():
    from bodyexp.experiments.spec import config_path
    from bodyexp.studies import registry

    files = registry.shipped()
    assert {"learners", "verdict", "beyond-100k", "three-robots-study"} <= set(files)
    for name in files:
        found, _, variant = registry.load(config_path(name), quick=True)
        assert variant.endswith("-quick"), (name, variant)  # stored apart from the full one
        assert found.kind == files[name]


def test_a_learning_curve_runs_to_the_longest_run_holding_each_stopped_run_s_last_share():
    """A run that stopped early (the paper's convergence test) is neither dropped nor cuts
    the curve: its last window (partial where it ended inside one) is held to the longest
    run's end, and it spends no more frames."""
    import numpy as np

    from bodyexp.studies.learners import WINDOW, _carried, _windows

    n = 2 * WINDOW + 50
    goal = np.zeros(n, bool)
    goal[WINDOW : WINDOW + 20] = True
    goal[-10:] = True
    frames = np.full(n, 3.0)
    share, f, t = _windows(goal, frames, seconds=9.0)
    np.testing.assert_allclose(share, [0.0, 20 / WINDOW, 10 / 50])
    np.testing.assert_allclose(f, [3.0 * WINDOW, 6.0 * WINDOW, 3.0 * n])
    np.testing.assert_allclose(t, f / (3.0 * n) * 9.0)
    short, fs, _ = _windows(np.ones(30, bool), np.full(30, 2.0), seconds=1.0)
    np.testing.assert_allclose(short, [1.0])
    np.testing.assert_allclose(fs, [60.0])
    mean = _carried([share, short]).mean(0)
    np.testing.assert_allclose(mean, [(0.0 + 1.0) / 2, (20 / WINDOW + 1.0) / 2, (0.2 + 1.0) / 2])
    np.testing.assert_allclose(_carried([f, fs]).mean(0), (f + 60.0) / 2)


def test_the_learning_curve_figures_tell_every_case_apart_and_label_seconds(monkeypatch, tmp_path):
    """Five cases get five line styles, the legend lists what any panel draws (not only
    the first panel's), and the wall-time axis carries its unit (80 ms, not "80m")."""
    pytest.importorskip("matplotlib")
    from types import SimpleNamespace

    import numpy as np

    from bodyexp.studies import learners as ls
    from bodyexp.views import figures

    seen = {}

    def capture(fig, out, stem):
        fig.canvas.draw()
        seen[stem] = fig
        return []

    monkeypatch.setattr(figures, "save_figure", capture)
    curve = {"share": np.array([0.0, 0.5]), "frames": np.array([1e3, 2e3]),
             "seconds": np.array([0.04, 0.08])}  # fmt: skip
    lines = {("one", "q-table", c): curve for c in "ABCDE"}
    lines[("two", "dqn", "A")] = curve  # a learner only the second panel has
    study = SimpleNamespace(name="t", learners=["q-table", "dqn"], cases=list("ABCDE"))
    import matplotlib.pyplot as plt

    monkeypatch.setattr(plt, "close", lambda fig: None)
    ls.plot_curves(lines, study, tmp_path)
    frames, time = seen["t-curves-frames"], seen["t-curves-time"]
    styles = {ln.get_label(): (ln.get_linestyle(), ln.get_marker())
              for ln in frames.axes[0].get_lines()}  # fmt: skip
    assert len(set(styles.values())) == 5, styles
    legend = next(ax.get_legend() for ax in frames.axes if ax.get_legend() is not None)
    assert "dqn, case A" in [t.get_text() for t in legend.get_texts()]
    ticks = [t.get_text() for t in time.axes[0].get_xticklabels() if t.get_text()]
    assert ticks and all(t.endswith("s") for t in ticks), ticks

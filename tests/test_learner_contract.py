"""What every registered learner does, checked by the same tests (parametrized from the
registry, so that a new learner is tested without editing a test): the contract of
``bodyexp.testing`` (it learns, a seed gives the same numbers twice on the CPU, its records
agree with themselves), and its runs are sweep runs (stored, exported with their learner,
figured)."""

import csv
import re

import pytest

from bodyexp import Settings
from bodyexp.model.errors import SettingsError
from bodyexp.model.learners import NAMES, learner
from bodyexp.testing import check_learner


def _available(name):
    try:
        learner(name)
    except SettingsError as e:  # its extra is not installed
        pytest.skip(str(e))


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_every_learner_keeps_the_contract_users_run_on_theirs(name):
    """bodyexp.testing.check_learner: it learns two lanes that never meet, a seed gives the
    same numbers twice, its records agree with themselves, it reads its own section."""
    _available(name)
    found = check_learner(name)
    assert found["lanes"]["goals"] >= 18


@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_every_learner_s_runs_are_sweep_runs(name, tmp_path, capsys):
    _available(name)
    pytest.importorskip("matplotlib")
    from bodyexp.interfaces.cli import main

    sweep = tmp_path / "tiny.toml"
    sweep.write_text(f"""
[sweep]
name = "tiny-{name}"
world = "straightway"
widths = [2400]
cases = ["A", "C"]
runs = 2
trials = 100

[settings]
"learning.learner" = "{name}"
""")
    db = tmp_path / "r.db"
    assert main(["sweep", str(sweep), "--db", str(db), "--workers", "1", "--no-progress"]) == 0
    assert main(["export", str(db), "--out", str(tmp_path / "x"), "--format", "csv"]) == 0
    rows = list(csv.DictReader((tmp_path / "x" / "runs.csv").read_text().splitlines()))
    assert len(rows) == 4 and {r["learner"] for r in rows} == {name}
    assert main(["plot", "--db", str(db), "--run", "1", "--out", str(tmp_path / "p")]) == 0
    assert any((tmp_path / "p").rglob("*.png"))
    capsys.readouterr()


@pytest.mark.parametrize("name", [*NAMES, "orca"])
def test_every_learner_is_what_its_declaration_says(name):
    """The implementation a learner's declaration names is that declaration's (read
    without importing a learner), and the package declares its extra."""
    import tomllib
    from pathlib import Path

    from bodyexp.model.registered import DECLARED

    declared = DECLARED[name]
    assert learner(name).declared is declared
    if declared.extra:
        meta = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
        assert declared.extra in meta["project"]["optional-dependencies"], declared.extra


def test_the_settings_are_the_models_sections_and_each_learners_own():
    """A learner's section is its declaration's: the settings gather every declared
    section, and ``config.py`` names none of them (a new learner's section is its
    declaration only)."""
    import dataclasses
    from pathlib import Path

    from bodyexp.model import config
    from bodyexp.model.registered import DECLARED

    own = {d.section: d.settings for d in DECLARED.values() if d.section}
    assert {"orca", "deep", "ppo", "vdn"} <= set(own)
    sections = {f.name: f.default_factory for f in dataclasses.fields(config.Settings)}
    core = ["world", "robot", "sensing", "learning", "adjustment", "case", "channel", "run"]
    assert list(sections) == [*core, *own]
    assert all(sections[k] is cls for k, cls in own.items())
    text = (Path(config.__file__)).read_text()
    for section, cls in own.items():
        assert cls.__name__ not in text and f'"{section}"' not in text, section


@pytest.mark.parametrize("name", [n for n in [*NAMES, "orca"] if n != "q-table"])
def test_a_learners_own_setting_is_checked_and_keys_a_run_once_changed(name):
    """Each setting of a learner's own section: refused out of its range or choices
    (naming them); out of the key of another learner's run, and refused there once
    changed (that run does not read it); in the key of the learner's own runs, which
    change with it."""
    import dataclasses

    from bodyexp.model.registered import DECLARED

    d = DECLARED[name]
    other_learner = Settings()
    base = (Settings().replace(**{"case.name": d.baseline}) if d.baseline
            else Settings().replace(**{"learning.learner": name}))  # fmt: skip
    for f in dataclasses.fields(d.settings):
        key, m = f"{d.section}.{f.name}", f.metadata
        if not m or (m["choices"] is None and m["lo"] is None):
            continue
        if m["choices"] is not None:
            bad, other = "no-such-value", next(c for c in m["choices"] if c != f.default)
        else:
            bad = m["hi"] * 2 + 1
            if isinstance(f.default, int):
                other = f.default + 1 if f.default < m["hi"] else f.default - 1
            else:
                other = f.default / 2 if f.default else m["hi"] / 2
        with pytest.raises(SettingsError, match=re.escape(key)):
            base.replace(**{key: bad})
        changed = base.replace(**{key: other})
        if m.get("given") is not None:  # read only given another setting's value
            given, value = m["given"]
            changed = changed.replace(**{given: value})
            base = base.replace(**{given: value})
        assert d.section not in other_learner.hashed()
        assert base.hashed()[d.section][f.name] == f.default
        assert changed.hashed()[d.section][f.name] == other
        assert changed.hash != base.hash
        elsewhere = other_learner.replace(**{key: other})
        assert elsewhere.hash == other_learner.hash and elsewhere.unread() == [key]
        with pytest.raises(SettingsError, match=re.escape(f"{key} = {other!r} is not read")):
            elsewhere.check_read()

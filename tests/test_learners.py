"""Learners behind one interface: the registry, the setting, and run's dispatch."""

import pytest

import bodyexp
from bodyexp import Settings
from bodyexp.model.config import SettingsError
from bodyexp.model.learners import NAMES, Learner, learner, learner_of, registry
from bodyexp.model.registered import Declared

#: The key of the default settings: a change would make every stored run of them a run
#: of other settings (computed again, stored twice).
DEFAULTS_KEY = "a1e25308ca0179a1"


def test_the_registered_learners_and_the_baseline():
    assert NAMES == ("q-table", "dqn", "ppo", "vdn")
    assert learner("q-table").declared.tables and not learner("orca").declared.tables
    assert learner_of("A", "q-table").name == "q-table"
    assert learner_of("ORCA", "q-table").name == "orca"  # the baseline is its case's
    # the default learner is today's: the key of the defaults is unchanged
    assert Settings().hash == DEFAULTS_KEY


def test_an_unknown_learner_is_refused_naming_the_allowed_ones():
    with pytest.raises(
        SettingsError,
        match=r"learning\.learner = 'sarsa' is not allowed: one of q-table, dqn, ppo",
    ):
        Settings().replace(**{"learning.learner": "sarsa"}).validate()


def test_run_plays_a_setting_with_its_learner(monkeypatch):
    calls = []

    def play(model, seed, rng, trajectory_of, progress):
        calls.append((model.settings.case.name, seed, trajectory_of, len(rng)))
        return "the learner's result"

    declared = Declared("q-table", "tabular", "a learner of the test", tables=False)
    fake = Learner("q-table", run=play, declared=declared)
    monkeypatch.setattr(registry, "learner", lambda name: fake)
    s = Settings().replace(**{"case.name": "B", "run.trials": 50})
    assert bodyexp.run(s, 7, trajectory_of=3) == "the learner's result"
    assert calls == [("B", 7, 3, 6)]


def test_a_learner_whose_extra_is_missing_names_its_install_command(monkeypatch):
    import importlib

    real = importlib.import_module

    def without_torch(name, *args):
        if name.endswith(".dqn"):
            raise ImportError("No module named 'torch'")
        return real(name, *args)

    monkeypatch.setattr(registry.importlib, "import_module", without_torch)
    s = Settings().replace(**{"learning.learner": "dqn", "run.trials": 10})
    with pytest.raises(SettingsError, match=r"pip install 'bodyexp\[deep\]'"):
        bodyexp.run(s, 0)


def test_a_learners_section_keys_its_runs_and_no_other_learners():
    """A dqn run reads its section (``deep.*``): its key holds every one of them, at its
    default too; a tabular run reads none of them, nor a dqn run ``learning.temperature``
    (it explores at ``deep.temperature``)."""
    dqn = Settings().replace(**{"learning.learner": "dqn"})
    assert dqn.hashed()["deep"]["temperature"] == 0.02 and "learning" in dqn.hashed()
    assert "temperature" not in dqn.hashed()["learning"] and "alpha" not in dqn.hashed()["learning"]
    assert "deep" not in Settings().hashed()
    assert Settings().replace(**{"deep.temperature": 0.2}).hash == Settings().hash
    assert dqn.replace(**{"deep.temperature": 0.2}).hash != dqn.hash
    assert dqn.replace(**{"learning.temperature": 0.1}).hash == dqn.hash

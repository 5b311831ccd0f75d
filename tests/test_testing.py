"""bodyexp.testing, the contracts a user runs on a new learner or scheme: every
registered scheme keeps its contract, and each check fails on a part that breaks it."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from bodyexp import Settings, run
from bodyexp.model.schemes import NAMES, scheme
from bodyexp.testing import ContractError, check_learner, check_records, check_scheme


@pytest.mark.parametrize("name", NAMES)
def test_every_registered_scheme_keeps_its_contract(name):
    found = check_scheme(name)
    assert found["trials_run"] == 300
    assert (found["requests_sent"] > 0) == scheme(name).speech


def test_the_table_learner_keeps_its_contract():
    found = check_learner("q-table")
    assert found["lanes"]["goals"] >= 18 and found["lanes"]["steps"] < 60


def _short():
    return run(Settings().replace(**{"case.name": "A", "world.width": 2400, "run.trials": 200}), 1)


@pytest.mark.parametrize(("column", "value", "words"), [
    ("outcome", 9, "outcome code is not known"),
    ("steps", 0, "steps lie outside"),
    ("steps", 10**6, "steps lie outside"),
    ("decisions_0", -1, "negative count"),
])  # fmt: skip
def test_records_that_disagree_with_themselves_break_the_contract(column, value, words):
    r = _short()
    check_records(r)
    r.records.columns[column] = r.records.columns[column].copy()
    r.records.columns[column][5] = value
    with pytest.raises(ContractError, match=words):
        check_records(r)


def test_a_convergence_that_ends_no_streak_breaks_the_contract():
    r = _short()
    r.records.columns["outcome"] = np.ones_like(r.records["outcome"])  # every trial a collision
    r = dataclasses.replace(r, trials_to_convergence=150)
    with pytest.raises(ContractError, match="does not end 100 goal trials"):
        check_records(r)


def test_a_learner_that_does_not_learn_breaks_the_contract(monkeypatch):
    import bodyexp.testing as testing

    real = testing.run
    monkeypatch.setattr(testing, "run", lambda s, seed: real(s.replace(**{"run.trials": 2}), seed))
    with pytest.raises(ContractError, match="of 20 greedy trials"):
        check_learner("q-table")


def test_a_scheme_that_does_not_say_what_it_declares_breaks_the_contract(monkeypatch):
    from types import SimpleNamespace

    import bodyexp.testing as testing

    liar = SimpleNamespace(
        n_actions=lambda symbols=0: 10, message="none", speech=False
    )  # C, claiming 10
    monkeypatch.setattr(testing, "scheme_of", lambda name: liar)
    with pytest.raises(ContractError, match="10 declared"):
        check_scheme("C")

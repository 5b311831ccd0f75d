"""The diagnosis of a learned policy's communication: the plays with messages dropped and
random, the entropy of what is said, the information between what is heard and done."""

from __future__ import annotations

import json

import numpy as np
import pytest

from bodyexp import Settings, run
from bodyexp.interfaces.cli import main
from bodyexp.model.runs.diagnose import diagnose, entropy, mutual_information

NARROW = {"world.width": 800, "run.trials": 10000, "learning.temperature": 0.1}


def test_entropy_and_information_by_hand():
    assert entropy([1, 1]) == pytest.approx(1.0)
    assert entropy([1, 1, 1, 1]) == pytest.approx(2.0)
    assert entropy([5, 0]) == 0.0
    # heard decides the action: I = H(action) = 1 bit; independent: 0
    assert mutual_information(np.array([[10, 0], [0, 10]])) == pytest.approx(1.0)
    assert mutual_information(np.array([[5, 5], [5, 5]])) == pytest.approx(0.0)
    joint = np.array([[3, 1], [1, 3]])  # p = 3/8 on the diagonal: 1 - H(0.75) bits
    h = -(0.75 * np.log2(0.75) + 0.25 * np.log2(0.25))
    assert mutual_information(joint) == pytest.approx(1 - h)


def test_the_ablations_change_nothing_for_case_c():
    d = diagnose(run(Settings().replace(**{"case.name": "C", **NARROW}), 0), trials=20)
    assert d.success == d.success_dropped == d.success_random
    assert d.information is None and d.speech_entropy is None and d.speech_share == 0.0


@pytest.mark.parametrize("case", ["A", "B", "F"])
def test_a_policy_that_learned_to_use_its_messages_fails_without_them(case):
    """In the narrow straightway at T = 0.1 the speakers' learned tables depend on what
    they hear: played with every message dropped they lose what they solved."""
    d = diagnose(run(Settings().replace(**{"case.name": case, **NARROW}), 0), trials=30)
    assert d.success >= 0.9
    assert d.success_dropped < d.success
    assert d.information is not None and d.information > 0.05
    if case in ("A", "F"):
        assert 0 < d.speech_entropy <= d.speech_entropy_max
    assert (d.obeyed is not None) == (case == "A")


def test_the_same_seed_gives_the_same_diagnosis():
    r = run(Settings().replace(**{"case.name": "F", **NARROW, "run.trials": 2000}), 3)
    assert diagnose(r, 15, seed=1) == diagnose(r, 15, seed=1)


def test_run_diagnose_prints_and_writes_json(capsys):
    assert main(["run", "--case", "A", "--width", "800", "--trials", "3000", "--diagnose", "10",
                 "--set", "learning.temperature=0.1", "--json", "--no-progress"]) == 0  # fmt: skip
    d = json.loads(capsys.readouterr().out)["diagnosis"]
    assert d["trials"] == 10 and 0 <= d["success_dropped"] <= 1
    assert main(["run", "--case", "ORCA", "--diagnose", "10", "--no-progress"]) == 2
    assert "--diagnose plays a learned table" in capsys.readouterr().err
    assert main(["run", "--diagnose", "0", "--no-progress"]) == 2

"""Communication schemes: each case a declared module; case D's answers, by hand."""

import numpy as np
import pytest

from bodyexp import Settings, run
from bodyexp.model.config import CASES, LEARNING_CASES
from bodyexp.model.loop.layout import N_MOVES, SLOWER, n_actions, n_states, state_shape
from bodyexp.model.schemes import NAMES, SCHEMES, Scheme, scheme
from conftest import settings


def test_the_registered_schemes_are_the_learning_cases_in_order():
    assert NAMES[:3] == ("A", "B", "C") and "D" in NAMES
    assert LEARNING_CASES == NAMES and CASES == (*NAMES, "ORCA")
    assert len({s.colour for s in SCHEMES}) == len(SCHEMES)  # each drawn apart


def test_what_each_scheme_declares_sizes_its_state_and_actions():
    base = n_states(Settings().replace(**{"case.name": "C"}))  # Table 2 without a message
    for name, comm, actions in (("A", 6, 10), ("B", 6, 5), ("C", 1, 5), ("D", 18, 10)):
        s = Settings().replace(**{"case.name": name})
        assert state_shape(s)[4] == comm and n_states(s) == base * comm, name
        assert n_actions(s) == actions == scheme(name).n_actions, name


@pytest.mark.parametrize(("kw", "message"), [
    ({"message": "shout", "speech": False}, "message = 'shout'"),
    ({"message": "move", "speech": True}, "speech actions go with request"),
    ({"message": "none", "speech": False, "answer": True}, "only a request"),
    ({"message": "move", "speech": False, "hearers": "addressee"}, "hearers = 'addressee'"),
    ({"message": "none", "speech": False, "hearers": "all"}, "one of nobody"),
    ({"message": "request", "speech": True, "hearers": "crowd"}, "addressee, range, all"),
])  # fmt: skip
def test_a_scheme_that_declares_an_impossible_combination_is_refused(kw, message):
    with pytest.raises(ValueError, match=message):
        Scheme(name="X", title="x", **kw)


def test_who_hears_a_message_defaults_to_what_the_paper_s_cases_do():
    assert [scheme(c).hearers for c in ("A", "B", "C", "D")] == ["addressee", "all", "nobody",
                                                                  "addressee"]  # fmt: skip
    assert Scheme(name="X", title="x", message="request", speech=True,
                  hearers="range").hearers == "range"  # fmt: skip


def _message(env, agent, obs):
    return int(obs[agent][4])


@pytest.mark.parametrize(("answer", "heard"), [(SLOWER, 1), (0, 2)])
def test_in_case_d_the_speaker_perceives_the_answer_to_its_request(answer, heard):
    pytest.importorskip("pettingzoo")
    from bodyexp.interfaces.env import parallel_env

    env = parallel_env(settings(**{"case.name": "D", "world.width": 1500}))
    obs, infos = env.reset()
    none = 5 * 3  # no message seen, no answer yet: (5, none)
    assert _message(env, "robot_0", obs) == none
    # robot 0 asks robot 1 to slow down; robot 1 keeps its motion
    obs, _, _, _, infos = env.step({"robot_0": N_MOVES + SLOWER, "robot_1": 0})
    assert infos["robot_1"]["request"] == SLOWER and infos["robot_1"]["decision"]
    assert _message(env, "robot_1", obs) == SLOWER * 3  # it sees the request
    assert _message(env, "robot_0", obs) == none  # nothing answered yet
    # robot 1 answers at its decision: obeys (the requested move) or refuses
    obs, _, _, _, infos = env.step({"robot_0": 0, "robot_1": answer})
    assert infos["robot_1"]["accepted"] is (heard == 1)
    assert _message(env, "robot_0", obs) == none + heard  # (no message, accepted or refused)
    # in case A the same exchange leaves the speaker's state as it was
    env_a = parallel_env(settings(**{"case.name": "A", "world.width": 1500}))
    obs, infos = env_a.reset()
    env_a.step({"robot_0": N_MOVES + SLOWER, "robot_1": 0})
    obs, _, _, _, infos = env_a.step({"robot_0": 0, "robot_1": answer})
    assert infos["robot_1"]["accepted"] is (heard == 1)
    assert _message(env_a, "robot_0", obs) == 5


def test_a_new_request_clears_the_answer_the_speaker_heard():
    pytest.importorskip("pettingzoo")
    from bodyexp.interfaces.env import parallel_env

    env = parallel_env(settings(**{"case.name": "D", "world.width": 1500}))
    env.reset()
    env.step({"robot_0": N_MOVES + SLOWER, "robot_1": 0})
    obs, _, _, _, infos = env.step({"robot_0": 0, "robot_1": SLOWER})
    assert _message(env, "robot_0", obs) % 3 == 1
    assert infos["robot_0"]["decision"]  # its state changed: it decides again, and asks
    obs, _, _, _, _ = env.step({"robot_0": N_MOVES + SLOWER, "robot_1": 0})
    assert _message(env, "robot_0", obs) % 3 == 0


def test_case_d_runs_like_any_case_and_differs_from_a():
    s = settings(**{"case.name": "D", "world.width": 1500, "run.trials": 400})
    d = run(s, 3)
    a = run(s.replace(**{"case.name": "A"}), 3)
    assert d.q.shape[1] == 3 * a.q.shape[1]
    assert d.records["requests_sent_0"].sum() > 0
    assert not np.array_equal(d.records["steps"], a.records["steps"])
    again = run(s, 3)
    np.testing.assert_array_equal(again.records["steps"], d.records["steps"])


def test_a_case_that_is_no_scheme_is_refused_not_read_as_c():
    from types import SimpleNamespace

    from bodyexp.model.errors import SettingsError
    from bodyexp.model.loop.layout import scheme_of

    assert scheme_of(SimpleNamespace(case=SimpleNamespace(name="ORCA"))).name == "C"
    assert scheme_of(SimpleNamespace(case=SimpleNamespace(name="D"))).name == "D"
    with pytest.raises(SettingsError, match=r"case\.name = 'E' is not allowed: one of A, B"):
        scheme_of(SimpleNamespace(case=SimpleNamespace(name="E")))

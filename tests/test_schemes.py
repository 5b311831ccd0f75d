"""Communication schemes: each case a declared module; case D's answers, by hand."""

import numpy as np
import pytest

from bodyexp import Settings, run
from bodyexp.model.config import CASES, LEARNING_CASES
from bodyexp.model.loop.spaces import n_actions, n_states, state_shape
from bodyexp.model.schemes import NAMES, SCHEMES, Scheme, scheme
from bodyexp.model.words import N_MOVES, SLOWER
from helpers import settings


def test_the_registered_schemes_are_the_learning_cases_in_order():
    assert NAMES[:3] == ("A", "B", "C") and "D" in NAMES
    assert LEARNING_CASES == NAMES and CASES == (*NAMES, "ORCA")
    assert len({s.colour for s in SCHEMES}) == len(SCHEMES)  # each drawn apart


def test_what_each_scheme_declares_sizes_its_state_and_actions():
    base = n_states(Settings().replace(**{"case.name": "C"}))  # Table 2 without a message
    for name, comm, actions in (("A", 6, 10), ("B", 6, 5), ("C", 1, 5), ("D", 18, 10)):
        s = Settings().replace(**{"case.name": name})
        assert state_shape(s)[4] == comm and n_states(s) == base * comm, name
        assert n_actions(s) == actions == scheme(name).n_actions(), name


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
    from bodyexp.model.loop.spaces import scheme_of

    assert scheme_of(SimpleNamespace(case=SimpleNamespace(name="ORCA"))).name == "C"
    assert scheme_of(SimpleNamespace(case=SimpleNamespace(name="D"))).name == "D"
    with pytest.raises(SettingsError, match=r"case\.name = 'Z' is not allowed: one of A, B"):
        scheme_of(SimpleNamespace(case=SimpleNamespace(name="Z")))


def _circle(case, hearing_range):
    """The 6-robot circle: robot 0 is 1200 mm from robots 1 and 5, 2078 mm from 2 and 4 and
    2400 mm from 3."""
    pytest.importorskip("pettingzoo")
    from bodyexp.interfaces.env import parallel_env

    env = parallel_env(
        settings(
            **{"case.name": case, "world.name": "circle-6", "case.hearing_range": hearing_range}
        ),
        render_mode="rgb_array",
    )
    env.reset(seed=0)
    return env


@pytest.mark.parametrize(("case", "hearing_range", "hearers"), [
    ("E", 1500, {1, 5}), ("E", 2500, {1, 2, 3, 4, 5}), ("E", 1000, set()),
    ("A", 1500, {1}), ("A", 1000, {1}),  # the addressee hears at any distance
])  # fmt: skip
def test_a_request_is_heard_by_the_scheme_s_hearers(case, hearing_range, hearers):
    env = _circle(case, hearing_range)
    _, _, _, _, infos = env.step({a: N_MOVES + SLOWER if a == "robot_0" else 0 for a in env.agents})
    heard = {int(a[-1]) for a in env.agents if infos[a]["request"] == SLOWER}
    assert heard == hearers
    assert all(infos[f"robot_{k}"]["sender"] == 0 for k in heard)


def test_a_request_heard_by_two_is_answered_by_each_and_the_speaker_hears_the_latest():
    from bodyexp.model.loop.layout import HEARD, HEARD_ACCEPTED, HEARD_REFUSED
    from bodyexp.views.draw import RequestView

    env = _circle("E", 1500)
    env.step({a: N_MOVES + SLOWER if a == "robot_0" else 0 for a in env.agents})
    # robot 1 obeys, robot 5 refuses; robot 5 decides after robot 1
    actions = {a: 0 for a in env.agents} | {"robot_1": SLOWER}
    _, _, _, _, infos = env.step(actions)
    assert infos["robot_1"]["accepted"] is True and infos["robot_5"]["accepted"] is False
    assert env.ri[0, HEARD] == HEARD_REFUSED  # the latest answer given
    # the answers again, the other way round: the latest is an acceptance
    env = _circle("E", 1500)
    env.step({a: N_MOVES + SLOWER if a == "robot_0" else 0 for a in env.agents})
    env.step({a: 0 for a in env.agents} | {"robot_5": SLOWER})
    assert env.ri[0, HEARD] == HEARD_ACCEPTED
    # the frame draws the request to both hearers with each one's answer
    drawn = []
    env.render()
    update = env._scene.update

    def spy(robots, requests=(), text=""):
        drawn.extend(requests)
        update(robots, requests, text)

    env._scene.update = spy
    env.render()
    assert {(r.sender, r.receiver, r.accepted) for r in drawn if r.sender == 0} == {
        (0, 1, False), (0, 5, True)}  # fmt: skip
    arrows = env._scene.request_arrows[0]
    assert sum(a.get_visible() for a in arrows) == 2
    assert "1 (refused), 5 (accepted)" in env._scene.request_texts[0].get_text()
    assert isinstance(drawn[0], RequestView)


def test_a_request_no_robot_hears_is_drawn_beside_its_speaker():
    env = _circle("E", 1000)
    env.step({a: N_MOVES + SLOWER if a == "robot_0" else 0 for a in env.agents})
    env.render()
    assert "heard by none" in env._scene.request_texts[0].get_text()
    assert not any(a.get_visible() for a in env._scene.request_arrows[0])


def test_an_animation_draws_a_request_to_every_robot_that_heard_it():
    from bodyexp.model.runs.replay import replay
    from bodyexp.views.animate import requests_at

    s = settings(**{"case.name": "E", "world.name": "circle-6", "run.trials": 30,
                    "case.hearing_range": 1500})  # fmt: skip
    rep = replay(s, 1, 5)
    traj = rep.trajectory
    several = []
    for t in range(rep.steps):
        heard = {}
        for req in requests_at(traj, t):
            heard.setdefault(req.sender, set()).add(req.receiver)
            if req.receiver >= 0:  # each hearer saw that request from its speaker
                assert any(int(traj[f"request_seen_{req.receiver}"][u]) == req.move
                           and int(traj[f"sender_{req.receiver}"][u]) == req.sender
                           for u in range(t + 1))  # fmt: skip
        several += [t for k, to in heard.items() if len(to) >= 2]
    assert several, "no request heard by two robots in this trial"


def test_the_words_of_a_request_stand_above_the_discs_on_a_ground_of_their_own():
    env = _circle("A", 1000)
    env.step({a: N_MOVES + SLOWER if a == "robot_0" else 0 for a in env.agents})
    env.render()
    scene = env._scene
    words = scene.request_texts[0]
    assert "please" in words.get_text()
    assert all(words.get_zorder() > a.get_zorder() for a in [*scene.bodies, *scene.trails,
                                                             *scene.sense])  # fmt: skip
    ground = words.get_bbox_patch()
    assert ground is not None and ground.get_facecolor()[3] >= 0.5

"""The channel under every scheme (channel.loss, channel.delay, channel.range) and case F's
learned symbols: the paper's perfect channel leaves every run as it was, a lost message is
heard by no robot, a late one is heard that many cycles later, symbols are said and seen,
and a scheme that sends nothing reads none of it."""

from __future__ import annotations

import numpy as np
import pytest

from bodyexp import Settings, SettingsError, run
from bodyexp.model.loop.kernel import apply_action
from bodyexp.model.loop.layout import LOST, SEEN, SENDER, SIG_AGE, SIGNAL
from bodyexp.model.loop.spaces import n_actions, state_shape
from bodyexp.model.words import N_MOVES
from helpers import Sim, settings

TRIALS = {"run.trials": 300, "run.stop_at_convergence": False, "world.width": 1500}


def _traj(s: Settings, seed: int = 1, trial: int = 250):
    return run(s, seed, trajectory_of=trial).trajectory  # type: ignore[attr-defined]


@pytest.mark.parametrize("case", ["A", "B", "D", "E", "F"])
def test_the_paper_s_perfect_channel_is_the_default_and_changes_nothing(case):
    s = settings(**{"case.name": case, **TRIALS})
    explicit = s.replace(**{"channel.loss": 0.0, "channel.delay": 0, "channel.range": 0.0})
    assert explicit.hash == s.hash  # the defaults are not part of any key
    a, b = run(s, 2), run(explicit, 2)
    for col in a.records.columns:
        np.testing.assert_array_equal(a.records[col], b.records[col])


@pytest.mark.parametrize("case", ["A", "B", "F"])
def test_at_loss_one_no_message_is_ever_heard(case):
    s = settings(**{"case.name": case, "channel.loss": 1.0, **TRIALS})
    tr = _traj(s)
    for i in range(2):
        assert (tr[f"request_seen_{i}"] < 0).all()  # a request seen: none
        assert (tr[f"sender_{i}"] < 0).all()  # no message seen from anyone
        spoke = tr[f"signal_{i}"] >= 0
        assert (tr[f"lost_{i}"][spoke] == 1).all()  # every message said was lost
    r = run(s, 1)
    assert r.records.total("requests_accepted") == r.records.total("requests_refused") == 0
    assert r.records.total("requests_sent") > 0 or case == "B"


def test_a_lost_message_leaves_the_hearer_s_states_those_of_silence():
    """At loss 1 a hearer's message feature is 'none' at every step of every trial: its
    states are those of silence, while on the perfect channel the same run hears."""
    for loss, heard in ((1.0, False), (0.0, True)):
        s = settings(**{"case.name": "A", "channel.loss": loss, **TRIALS})
        shape = state_shape(s)
        sim = Sim(s)
        sim.observe(0)
        sim.observe(1)
        apply_action(0, N_MOVES + 2, sim.rf, sim.ri, sim.p, sim.rng)  # robot 0 asks: faster
        assert sim.ri[0, SIGNAL] == 2 and sim.ri[0, LOST] == (1 if loss else 0)
        sim.advance()
        state = sim.observe(1)
        message = np.unravel_index(state, shape)[4]
        assert (message != shape[4] - 1) == heard  # the last value is "none"
        assert (sim.ri[1, SEEN] == 2) == heard and (sim.ri[1, SENDER] == 0) == heard


@pytest.mark.parametrize("delay", [0, 1, 2, 5])
def test_a_message_sent_is_heard_delay_cycles_later_than_at_once(delay):
    sim = Sim(settings(**{"case.name": "F", "channel.delay": delay}))
    sim.observe(0)
    sim.observe(1)
    apply_action(0, N_MOVES + 3, sim.rf, sim.ri, sim.p, sim.rng)  # robot 0 says symbol 3
    heard = []
    for t in range(1, 10):  # the loop's order: every cycle advances, then robots perceive
        sim.advance()
        sim.observe(1)
        heard.append((t, int(sim.ri[1, SEEN])))
    first = next(t for t, seen in heard if seen == 3)
    assert first == 1 + delay  # on the perfect channel: at the next cycle
    assert all(seen == -1 for t, seen in heard if t < first)


def test_a_late_message_stands_its_lifetime_from_when_it_is_heard():
    s = settings(**{"case.name": "F", "channel.delay": 3, "case.request_lifetime": 2})
    sim = Sim(s)
    sim.observe(0)
    sim.observe(1)
    apply_action(0, N_MOVES + 1, sim.rf, sim.ri, sim.p, sim.rng)
    seen = []
    for _ in range(8):
        sim.advance()
        sim.observe(1)
        seen.append(int(sim.ri[1, SEEN]))
    assert seen == [-1, -1, -1, 1, 1, -1, -1, -1]


def test_a_message_is_heard_only_within_the_channel_s_range():
    sim = Sim(settings(**{"case.name": "B", "channel.range": 500.0}))
    sim.place(0, 500, 750)
    sim.place(1, 900, 750)  # 400 mm apart
    sim.observe(0)
    apply_action(0, 1, sim.rf, sim.ri, sim.p, sim.rng)  # a move, broadcast
    sim.ri[0, SIG_AGE] = 1
    sim.observe(1)
    assert sim.ri[1, SEEN] == 1
    sim.place(1, 1600, 750)  # 1100 mm apart
    sim.observe(1)
    assert sim.ri[1, SEEN] == -1


def test_loss_is_drawn_from_the_run_s_stream_and_the_run_stays_a_function_of_its_seed():
    s = settings(**{"case.name": "A", "channel.loss": 0.3, **TRIALS})
    a, b, c = run(s, 4), run(s, 4), run(s.replace(**{"channel.loss": 0.0}), 4)
    np.testing.assert_array_equal(a.records["steps"], b.records["steps"])
    assert not np.array_equal(a.records["steps"], c.records["steps"])
    tr = _traj(s, 4)
    spoke = np.concatenate([tr[f"lost_{i}"][tr[f"signal_{i}"] >= 0] for i in range(2)])
    assert 0.1 < spoke.mean() < 0.6  # about 0.3 of the messages standing are lost ones


def test_case_f_says_symbols_that_the_hearer_sees_and_its_tables_are_sized_by_them():
    for k in (2, 5, 8):
        s = settings(**{"case.name": "F", "case.symbols": k})
        assert n_actions(s) == N_MOVES + k
        assert state_shape(s)[4] == k + 1  # a symbol, or none
    s = settings(**{"case.name": "F", "case.symbols": 3, **TRIALS})
    r = run(s, 0)
    assert r.q.shape[2] == N_MOVES + 3
    tr = _traj(s, 0)
    said = np.concatenate([tr[f"signal_{i}"] for i in range(2)])
    assert set(np.unique(said[said >= 0]).astype(int)) <= {0, 1, 2}
    assert (np.concatenate([tr[f"request_seen_{i}"] for i in range(2)]) < 0).all()  # no request
    assert any((tr[f"sender_{i}"] >= 0).any() for i in range(2))  # a symbol was seen


@pytest.mark.parametrize("bad", [1, 9])
def test_symbols_out_of_range_are_refused_naming_the_setting(bad):
    with pytest.raises(SettingsError, match=r"case\.symbols"):
        Settings().replace(**{"case.name": "F", "case.symbols": bad})


@pytest.mark.parametrize(("case", "key", "value", "words"), [
    ("C", "channel.loss", 0.5, "a scheme that sends messages"),
    ("C", "channel.delay", 2, "a scheme that sends messages"),
    ("E", "channel.range", 800.0, "no range of its own"),
    ("A", "case.symbols", 3, "symbols"),
])  # fmt: skip
def test_a_setting_of_the_channel_its_scheme_does_not_read_is_refused(case, key, value, words):
    s = Settings().replace(**{"case.name": case, key: value})
    with pytest.raises(SettingsError, match="not read") as e:
        s.check_read()
    assert words in str(e.value)


def test_the_channel_runs_in_the_env_and_the_batched_world_as_in_the_loop():
    """A lost message is lost everywhere a case runs: the env, the batched world."""
    from bodyexp.interfaces.env import parallel_env
    from bodyexp.model.loop.batch import BatchedWorld

    s = settings(**{"case.name": "F", "channel.loss": 1.0})
    env = parallel_env(s)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(60):
        if not env.agents:
            break
        _, _, _, _, infos = env.step({a: int(rng.integers(N_MOVES, N_MOVES + 4))
                                        for a in env.agents})  # fmt: skip
        assert all(info["message"] == -1 for info in infos.values())
    world = BatchedWorld(s, 3)
    for _ in range(40):
        world.step(rng.integers(N_MOVES, N_MOVES + 4, (3, world.robots)))
        assert (world.ri[:, :, SEEN] == -1).all()


def test_an_animation_draws_lost_late_and_heard_requests_as_the_trajectory_says():
    from bodyexp.views.animate import channel_of, requests_at

    s = settings(**{"case.name": "A", "channel.loss": 0.5, "channel.delay": 3, **TRIALS})
    tr = _traj(s, 0, 150)
    delay, symbols = channel_of(s)
    assert (delay, symbols) == (3, False)
    seen = {"lost": 0, "underway": 0, "": 0}
    for t in range(len(tr["x_0"])):
        for v in requests_at(tr, t, delay, symbols):
            k = v.sender
            seen[v.channel] += 1
            if v.channel == "lost":
                assert tr[f"lost_{k}"][t] == 1
            elif v.channel == "underway":
                assert 0 <= tr[f"age_{k}"][t] <= delay and tr[f"lost_{k}"][t] == 0
    assert all(seen.values()), seen


def test_a_symbol_is_drawn_to_the_robots_that_saw_it_never_as_a_request():
    from bodyexp.views.animate import channel_of, requests_at

    s = settings(**{"case.name": "F", **TRIALS})
    tr = _traj(s, 0, 250)
    delay, symbols = channel_of(s)
    views = [v for t in range(len(tr["x_0"])) for v in requests_at(tr, t, delay, symbols)]
    assert views and all(v.symbol and v.accepted is None for v in views)

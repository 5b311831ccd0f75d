import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bodyexp.model.loop.layout import RULE_ALWAYS, RULE_BOLTZMANN, RULE_GREEDY, RULE_NEVER
from bodyexp.model.loop.learning import adjust, boltzmann, boltzmann_probabilities, smdp_update
from bodyexp.model.loop.rng import seed_state, uniform


def test_smdp_update_by_hand():
    q = np.zeros((1, 3, 5))  # robot 0's table
    t = q[0]
    t[2] = [0.5, 2.0, -1.0, 0.0, 1.0]
    t[0, 3] = 1.0
    # R = r0 + g r1 + g^2 r2 with r = (1, 2, 3), g = 0.9, N = 3
    g = 0.9
    rsum = 1 + g * 2 + g * g * 3
    smdp_update(q, 0, 0, 3, rsum, g**3, 2, 5, 0.04, False)
    assert t[0, 3] == pytest.approx(0.96 * 1.0 + 0.04 * (rsum + 0.729 * 2.0), abs=1e-15)
    # terminal: no bootstrap
    smdp_update(q, 0, 1, 0, -5.0, g, 2, 5, 0.04, True)
    assert t[1, 0] == pytest.approx(0.04 * -5.0, abs=1e-15)
    # only the first n actions count for the max
    t[2, 1] = 99.0
    smdp_update(q, 0, 1, 1, 0.0, 1.0, 2, 1, 0.5, False)
    assert t[1, 1] == pytest.approx(0.5 * 0.5)


def test_boltzmann_probabilities_by_hand():
    q = np.array([[[0.0, 0.2, -0.2, 0.0, 0.4]]])
    out = np.zeros(5)
    boltzmann_probabilities(q, 0, 0, 5, 0.2, out)
    e = np.exp(np.array([0.0, 1.0, -1.0, 0.0, 2.0]))
    np.testing.assert_allclose(out, e / e.sum(), rtol=1e-12)
    assert out.sum() == pytest.approx(1.0)


@settings(deadline=None)  # the first example compiles
@given(big=st.floats(1e3, 1e300), t=st.sampled_from([1e-3, 0.2, 5.0]))
def test_boltzmann_never_overflows(big, t):
    q = np.array([[[big, big - 1.0, -big, 0.0, big]]])
    out = np.zeros(5)
    boltzmann_probabilities(q, 0, 0, 5, t, out)
    assert np.all(np.isfinite(out)) and out.sum() == pytest.approx(1.0)
    a = boltzmann(q, 0, 0, 5, t, seed_state(1), np.zeros(5))
    assert 0 <= a < 5


def test_boltzmann_draws_follow_eq3():
    q = np.array([[[0.0, 0.2, -0.2, 0.1, 0.4]]])
    rng = seed_state(7)
    w = np.zeros(5)
    n = 40000
    counts = np.bincount([boltzmann(q, 0, 0, 5, 0.2, rng, w) for _ in range(n)], minlength=5)
    expect = np.zeros(5)
    boltzmann_probabilities(q, 0, 0, 5, 0.2, expect)
    # 5 sigma of a binomial count
    sigma = np.sqrt(n * expect * (1 - expect))
    assert np.all(np.abs(counts - n * expect) < 5 * sigma)


def test_rng_is_uniform_and_seeded():
    a, b = seed_state(3), seed_state(3)
    xs = [uniform(a) for _ in range(20000)]
    assert xs[:5] == [uniform(b) for _ in range(5)]
    assert 0 < min(xs) and max(xs) < 1
    assert abs(np.mean(xs) - 0.5) < 0.01
    assert seed_state(4).tolist() != seed_state(3).tolist()


def test_seed_must_be_a_non_negative_integer():
    from bodyexp import SettingsError

    for bad in (-1, 2**63, 2**64):
        with pytest.raises(SettingsError, match=r"seed.*\[0, 2\*\*63\)"):
            seed_state(bad)
    for wrong in (1.5, "3", True, None):
        with pytest.raises(TypeError, match="seed must be an integer"):
            seed_state(wrong)
    assert seed_state(np.int64(5)).tolist() == seed_state(5).tolist()
    assert seed_state(2**63 - 1).shape == (6,)


def q_row(selfish_q, request_q):
    q = np.zeros((1, 1, 10))
    q[0, 0, 7] = selfish_q  # a speech act as the selfish choice
    q[0, 0, 2] = request_q  # the requested move: speed up
    return q


def test_adjustment_rules():
    rng = seed_state(0)
    q = q_row(1.0, 0.5)
    assert adjust(q, 0, 0, 7, 2, RULE_GREEDY, 0.2, rng) == 7
    assert adjust(q_row(0.5, 0.5), 0, 0, 7, 2, RULE_GREEDY, 0.2, rng) == 2  # ties accept
    assert adjust(q, 0, 0, 7, 2, RULE_ALWAYS, 0.2, rng) == 2
    assert adjust(q_row(-1, 9), 0, 0, 7, 2, RULE_NEVER, 0.2, rng) == 7
    # no request: the selfish action, no random number used
    before = rng.copy()
    assert adjust(q, 0, 0, 7, -1, RULE_BOLTZMANN, 0.2, rng) == 7
    assert rng.tolist() == before.tolist()


def test_boltzmann_adjustment_accepts_with_eq3_probability():
    q = q_row(0.3, 0.1)
    rng = seed_state(11)
    n = 20000
    accepted = sum(adjust(q, 0, 0, 7, 2, RULE_BOLTZMANN, 0.2, rng) == 2 for _ in range(n))
    p = math.exp(0.1 / 0.2) / (math.exp(0.1 / 0.2) + math.exp(0.3 / 0.2))
    assert abs(accepted / n - p) < 5 * math.sqrt(p * (1 - p) / n)


def test_move_or_speak_selection_draws_the_group_first_then_within_it():
    import math

    from bodyexp import Settings
    from bodyexp.model.loop.layout import pack
    from bodyexp.model.loop.learning import select
    from bodyexp.model.loop.rng import seed_state

    q = np.zeros((1, 1, 10))
    q[0, 0, 5:] = [0.3, 0.0, 0.0, 0.0, 0.0]  # speech acts: one better than every move
    q[0, 0, :5] = 0.2  # moves: all alike, so that together they outweigh the speech acts
    w = np.zeros(10)
    draws = 40000
    for selection in ("flat", "move-or-speak"):
        s = Settings().replace(**{"learning.selection": selection})
        p = pack(s, 2)
        t = s.learning.temperature
        rng = seed_state(5)
        counts = np.bincount([select(q, 0, 0, 10, p, rng, w) for _ in range(draws)],
                             minlength=10) / draws  # fmt: skip
        e = np.exp(q[0, 0] / t)
        if selection == "flat":
            expected = e / e.sum()
        else:  # Boltzmann over the groups' best values, then within the group
            g = np.array([math.exp(0.2 / t), math.exp(0.3 / t)])
            g /= g.sum()
            expected = np.concatenate([g[0] * e[:5] / e[:5].sum(), g[1] * e[5:] / e[5:].sum()])
        np.testing.assert_allclose(counts, expected, atol=0.01)
    # the readings differ where it matters: speaking is likelier when grouped
    assert expected[5:].sum() > (e / e.sum())[5:].sum() + 0.1
    # without speech acts both readings are Eq. 3
    s = Settings().replace(**{"learning.selection": "move-or-speak", "case.name": "C"})
    p = pack(s, 2)
    a = [select(q[:, :, :5].copy(), 0, 0, 5, p, seed_state(1), w) for _ in range(50)]
    b = [select(q[:, :, :5].copy(), 0, 0, 5, pack(Settings(), 2), seed_state(1), w)
         for _ in range(50)]  # fmt: skip
    assert a == b


def test_a_joint_answer_weighs_the_request_by_the_speakers_value():
    import math

    from bodyexp import Settings
    from bodyexp.model.loop.layout import L_ACTION, L_PENDING, L_STATE, pack
    from bodyexp.model.loop.learning import answer, speaker_value
    from bodyexp.model.loop.rng import seed_state

    q = np.zeros((1, 1, 10))
    q[0, 0, 7] = 1.0  # the receiver's own choice, 7, is worth 1; the requested move 2, 0
    draws = 20000
    for rule, bonus, accept in (("joint", 2.0, None), ("joint", 0.0, None),
                                ("boltzmann", 2.0, None)):  # fmt: skip
        s = Settings().replace(**{"adjustment.rule": rule})
        p = pack(s, 2)
        t = s.learning.temperature
        rng = seed_state(11)
        got = np.mean([answer(q, 0, 0, 7, 2, bonus, p, rng) == 2 for _ in range(draws)])
        extra = bonus if rule == "joint" else 0.0  # only the joint rule reads the value
        accept = 1 / (1 + math.exp((1.0 - (0.0 + extra)) / t))
        assert abs(got - accept) < 0.01, (rule, bonus)
    # the value a request carries: the speaker's Q of the option it is in (its speech act)
    li = np.zeros((2, 3), dtype=np.int64)
    qt = np.arange(2 * 5 * 10, dtype=np.float64).reshape(2, 5, 10)
    li[1, L_STATE], li[1, L_ACTION], li[1, L_PENDING] = 3, 8, 1
    assert speaker_value(qt, 1, 1, li) == qt[1, 3, 8]
    li[1, L_PENDING] = 0
    assert speaker_value(qt, 1, 1, li) == 0.0


def test_the_both_rule_obeys_only_when_both_robots_gain_by_their_values():
    """Sec. 4: a request accepted only when the situations of both robots seem to improve:
    the receiver's value of the requested move not below its own choice's, and the
    speaker's value of its request (which the request carries) not below its best move's."""
    from bodyexp import Settings
    from bodyexp.model.loop.layout import L_ACTION, L_PENDING, L_STATE, pack
    from bodyexp.model.loop.learning import answer, carries_value, message_value
    from bodyexp.model.loop.rng import seed_state

    p = pack(Settings().replace(**{"adjustment.rule": "both"}), 2)
    assert carries_value(p) and not carries_value(pack(Settings(), 2))
    q = np.zeros((1, 1, 10))
    q[0, 0, 7], q[0, 0, 2] = 1.0, 1.0  # the receiver's choice 7 and the request 2: equal
    rng = seed_state(3)
    for bonus, receiver, obeyed in ((0.0, 1.0, True), (0.5, 1.0, True), (-0.1, 1.0, False),
                                    (0.5, 0.9, False), (-1.0, 0.5, False)):  # fmt: skip
        q[0, 0, 2] = receiver
        got = {int(answer(q, 0, 0, 7, 2, bonus, p, rng)) for _ in range(200)}
        assert got == ({2} if obeyed else {7}), (bonus, receiver)  # no draw: a rule
    # the value a request carries under 'both': the speaker's gain over its best move
    li = np.zeros((2, 3), dtype=np.int64)
    qt = np.zeros((2, 5, 10))
    qt[1, 3, :5] = [0.1, 0.4, 0.2, 0.0, 0.3]  # its moves: the best is worth 0.4
    qt[1, 3, 8] = 0.7  # its request (speech act 8)
    li[1, L_STATE], li[1, L_ACTION], li[1, L_PENDING] = 3, 8, 1
    assert message_value(qt, 1, 1, li, p) == pytest.approx(0.3)
    qt[1, 3, 8] = 0.25
    assert message_value(qt, 1, 1, li, p) == pytest.approx(-0.15)
    li[1, L_PENDING] = 0
    assert message_value(qt, 1, 1, li, p) == 0.0
    joint = pack(Settings().replace(**{"adjustment.rule": "joint"}), 2)
    li[1, L_PENDING] = 1
    assert message_value(qt, 1, 1, li, joint) == 0.25  # joint: the value itself

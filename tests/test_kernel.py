"""The compiled step functions: requests, moves, collisions, goals, SMDP bookkeeping."""

import numpy as np
import pytest

from bodyexp.model.loop.kernel import COLLIDED, NO_EVENT, REACHED, apply_action
from bodyexp.model.loop.layout import ACTIVE, GPOW, HEAD, L_PENDING, RSUM, SIGNAL, SPEED, X, Y
from bodyexp.model.loop.learning import choose, close, credit
from bodyexp.model.loop.rng import seed_state
from bodyexp.model.words import GOAL, ROBOT_COLLISION, RUNNING, WALL_COLLISION


def test_moves_change_speed_and_heading_once_within_limits(sim_factory):
    sim = sim_factory()
    apply_action(0, 2, sim.rf, sim.ri, sim.p, sim.rng)  # speed up at 40: stays at the maximum
    assert sim.rf[0, SPEED] == 40
    for _ in range(20):
        apply_action(0, 1, sim.rf, sim.ri, sim.p, sim.rng)
    assert sim.rf[0, SPEED] == 10  # clipped at the minimum
    apply_action(0, 3, sim.rf, sim.ri, sim.p, sim.rng)
    assert sim.ri[0, HEAD] == 1  # +45
    apply_action(0, 4, sim.rf, sim.ri, sim.p, sim.rng)
    apply_action(0, 4, sim.rf, sim.ri, sim.p, sim.rng)
    assert sim.ri[0, HEAD] == 7  # -45 twice, wrapped


def test_a_request_is_seen_by_the_receiver_while_it_stands(sim_factory):
    sim = sim_factory(**{"case.name": "A"})
    before = sim.observe(1)
    apply_action(0, 5 + 2, sim.rf, sim.ri, sim.p, sim.rng)  # robot 0: "please speed up"
    assert sim.rf[0, SPEED] == 40 and sim.ri[0, HEAD] == 0  # own motion unchanged
    assert sim.ri[0, SIGNAL] == 2
    after = sim.observe(1)
    assert after != before
    for _ in range(5):
        sim.advance()
    assert sim.observe(1) == sim.observe(1) and sim.ri[0, SIGNAL] == 2  # still standing
    apply_action(0, 0, sim.rf, sim.ri, sim.p, sim.rng)  # the sender's next decision: a move
    assert sim.ri[0, SIGNAL] == -1


def test_request_lifetime_limits_visibility(sim_factory):
    sim = sim_factory(**{"case.name": "A", "case.request_lifetime": 2})
    apply_action(0, 8, sim.rf, sim.ri, sim.p, sim.rng)
    sim.advance()
    sim.advance()
    assert sim.ri[0, SIGNAL] == 3
    sim.advance()
    assert sim.ri[0, SIGNAL] == -1


def test_case_b_broadcasts_the_latest_move(sim_factory):
    sim = sim_factory(**{"case.name": "B"})
    apply_action(0, 4, sim.rf, sim.ri, sim.p, sim.rng)
    assert sim.ri[0, SIGNAL] == 4


def test_case_c_sends_nothing(sim_factory):
    sim = sim_factory(**{"case.name": "C"})
    apply_action(0, 4, sim.rf, sim.ri, sim.p, sim.rng)
    assert sim.ri[0, SIGNAL] == -1


def test_motion_and_progress_reward(sim_factory):
    sim = sim_factory(**{"learning.mu": 0.1, "learning.distance_unit": 1.0})
    assert sim.advance() == RUNNING
    assert sim.rf[0, X] == 540 and sim.rf[1, X] == 2460 and sim.rf[0, Y] == 750
    np.testing.assert_allclose(sim.reward, [4.0, 4.0])  # 0.1 per mm of progress
    apply_action(0, 3, sim.rf, sim.ri, sim.p, sim.rng)  # turn left 45
    sim.advance()
    assert sim.rf[0, Y] == pytest.approx(750 + 40 / np.sqrt(2))
    assert 0 < sim.reward[0] < 4.0


def test_distance_unit_scales_the_reward(sim_factory):
    sim = sim_factory(**{"learning.distance_unit": 10.0})
    sim.advance()
    np.testing.assert_allclose(sim.reward, [0.4, 0.4])
    sim = sim_factory(**{"learning.distance_unit": 1000.0})
    sim.advance()
    np.testing.assert_allclose(sim.reward, [0.004, 0.004])


def test_robot_collision_punishes_both(sim_factory):
    sim = sim_factory()
    sim.place(0, 1300, 750)
    sim.place(1, 1679, 750)  # 379 apart, closing 80 per step
    assert sim.advance() == ROBOT_COLLISION
    assert sim.reward.tolist() == [-5, -5] and sim.event.tolist() == [COLLIDED, COLLIDED]


def test_wall_collision_punishes_only_the_robot_at_the_wall(sim_factory):
    sim = sim_factory(**{"world.width": 1500})
    sim.place(0, 1000, 1340)
    sim.ri[0, HEAD] = 2  # +y, toward the wall at 1500
    assert sim.advance() == WALL_COLLISION  # centre at 1380: 120 < 150 from the wall
    assert sim.reward[0] == -5 and sim.event[0] == COLLIDED
    assert sim.reward[1] == pytest.approx(0.4) and sim.event[1] == NO_EVENT


def test_goal_stops_the_robot_which_stays_an_obstacle(sim_factory):
    sim = sim_factory()
    sim.place(0, 2500 - 180, 750)  # 180 from its goal, 40 per step
    sim.place(1, 1000, 750)
    assert sim.advance() == RUNNING
    assert sim.event[0] == REACHED and sim.ri[0, ACTIVE] == 0 and sim.rf[0, SPEED] == 0
    x = sim.rf[0, X]
    sim.advance()
    assert sim.rf[0, X] == x and sim.event[0] == NO_EVENT
    # the other robot still sees it
    sim.place(1, x - 330, 750)
    sim.ri[1, HEAD] = 0  # heading +x, at the stopped robot
    assert sim.advance() == ROBOT_COLLISION


def test_both_goals_end_the_trial(sim_factory):
    sim = sim_factory()
    sim.place(0, 2500 - 120, 750)
    sim.place(1, 500 + 120, 750)
    assert sim.advance() == GOAL


def _pending(sim, i, state, action, rsum, gpow):
    sim.li[i] = (state, action, 1)
    sim.lf[i] = (rsum, gpow)


def test_credit_on_collision_and_goal_does_not_bootstrap(sim_factory):
    sim = sim_factory(**{"learning.q_init": 1.0})
    qq = sim.model.new_q()
    q = qq[0]
    _pending(sim, 0, 10, 3, 2.0, 0.9)
    credit(qq, 0, 0, -5.0, True, sim.li, sim.lf, sim.p)
    # R = 2 + 0.9 * -5; target R (no gamma^N max Q)
    assert q[10, 3] == pytest.approx(0.96 * 1.0 + 0.04 * (2.0 + 0.9 * -5.0))
    assert sim.li[0, L_PENDING] == 0
    credit(qq, 0, 0, 1.0, True, sim.li, sim.lf, sim.p)  # nothing pending: no change
    assert q[10, 3] == pytest.approx(0.96 * 1.0 + 0.04 * (2.0 + 0.9 * -5.0))


def test_credit_on_truncation_bootstraps(sim_factory):
    sim = sim_factory(**{"learning.q_init": 1.0})
    qq = sim.model.new_q()
    q = qq[0]
    q[7] = 3.0
    _pending(sim, 0, 10, 3, 0.0, 1.0)
    credit(qq, 0, 0, 4.0, False, sim.li, sim.lf, sim.p)
    close(qq, 0, 0, 7, False, sim.li, sim.lf, sim.p)  # cut short: bootstraps from state 7
    assert q[10, 3] == pytest.approx(0.96 + 0.04 * (4.0 + 0.9 * 3.0))


def test_credit_mid_trial_accumulates_eq1(sim_factory):
    sim = sim_factory()
    qq = sim.model.new_q()
    q = qq[0]
    _pending(sim, 0, 10, 3, 0.0, 1.0)
    for r in (1.0, 2.0, 3.0):
        credit(qq, 0, 0, r, False, sim.li, sim.lf, sim.p)
    assert sim.lf[0, RSUM] == pytest.approx(1 + 0.9 * 2 + 0.81 * 3)
    assert sim.lf[0, GPOW] == pytest.approx(0.729)
    assert not q.any()


def test_choose_closes_the_transition_and_credits_the_executed_action(sim_factory):
    sim = sim_factory(**{"adjustment.rule": "always"})
    qq = sim.model.new_q()
    q = qq[1]
    s_new = sim.observe(1)
    q[s_new] = 0.5
    _pending(sim, 1, 99, 4, 1.0, 0.81)
    w = np.zeros(10)
    a, selfish = choose(qq, 1, 1, s_new, 2, sim.li, sim.lf, sim.p, seed_state(0), w)
    assert q[99, 4] == pytest.approx(0.04 * (1.0 + 0.81 * 0.5))
    assert a == 2 and 0 <= selfish < 10  # the request obeyed
    assert sim.li[1].tolist() == [s_new, 2, 1]  # the new transition: the executed action
    assert sim.lf[1].tolist() == [0.0, 1.0]

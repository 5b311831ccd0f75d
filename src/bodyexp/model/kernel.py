"""The compiled trial loop: world, sensing and learning tied together.

The step functions (:func:`reset`, :func:`apply_action`, :func:`advance`) are the
whole dynamics. :func:`run_trials` drives them with the SMDP learners of
:mod:`bodyexp.learning`; the multi-agent environment drives the very same functions
with actions from outside.
"""

from __future__ import annotations

import numpy as np

from .geometry import distance
from .jit import jit, jit_inline, unmanaged
from .layout import (
    ACTION,
    ACTIVE,
    CASE,
    CASE_A,
    CASE_B,
    DGOAL,
    DIAMETER,
    DSTATE,
    DT,
    FASTER,
    GOAL,
    GOAL_TOL,
    HEAD,
    LEFT,
    LIFETIME,
    MAX_STEPS,
    MU_MM,
    N_ACTIONS,
    N_BUF,
    N_HEAD,
    N_LF,
    N_LI,
    N_MOVES,
    N_RF,
    N_RI,
    N_TRAJ,
    R_ACC,
    R_COLL,
    R_DEC,
    R_OUTCOME,
    R_REACHED,
    R_REF,
    R_SENT,
    R_STEPS,
    RADIUS,
    RIGHT,
    ROBOT_COLLISION,
    RUNNING,
    SIG_AGE,
    SIGNAL,
    SLOWER,
    SPEED,
    STOP_AT_CONV,
    STREAK,
    T_ACTION,
    T_DECIDED,
    T_HEAD,
    T_REWARD,
    T_SEEN,
    T_SELFISH,
    T_SIGNAL,
    T_SPEED,
    T_X,
    T_Y,
    TIMEOUT,
    V0,
    VMAX,
    VMIN,
    VSTEP,
    WALL_COLLISION,
    WALL_D,
    WALL_P,
    WALL_Q,
    WALL_R,
    WALL_S,
    X,
    Y,
)
from .learning import choose, credit, reset_learner
from .sensing import observe, sense_wall

#: Per-robot events of a step.
NO_EVENT, COLLIDED, REACHED = 0, 1, 2


@jit_inline
def reset(rf, ri, segments, starts, goals, head0, p, buf):
    """Put both robots at their starts, heading ``head0``, at the initial speed.
    ``buf`` is scratch space of ``N_BUF`` floats."""
    for i in range(2):
        rf[i, X] = starts[i, 0]
        rf[i, Y] = starts[i, 1]
        ri[i, HEAD] = head0[i]
        _sense_wall(i, rf, ri, segments, p, buf)
        rf[i, SPEED] = p[V0]
        rf[i, DGOAL] = distance(starts[i, 0], starts[i, 1], goals[i, 0], goals[i, 1])
        ri[i, ACTIVE] = 1
        ri[i, SIGNAL] = -1
        ri[i, SIG_AGE] = 0
        ri[i, DSTATE] = -1
        ri[i, ACTION] = -1


@jit_inline
def _sense_wall(i, rf, ri, segments, p, buf):
    d, wp, wq, wr, ws = sense_wall(rf[i, X], rf[i, Y], ri[i, HEAD], segments, p, buf)
    rf[i, WALL_D] = d
    rf[i, WALL_P] = wp
    rf[i, WALL_Q] = wq
    rf[i, WALL_R] = wr
    rf[i, WALL_S] = ws
    return d


@jit_inline
def apply_action(i, a, rf, ri, p):
    """Execute action ``a`` of robot ``i`` at a decision.

    A move (0..4) changes the robot's own speed or heading once. In case A it also
    withdraws the robot's request; in case B it is broadcast as the robot's latest
    move. Speech (5..9, case A) leaves the robot's motion unchanged and makes the
    request "please do move a - 5" visible to the other robot.
    """
    case = int(p[CASE])
    if a < N_MOVES:
        if a == SLOWER:
            rf[i, SPEED] = max(p[VMIN], rf[i, SPEED] - p[VSTEP])
        elif a == FASTER:
            rf[i, SPEED] = min(p[VMAX], rf[i, SPEED] + p[VSTEP])
        elif a == LEFT:
            ri[i, HEAD] = (ri[i, HEAD] + 1) % int(p[N_HEAD])
        elif a == RIGHT:
            ri[i, HEAD] = (ri[i, HEAD] - 1) % int(p[N_HEAD])
        if case == CASE_B:
            ri[i, SIGNAL] = a
            ri[i, SIG_AGE] = 0
        elif case == CASE_A:
            ri[i, SIGNAL] = -1
    else:
        ri[i, SIGNAL] = a - N_MOVES
        ri[i, SIG_AGE] = 0
    ri[i, ACTION] = a


@jit_inline
def advance(rf, ri, segments, goals, p, cos_t, sin_t, reward, event, buf):
    """Move both robots by one cycle dt; detect collisions and goals; reward (Eq. 4).
    ``buf`` is scratch space of ``N_BUF`` floats.

    Writes each robot's ``reward`` and ``event`` (NO_EVENT, COLLIDED, REACHED; only
    for robots that were active) and returns the trial's status: RUNNING, GOAL (both
    at their goals), ROBOT_COLLISION or WALL_COLLISION.
    """
    dt = p[DT]
    for i in range(2):
        reward[i] = 0.0
        event[i] = NO_EVENT
        if ri[i, ACTIVE] == 1:
            h = ri[i, HEAD]
            rf[i, X] += rf[i, SPEED] * dt * cos_t[h]
            rf[i, Y] += rf[i, SPEED] * dt * sin_t[h]
    life = int(p[LIFETIME])
    for i in range(2):
        if ri[i, SIGNAL] >= 0:
            ri[i, SIG_AGE] += 1
            if life > 0 and ri[i, SIG_AGE] > life:
                ri[i, SIGNAL] = -1
    robot_hit = distance(rf[0, X], rf[0, Y], rf[1, X], rf[1, Y]) < p[DIAMETER]
    wall_hit = False
    for i in range(2):
        if ri[i, ACTIVE] == 0:
            continue
        dw = _sense_wall(i, rf, ri, segments, p, buf)
        dg = distance(rf[i, X], rf[i, Y], goals[i, 0], goals[i, 1])
        if robot_hit or dw < p[RADIUS]:
            wall_hit = wall_hit or dw < p[RADIUS]
            reward[i] = p[R_COLL]
            event[i] = COLLIDED
        else:
            reward[i] = p[MU_MM] * (rf[i, DGOAL] - dg)
            if dg <= p[GOAL_TOL]:
                event[i] = REACHED
        rf[i, DGOAL] = dg
    n_active = 0
    for i in range(2):
        if event[i] == REACHED:
            # an arrived robot stops, stays an obstacle, and stops talking
            ri[i, ACTIVE] = 0
            rf[i, SPEED] = 0.0
            ri[i, SIGNAL] = -1
        n_active += ri[i, ACTIVE]
    if robot_hit:
        return ROBOT_COLLISION
    if wall_hit:
        return WALL_COLLISION
    if n_active == 0:
        return GOAL
    return RUNNING


@jit
def play_trial(segments, starts, goals, head0, cos_t, sin_t, p, q, rng, rec_i, rec_f, traj,
               req_types, rf, ri, li, lf, reward, event, tmp, w, buf):  # fmt: skip
    """One trial with learning; per-trial counts into ``rec_i`` / ``rec_f`` (one row).

    ``req_types`` (5 x 3) accumulates, per requested move, how often it was sent, seen
    by the receiver at a decision, and accepted. ``traj`` (rows x 2*N_TRAJ) receives
    the trajectory when it has rows, else nothing. The robot, learner and step arrays
    (``rf`` .. ``event``, ``tmp`` 3 x 2 ints, ``w``, ``buf``) are work space of the caller's.
    Returns the number of steps.
    """
    # views that numba does not reference-count (see bodyexp.jit.unmanaged); the
    # caller holds every array for the duration of the call
    segments, starts, goals = unmanaged(segments), unmanaged(starts), unmanaged(goals)
    head0, cos_t, sin_t, p = unmanaged(head0), unmanaged(cos_t), unmanaged(sin_t), unmanaged(p)
    q, rng, rec_i, rec_f = unmanaged(q), unmanaged(rng), unmanaged(rec_i), unmanaged(rec_f)
    traj, req_types, w = unmanaged(traj), unmanaged(req_types), unmanaged(w)
    rf, ri, li, lf = unmanaged(rf), unmanaged(ri), unmanaged(li), unmanaged(lf)
    reward, event, tmp, buf = unmanaged(reward), unmanaged(event), unmanaged(tmp), unmanaged(buf)
    obs = tmp[0]
    seen = tmp[1]
    was_active = tmp[2]
    reset(rf, ri, segments, starts, goals, head0, p, buf)
    for i in range(2):
        reset_learner(i, li, lf)
    for c in range(rec_i.shape[0]):
        rec_i[c] = 0
    rec_f[0] = 0.0
    rec_f[1] = 0.0
    case_a = int(p[CASE]) == CASE_A
    max_steps = int(p[MAX_STEPS])
    record = traj.shape[0] > 0
    status = RUNNING
    t = 0
    while status == RUNNING and t < max_steps:
        # every robot perceives the world as it stands; then the robots whose state
        # changed decide, simultaneously
        for i in range(2):
            obs[i] = observe(i, rf, ri, goals, p) if ri[i, ACTIVE] else -1
            seen[i] = ri[1 - i, SIGNAL] if case_a else -1
        for i in range(2):
            decided = False
            selfish = -1
            if ri[i, ACTIVE] == 1 and obs[i] != ri[i, DSTATE]:
                a, selfish = choose(q, i, obs[i], seen[i], li, lf, p, rng, w)
                apply_action(i, a, rf, ri, p)
                ri[i, DSTATE] = obs[i]
                rec_i[R_DEC + i] += 1
                if a >= N_MOVES:
                    rec_i[R_SENT + i] += 1
                    req_types[a - N_MOVES, 0] += 1
                if seen[i] >= 0:
                    req_types[seen[i], 1] += 1
                    if a == seen[i]:
                        rec_i[R_ACC + i] += 1
                        req_types[seen[i], 2] += 1
                    else:
                        rec_i[R_REF + i] += 1
                decided = True
            if record:
                _record(traj, t, i, rf, ri, decided, selfish, seen[i])
            was_active[i] = ri[i, ACTIVE]
        status = advance(rf, ri, segments, goals, p, cos_t, sin_t, reward, event, buf)
        t += 1
        ends = status != RUNNING or t >= max_steps
        for i in range(2):
            if was_active[i] == 0:
                continue
            rec_f[i] += reward[i]
            if event[i] == REACHED:
                rec_i[R_REACHED + i] = 1
            if record:
                traj[t - 1, i * N_TRAJ + T_REWARD] = reward[i]
            truncated = ends and event[i] == NO_EVENT
            s_next = observe(i, rf, ri, goals, p) if truncated else 0
            credit(q, i, reward[i], event[i] != NO_EVENT, truncated, s_next, li, lf, p)
    if record:
        for i in range(2):
            _record(traj, t, i, rf, ri, False, -1, -1)
    rec_i[R_OUTCOME] = TIMEOUT if status == RUNNING else status
    rec_i[R_STEPS] = t
    return t


@jit_inline
def _record(traj, t, i, rf, ri, decided, selfish, seen):
    if t >= traj.shape[0]:
        return
    o = i * N_TRAJ
    traj[t, o + T_X] = rf[i, X]
    traj[t, o + T_Y] = rf[i, Y]
    traj[t, o + T_HEAD] = ri[i, HEAD]
    traj[t, o + T_SPEED] = rf[i, SPEED]
    traj[t, o + T_DECIDED] = 1.0 if decided else 0.0
    traj[t, o + T_ACTION] = ri[i, ACTION] if decided else -1
    traj[t, o + T_SELFISH] = selfish
    traj[t, o + T_SEEN] = seen
    traj[t, o + T_SIGNAL] = ri[i, SIGNAL]
    traj[t, o + T_REWARD] = 0.0


@jit
def run_trials(segments, starts, goals, head0, cos_t, sin_t, p, q, rng, conv, req_types, rec_i,
               rec_f, first, count, traj_trial, traj):  # fmt: skip
    """Trials ``first`` .. ``first + count - 1`` of a learning run.

    ``conv`` holds [current streak of goal trials, trials to convergence (0 = not
    yet)] and carries over between calls, as do ``q``, ``rng`` and ``req_types``. The trajectory of
    trial ``traj_trial`` goes into ``traj``. Returns the number of trials played (fewer
    than ``count`` when the run stops at convergence).
    """
    empty = np.zeros((0, traj.shape[1]))
    rf = np.zeros((2, N_RF))
    ri = np.zeros((2, N_RI), dtype=np.int64)
    li = np.zeros((2, N_LI), dtype=np.int64)
    lf = np.zeros((2, N_LF))
    reward = np.zeros(2)
    event = np.zeros(2, dtype=np.int64)
    tmp = np.zeros((3, 2), dtype=np.int64)
    w = np.zeros(int(p[N_ACTIONS]))
    buf = np.zeros(N_BUF)
    streak_len = int(p[STREAK])
    stop = p[STOP_AT_CONV] > 0.5
    for k in range(first, first + count):
        tr = traj if k == traj_trial else empty
        play_trial(segments, starts, goals, head0, cos_t, sin_t, p, q, rng, rec_i[k], rec_f[k], tr,
                   req_types, rf, ri, li, lf, reward, event, tmp, w, buf)  # fmt: skip
        if rec_i[k, R_OUTCOME] == GOAL:
            conv[0] += 1
        else:
            conv[0] = 0
        if conv[0] >= streak_len and conv[1] == 0:
            conv[1] = k + 1
            if stop:
                return k + 1 - first
    return count

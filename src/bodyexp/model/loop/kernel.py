"""The compiled trial loop: world, sensing and learning tied together.

The step functions (:func:`reset`, :func:`apply_action`, :func:`advance`) are the
whole dynamics. :func:`run_trials` drives them with the SMDP learners of
:mod:`bodyexp.model.loop.learning`; the multi-agent environment drives the very same functions
with actions from outside.
"""

from __future__ import annotations

import types

import numpy as np

from ..jit import announce_compile, compiled, jit, jit_inline, unmanaged
from ..records import (
    B_ACC,
    B_DEC,
    B_REACHED,
    B_REF,
    B_SENT,
    N_TRAJ,
    R_OUTCOME,
    R_STEPS,
    T_ACTION,
    T_AGE,
    T_DECIDED,
    T_HEAD,
    T_HEARD,
    T_LOST,
    T_PERCEIVED,
    T_REWARD,
    T_SEEN,
    T_SELFISH,
    T_SENDER,
    T_SIGNAL,
    T_SPEED,
    T_TARGET,
    T_X,
    T_Y,
)
from ..words import (
    FASTER,
    GOAL,
    LEFT,
    N_MOVES,
    RIGHT,
    ROBOT_COLLISION,
    RUNNING,
    SLOWER,
    TIMEOUT,
    WALL_COLLISION,
)
from ..world.geometry import distance
from .layout import (
    ACCEL,
    ACTION,
    ACTIVE,
    ANSWER,
    ANSWER_ONCE,
    ANSWERED,
    DECIDE,
    DECIDE_EVERY_CYCLE,
    DELAY,
    DGOAL,
    DIAMETER,
    DSTATE,
    DT,
    GOAL_TOL,
    GUESS_GOAL,
    GUESS_OTHER,
    GUESS_WALL,
    HEAD,
    HEAR_ADDRESSEE,
    HEARD,
    HEARD_ACCEPTED,
    HEARD_BY,
    HEARD_NONE,
    HEARD_REFUSED,
    IMPERFECT,
    LAST_MOVE,
    LIFETIME,
    LOSS,
    LOST,
    MAX_STEPS,
    MESSAGE,
    MESSAGE_MOVE,
    MESSAGE_REQUEST,
    MU_MM,
    N_ACTIONS,
    N_CONTENT,
    N_HEAD,
    N_LF,
    N_LI,
    N_RF,
    N_RI,
    N_ROBOTS,
    PERCEIVED,
    R_COLL,
    RADIUS,
    SCRAMBLE,
    SEEN,
    SENDER,
    SHARED,
    SIG_AGE,
    SIGNAL,
    SPEAKER,
    SPEAKER_LAST_MOVE,
    SPEED,
    SPEED_CHANGE,
    SPEED_EVERY_STEP,
    SPOKEN,
    STOP_AT_CONV,
    STREAK,
    TARGET,
    V0,
    VMAX,
    VMIN,
    VSTEP,
    WALL_D,
    WALL_P,
    WALL_Q,
    WALL_R,
    WALL_S,
    X,
    Y,
)
from .learning import carries_value, choose, close, credit, message_value, reset_learner
from .rng import uniform
from .sensing import observe, perceive, sense_wall

#: Per-robot events of a step.
NO_EVENT, COLLIDED, REACHED = 0, 1, 2


@jit
def trial_arrays(n, n_actions):
    """The work arrays of a trial of ``n`` robots: the robot rows ``rf`` (floats) and
    ``ri`` (ints), the learner rows ``li`` and ``lf``, the step's ``reward`` and
    ``event``, ``tmp`` (4 x n ints of the trial loop) and the action weights ``w``
    (``n_actions``). The one allocation of the trial loop, the env, its learners and the
    tests."""
    return (np.zeros((n, N_RF)), np.zeros((n, N_RI), dtype=np.int64),
            np.zeros((n, N_LI), dtype=np.int64), np.zeros((n, N_LF)), np.zeros(n),
            np.zeros(n, dtype=np.int64), np.zeros((4, n), dtype=np.int64),
            np.zeros(n_actions))  # fmt: skip


@jit
def reset(rf, ri, segments, starts, goals, head0, p):
    """Put every robot at its start, heading ``head0``, at the initial speed."""
    for i in range(int(p[N_ROBOTS])):
        rf[i, X] = starts[i, 0]
        rf[i, Y] = starts[i, 1]
        ri[i, HEAD] = head0[i]
        _sense_wall(i, rf, ri, segments, p)
        rf[i, SPEED] = p[V0]
        rf[i, DGOAL] = distance(starts[i, 0], starts[i, 1], goals[i, 0], goals[i, 1])
        ri[i, ACTIVE] = 1
        ri[i, SIGNAL] = -1
        ri[i, SIG_AGE] = 0
        ri[i, DSTATE] = -1
        ri[i, ACTION] = -1
        ri[i, TARGET] = -1
        ri[i, ACCEL] = 0
        ri[i, LAST_MOVE] = -1
        ri[i, SPOKEN] = 0
        ri[i, HEARD] = HEARD_NONE
        ri[i, GUESS_OTHER] = 0
        ri[i, GUESS_GOAL] = 0
        ri[i, GUESS_WALL] = 0
        ri[i, LOST] = 0
        for j in range(int(p[N_ROBOTS])):
            ri[i, ANSWERED + j] = -1
    for i in range(int(p[N_ROBOTS])):  # with every robot in place: whom each perceives
        perceive(i, rf, ri, p)


@jit_inline
def _sense_wall(i, rf, ri, segments, p):
    d, wp, wq, wr, ws = sense_wall(rf[i, X], rf[i, Y], ri[i, HEAD], segments, p)
    rf[i, WALL_D] = d
    rf[i, WALL_P] = wp
    rf[i, WALL_Q] = wq
    rf[i, WALL_R] = wr
    rf[i, WALL_S] = ws
    return d


@jit_inline
def _move(i, a, rf, ri, p):
    """Move ``a`` (0..4) of robot ``i`` on its own body: speed once, or an acceleration
    in force until its next decision (``robot.speed_change``); heading once."""
    every_step = int(p[SPEED_CHANGE]) == SPEED_EVERY_STEP
    ri[i, ACCEL] = 0
    if a == SLOWER:
        if every_step:
            ri[i, ACCEL] = -1
        else:
            rf[i, SPEED] = max(p[VMIN], rf[i, SPEED] - p[VSTEP])
    elif a == FASTER:
        if every_step:
            ri[i, ACCEL] = 1
        else:
            rf[i, SPEED] = min(p[VMAX], rf[i, SPEED] + p[VSTEP])
    elif a == LEFT:
        ri[i, HEAD] = (ri[i, HEAD] + 1) % int(p[N_HEAD])
    elif a == RIGHT:
        ri[i, HEAD] = (ri[i, HEAD] - 1) % int(p[N_HEAD])


@jit_inline
def _send(i, content, ri, p, rng):
    """Robot ``i`` sends a message of ``content`` (a move, a requested move or a symbol)
    over the channel: lost with probability ``channel.loss`` (drawn once, then heard by
    no robot while it stands), its content replaced by a random one under the ablation
    ``random``. No number is drawn on the paper's perfect channel."""
    ri[i, SIGNAL] = content
    ri[i, SIG_AGE] = 0
    ri[i, LOST] = 0
    if p[IMPERFECT] != 0.0:  # not the paper's channel: out of the trial loop's hot path
        _cross(i, ri, p, rng)


@jit
def _cross(i, ri, p, rng):
    """The channel's draws for robot i's message just sent (:func:`_send`)."""
    loss = p[LOSS]
    if loss > 0.0 and (loss >= 1.0 or uniform(rng) < loss):
        ri[i, LOST] = 1
    if p[SCRAMBLE] > 0.0:
        ri[i, SIGNAL] = min(int(uniform(rng) * p[N_CONTENT]), int(p[N_CONTENT]) - 1)


@jit_inline
def apply_action(i, a, rf, ri, p, rng):
    """Execute action ``a`` of robot ``i`` at a decision.

    A move (0..4) changes the robot's own speed or heading (:func:`_move`). Where the
    scheme's messages are requests it also withdraws the robot's request; where they are
    moves it is broadcast as the robot's latest move; a symbol stands. Speech (5.., the
    request and symbol schemes) makes the request "please do move a - 5" heard by its
    hearers (the scheme's ``hearers``: the robot it perceives as of its last observation,
    its addressee; or every robot in range, or every robot), with no answer yet, or says
    symbol a - 5; the speaker's body keeps its motion, or executes its latest move again
    (``case.speaker_body``). Every message crosses the channel (:func:`_send`; ``rng``
    is drawn from only where the channel loses messages or an ablation scrambles them).
    With ``case.request_answer = once`` the request robot ``i`` saw at this decision is
    answered, whatever ``a`` is, and it sees that request no more.
    """
    message = int(p[MESSAGE])
    if message == MESSAGE_REQUEST and ri[i, SEEN] >= 0 and int(p[ANSWER]) == ANSWER_ONCE:
        sender = ri[i, SENDER]
        ri[i, ANSWERED + sender] = ri[sender, SPOKEN]
    if a < N_MOVES:
        _move(i, a, rf, ri, p)
        ri[i, LAST_MOVE] = a
        if message == MESSAGE_MOVE:
            _send(i, a, ri, p, rng)
        elif message == MESSAGE_REQUEST:
            ri[i, SIGNAL] = -1
    else:
        if int(p[SPEAKER]) == SPEAKER_LAST_MOVE and ri[i, LAST_MOVE] >= 0:
            _move(i, ri[i, LAST_MOVE], rf, ri, p)
        else:
            ri[i, ACCEL] = 0
        _send(i, a - N_MOVES, ri, p, rng)
        # the addressee: the robot it perceives, or none where every hearer may answer
        addressed = message == MESSAGE_REQUEST and int(p[HEARD_BY]) == HEAR_ADDRESSEE
        ri[i, TARGET] = ri[i, PERCEIVED] if addressed else -1
        ri[i, SPOKEN] += 1
        ri[i, HEARD] = HEARD_NONE
    ri[i, ACTION] = a


@jit_inline
def request_seen(i, ri, p):
    """The request robot ``i`` saw at its last observation, -1 none (and always -1 where
    the scheme's messages are not requests)."""
    return ri[i, SEEN] if int(p[MESSAGE]) == MESSAGE_REQUEST else -1


@jit_inline
def act(i, a, state, seen, rf, ri, p, rng):
    """Robot ``i``, deciding in ``state`` having seen request ``seen`` (-1 none),
    executes action ``a`` (:func:`apply_action`): the decision step of the trial loop,
    the env and the batched world. Returns the answer to the request: 1 accepted (``a``
    is the requested move), 0 refused, -1 no request; the speaker perceives it where its
    scheme says so (``HEARD``: it is written whatever the scheme)."""
    apply_action(i, a, rf, ri, p, rng)
    ri[i, DSTATE] = state
    if seen < 0:
        return -1
    ok = a == seen
    ri[ri[i, SENDER], HEARD] = HEARD_ACCEPTED if ok else HEARD_REFUSED
    return 1 if ok else 0


@jit_inline
def decides(i, state, ri, p):
    """Does robot ``i``, now in discrete state ``state``, decide (``robot.decide``)? An
    active robot decides when its state differs from its state at its previous decision,
    or at every cycle. The one rule of the trial loop, the env and the batched world."""
    if ri[i, ACTIVE] != 1:
        return False
    return state != ri[i, DSTATE] or int(p[DECIDE]) == DECIDE_EVERY_CYCLE


@jit_inline
def advance(rf, ri, segments, goals, p, cos_t, sin_t, reward, event, n):
    """Move every robot by one cycle dt; detect collisions and goals; reward (Eq. 4).

    ``n`` is the number of robots (``p[N_ROBOTS]``; a constant where the trial loop is
    compiled for one number). Writes each robot's ``reward`` and ``event`` (NO_EVENT,
    COLLIDED, REACHED; only
    for robots that were active) and returns the trial's status: RUNNING, GOAL (every
    robot at its goal), ROBOT_COLLISION (any two robots closer than a diameter; both
    collide) or WALL_COLLISION.
    """
    dt = p[DT]
    life = int(p[LIFETIME])
    if life > 0:  # a message stands its lifetime from the cycle it is heard
        life += int(p[DELAY])
    for i in range(n):
        reward[i] = 0.0
        event[i] = NO_EVENT
        if ri[i, ACTIVE] == 1:
            if ri[i, ACCEL] > 0:
                rf[i, SPEED] = min(p[VMAX], rf[i, SPEED] + p[VSTEP])
            elif ri[i, ACCEL] < 0:
                rf[i, SPEED] = max(p[VMIN], rf[i, SPEED] - p[VSTEP])
            h = ri[i, HEAD]
            rf[i, X] += rf[i, SPEED] * dt * cos_t[h]
            rf[i, Y] += rf[i, SPEED] * dt * sin_t[h]
        if ri[i, SIGNAL] >= 0:
            ri[i, SIG_AGE] += 1
            if life > 0 and ri[i, SIG_AGE] > life:
                ri[i, SIGNAL] = -1
    robot_hit = False
    for a in range(n - 1):
        for b in range(a + 1, n):
            if distance(rf[a, X], rf[a, Y], rf[b, X], rf[b, Y]) < p[DIAMETER]:
                event[a] = COLLIDED
                event[b] = COLLIDED
                robot_hit = True
    wall_hit = False
    n_active = 0
    for i in range(n):
        if ri[i, ACTIVE] == 0:
            event[i] = NO_EVENT  # a robot at its goal is an obstacle, no learner
            continue
        dw = _sense_wall(i, rf, ri, segments, p)
        dg = distance(rf[i, X], rf[i, Y], goals[i, 0], goals[i, 1])
        if event[i] == COLLIDED or dw < p[RADIUS]:
            wall_hit = wall_hit or dw < p[RADIUS]
            reward[i] = p[R_COLL]
            event[i] = COLLIDED
        else:
            reward[i] = p[MU_MM] * (rf[i, DGOAL] - dg)
            if dg <= p[GOAL_TOL]:
                # an arrived robot stops, stays an obstacle, and stops talking
                event[i] = REACHED
                ri[i, ACTIVE] = 0
                rf[i, SPEED] = 0.0
                ri[i, ACCEL] = 0
                ri[i, SIGNAL] = -1
        rf[i, DGOAL] = dg
        n_active += ri[i, ACTIVE]
    if robot_hit:
        return ROBOT_COLLISION
    if wall_hit:
        return WALL_COLLISION
    if n_active == 0:
        return GOAL
    return RUNNING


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
    traj[t, o + T_TARGET] = ri[i, TARGET] if ri[i, SIGNAL] >= 0 else -1
    traj[t, o + T_SENDER] = ri[i, SENDER]
    traj[t, o + T_PERCEIVED] = ri[i, PERCEIVED]
    traj[t, o + T_LOST] = ri[i, LOST] if ri[i, SIGNAL] >= 0 else 0
    traj[t, o + T_AGE] = ri[i, SIG_AGE] if ri[i, SIGNAL] >= 0 else -1
    traj[t, o + T_HEARD] = ri[i, SEEN]


def _named(fn, suffix: str, **names):
    """``fn`` compiled as a function of its own, named ``<name>_<suffix>``, reading
    ``names`` as globals.

    numba names machine code by a function's qualified name, its argument types and a
    number counted per process; two loops cached by different processes can carry the
    same number, and a process that loads both would then link one loop's trial function
    into the other. A name of its own per variant rules that out.
    """
    out = types.FunctionType(fn.__code__, {**fn.__globals__, **names}, f"{fn.__name__}_{suffix}",
                             fn.__defaults__, fn.__closure__)  # fmt: skip
    out.__qualname__ = f"{fn.__qualname__}_{suffix}"
    out.__doc__ = fn.__doc__
    return jit(out)


def _trial_loop(robots: int):
    """The trial loop compiled for ``robots`` robots, or for any number (0: read from
    ``p``). One source; with the number a constant (the paper's two) the compiler unrolls
    the loops over robots."""
    suffix = str(robots or "n")

    def play_trial(segments, starts, goals, head0, cos_t, sin_t, p, q, rng, rec_i, rec_f, traj,
                   req_types, rf, ri, li, lf, reward, event, tmp, w):  # fmt: skip
        """One trial with learning; per-trial counts into ``rec_i`` / ``rec_f`` (one row).

        ``req_types`` (5 x 3) accumulates, per requested move, how often it was sent, seen
        by the receiver at a decision, and accepted. ``traj`` (rows x n*N_TRAJ) receives
        the trajectory when it has rows, else nothing. The robot, learner and step arrays
        (``rf`` .. ``event``, ``tmp`` 4 x n ints, ``w``) are work space of the
        caller's. Returns the number of steps.
        """
        # views that numba does not reference-count (see bodyexp.model.jit.unmanaged); the
        # caller holds every array for the duration of the call
        segments, starts, goals = unmanaged(segments), unmanaged(starts), unmanaged(goals)
        head0, cos_t, sin_t, p = unmanaged(head0), unmanaged(cos_t), unmanaged(sin_t), unmanaged(p)
        q, rng, rec_i, rec_f = unmanaged(q), unmanaged(rng), unmanaged(rec_i), unmanaged(rec_f)
        traj, req_types, w = unmanaged(traj), unmanaged(req_types), unmanaged(w)
        rf, ri, li, lf = unmanaged(rf), unmanaged(ri), unmanaged(li), unmanaged(lf)
        reward, event, tmp = unmanaged(reward), unmanaged(event), unmanaged(tmp)
        n = robots if robots else int(p[N_ROBOTS])
        shared = p[SHARED] > 0.5
        r_dec, r_sent, r_acc = 2 + B_DEC * n, 2 + B_SENT * n, 2 + B_ACC * n
        r_ref, r_reached = 2 + B_REF * n, 2 + B_REACHED * n
        obs = tmp[0]
        seen = tmp[1]
        was_active = tmp[2]
        truncated = tmp[3]
        reset(rf, ri, segments, starts, goals, head0, p)
        for i in range(n):
            reset_learner(i, li, lf)
        for c in range(rec_i.shape[0]):
            rec_i[c] = 0
        for i in range(n):
            rec_f[i] = 0.0
        max_steps = int(p[MAX_STEPS])
        carried = carries_value(p)
        requests = int(p[MESSAGE]) == MESSAGE_REQUEST
        record = traj.shape[0] > 0
        status = RUNNING
        t = 0
        ended = False
        while True:
            # every robot perceives the world as it stands; then the robots whose state
            # changed decide, simultaneously, in the order of their numbers
            for i in range(n):
                # once the trial has ended, only the robots whose transitions it cut short
                # perceive (and every robot where the trajectory records what it perceived)
                if ri[i, ACTIVE] and (not ended or truncated[i] or record):
                    obs[i] = observe(i, rf, ri, goals, p)
                    seen[i] = request_seen(i, ri, p)
                else:  # at its goal: it perceives nothing any more
                    obs[i] = -1
                    seen[i] = -1
            if ended:
                # the trial ended for another reason than their own goal or collision: these
                # robots' transitions bootstrap from the state they have now
                for i in range(n):
                    if truncated[i]:
                        close(q, 0 if shared else i, i, obs[i], False, li, lf, p)
                break
            for i in range(n):
                decided = False
                selfish = -1
                if decides(i, obs[i], ri, p):
                    table = 0 if shared else i
                    bonus = 0.0
                    if seen[i] >= 0 and carried:
                        k = ri[i, SENDER]
                        bonus = message_value(q, 0 if shared else k, k, li, p)
                    a, selfish = choose(q, table, i, obs[i], seen[i], li, lf, p, rng, w, bonus)
                    answer = act(i, a, obs[i], seen[i], rf, ri, p, rng)
                    rec_i[r_dec + i] += 1
                    if a >= N_MOVES:
                        rec_i[r_sent + i] += 1
                        if requests:
                            req_types[a - N_MOVES, 0] += 1
                    if answer >= 0:
                        req_types[seen[i], 1] += 1
                        if answer == 1:
                            rec_i[r_acc + i] += 1
                            req_types[seen[i], 2] += 1
                        else:
                            rec_i[r_ref + i] += 1
                    decided = True
                if record:
                    _record(traj, t, i, rf, ri, decided, selfish, seen[i])
                was_active[i] = ri[i, ACTIVE]
            status = advance(rf, ri, segments, goals, p, cos_t, sin_t, reward, event, n)
            t += 1
            ended = status != RUNNING or t >= max_steps
            for i in range(n):
                truncated[i] = 0
                if was_active[i] == 0:
                    continue
                rec_f[i] += reward[i]
                if event[i] == REACHED:
                    rec_i[r_reached + i] = 1
                if record:
                    traj[t - 1, i * N_TRAJ + T_REWARD] = reward[i]
                credit(q, 0 if shared else i, i, reward[i], event[i] != NO_EVENT, li, lf, p)
                truncated[i] = ended and event[i] == NO_EVENT
        if record:
            for i in range(n):
                _record(traj, t, i, rf, ri, False, -1, -1)
        rec_i[R_OUTCOME] = TIMEOUT if status == RUNNING else status
        rec_i[R_STEPS] = t
        return t

    def run_trials(segments, starts, goals, head0, cos_t, sin_t, p, q, rng, conv, req_types,
                   rec_i, rec_f, first, count, traj_trial, traj, empty, rf, ri, li, lf, reward,
                   event, tmp, w):  # fmt: skip
        """See :func:`run_trials` (module level); ``empty`` (no rows) and the trial's work
        arrays (``rf`` .. ``w``: :func:`trial_arrays`) are the caller's, which holds them,
        so that they are passed to each trial as views that numba does not
        reference-count (see ``play_trial``: otherwise two atomic operations per array and
        trial)."""
        segments, starts, goals = unmanaged(segments), unmanaged(starts), unmanaged(goals)
        head0, cos_t, sin_t, p = unmanaged(head0), unmanaged(cos_t), unmanaged(sin_t), unmanaged(p)
        q, rng, req_types = unmanaged(q), unmanaged(rng), unmanaged(req_types)
        rec_i, rec_f, traj, empty = unmanaged(rec_i), unmanaged(rec_f), unmanaged(traj), \
            unmanaged(empty)  # fmt: skip
        rf, ri, li, lf = unmanaged(rf), unmanaged(ri), unmanaged(li), unmanaged(lf)
        reward, event, tmp, w = unmanaged(reward), unmanaged(event), unmanaged(tmp), unmanaged(w)
        streak_len = int(p[STREAK])
        stop = p[STOP_AT_CONV] > 0.5
        for k in range(first, first + count):
            tr = traj if k == traj_trial else empty
            _play_trial(segments, starts, goals, head0, cos_t, sin_t, p, q, rng, rec_i[k],  # noqa: F821 (a global of its own, below)
                        rec_f[k], tr, req_types, rf, ri, li, lf, reward, event, tmp, w)  # fmt: skip
            if rec_i[k, R_OUTCOME] == GOAL:
                conv[0] += 1
            else:
                conv[0] = 0
            if conv[0] >= streak_len and conv[1] == 0:
                conv[1] = k + 1
                if stop:
                    return k + 1 - first
        return count

    # numba keys a cached function by the values it closes over, and a compiled function
    # pickles differently in every process: run_trials reads play_trial as a global of its
    # own instead
    return _named(run_trials, suffix, _play_trial=_named(play_trial, suffix))


_LOOPS = {2: _trial_loop(2), 0: _trial_loop(0)}


def run_trials(segments, starts, goals, head0, cos_t, sin_t, p, q, rng, conv, req_types, rec_i,
               rec_f, first, count, traj_trial, traj):  # fmt: skip
    """Trials ``first`` .. ``first + count - 1`` of a learning run, by the loop compiled
    for two robots or the one for any number (each compiled when first needed).

    ``conv`` holds [current streak of goal trials, trials to convergence (0 = not
    yet)] and carries over between calls, as do ``q``, ``rng`` and ``req_types``. The
    trajectory of trial ``traj_trial`` goes into ``traj``. Returns the number of trials
    played (fewer than ``count`` when the run stops at convergence).
    """
    two = int(p[N_ROBOTS]) == 2
    loop = _LOOPS[2 if two else 0]
    key = "trial-loop-2" if two else "trial-loop-n"
    fresh = not getattr(loop, "signatures", True)  # the first call in this process
    if fresh:
        announce_compile(key, "the trial loop" + ("" if two else " for more than two robots"),
                         40 if two else 30)  # fmt: skip
    n = int(p[N_ROBOTS])
    work = trial_arrays(n, int(p[N_ACTIONS]))
    played = loop(segments, starts, goals, head0, cos_t, sin_t, p, q, rng, conv, req_types,
                  rec_i, rec_f, first, count, traj_trial, traj, np.zeros((0, traj.shape[1])),
                  *work)  # fmt: skip
    if fresh:
        compiled(key)
    return played

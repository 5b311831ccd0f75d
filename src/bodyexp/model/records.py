"""The record of a run: its per-trial columns (integer and float, a block per robot) and
the columns of a recorded trajectory. The compiled loop writes them; storage, export,
integrity and figures read them by these names. The codes of an outcome are
:mod:`bodyexp.model.words`'."""

from __future__ import annotations

#: Integer per-trial record columns: the trial's, then blocks of one column per robot
#: (``decisions_0 .. decisions_<n-1>``, then the next block).
TRIAL_COLUMNS = ("outcome", "steps")
ROBOT_COLUMNS = ("decisions", "requests_sent", "requests_accepted", "requests_refused",
                 "reached")  # fmt: skip
R_OUTCOME, R_STEPS = 0, 1
#: Block of each per-robot column: robot i's is at 2 + block * n + i.
B_DEC, B_SENT, B_ACC, B_REF, B_REACHED = range(5)
#: Float per-trial record columns: each robot's undiscounted return.
FLOAT_COLUMNS = ("return",)


def rec_int(n: int) -> tuple[str, ...]:
    """Integer record columns of a run of ``n`` robots."""
    return TRIAL_COLUMNS + tuple(f"{c}_{i}" for c in ROBOT_COLUMNS for i in range(n))


def rec_float(n: int) -> tuple[str, ...]:
    """Float record columns of a run of ``n`` robots."""
    return tuple(f"{c}_{i}" for c in FLOAT_COLUMNS for i in range(n))


#: The columns of the paper's two robots.
REC_INT = rec_int(2)
REC_FLOAT = rec_float(2)

#: Trajectory columns per robot (a row per step, the state before the move).
TRAJ_ROBOT = (
    "x", "y", "heading", "speed", "decided", "action", "selfish",
    "request_seen", "signal", "reward", "target", "sender", "perceived", "lost", "age",
    "heard",
)  # fmt: skip
(T_X, T_Y, T_HEAD, T_SPEED, T_DECIDED, T_ACTION, T_SELFISH, T_SEEN, T_SIGNAL, T_REWARD,
 T_TARGET, T_SENDER, T_PERCEIVED, T_LOST, T_AGE, T_HEARD) = range(16)  # fmt: skip
#: ``lost``: the robot's standing message was lost by the channel (``channel.loss``), heard
#: by no robot; ``age``: its age in cycles (heard from ``channel.delay`` cycles on);
#: ``heard``: the message the robot sees (of any kind: a request, a move, a symbol; -1
#: none), where ``request_seen`` is the request it may answer.
N_TRAJ = len(TRAJ_ROBOT)

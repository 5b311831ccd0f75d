"""Layout of the arrays the compiled code reads: parameters, robots, records.

Settings reach compiled code as one ``float64`` vector ``p`` (never as module
globals, which numba would freeze into its cache). Each robot is a row of a float
array ``rf`` and an int array ``ri``. The names below index those arrays.
"""

from __future__ import annotations

import math
from decimal import Decimal
from fractions import Fraction

import numpy as np

from ..config import (
    ADJUSTMENT_RULES,
    CASES,
    DECISIONS,
    PERCEPTIONS,
    REQUEST_ANSWERS,
    SELECTIONS,
    SPEAKER_BODIES,
    SPEED_CHANGES,
    Settings,
)
from ..errors import SettingsError
from ..schemes import HEARERS, MESSAGES, NAMES, Scheme, scheme
from ..words import (  # noqa: F401 (the loop and the learners name them from here too)
    FASTER,
    GOAL,
    KEEP,
    LEFT,
    MOVE_NAMES,
    N_MOVES,
    OUTCOMES,
    RIGHT,
    ROBOT_COLLISION,
    RUNNING,
    SLOWER,
    TIMEOUT,
    WALL_COLLISION,
)
from ..world.angles import OCTANTS, cos_sin
from ..world.world import MAX_ROBOTS

# --- parameter vector p -------------------------------------------------------
DT, RADIUS, DIAMETER, VMIN, VMAX, VSTEP, V0 = 0, 1, 2, 3, 4, 5, 6
NEAR, WALL_RANGE, FAST, GOAL_TOL = 7, 8, 9, 10
ALPHA, GAMMA, TEMP, MU_MM, R_COLL = 11, 12, 13, 14, 15
N_OTHER, N_GOAL, N_WALL, CENTRED, N_COMM, N_ACTIONS = 16, 17, 18, 19, 20, 21
#: MESSAGE: what the case's scheme sends (MESSAGE_REQUEST, MESSAGE_MOVE, MESSAGE_NONE; see
#: bodyexp.model.schemes); the compiled code reads it, never the case's name.
MESSAGE, RULE, LIFETIME, MAX_STEPS, STREAK, STOP_AT_CONV, N_HEAD = 22, 23, 24, 25, 26, 27, 28
#: Where in p each family's boundary directions start (see ``boundary_table``).
B_OTHER, B_GOAL, B_WALL = 29, 30, 31
#: Number of robots, one Q-table shared by all (1) or one each (0), which other robot
#: a robot perceives (PERCEIVE_NEAREST, PERCEIVE_AHEAD).
N_ROBOTS, SHARED, PERCEIVE = 32, 33, 34
#: Where in p the directions of the headings start (``heading_table``).
B_HEAD = 35
#: Readings of the paper (``docs/model.md``): speed changes once or every step
#: (SPEED_ONCE, SPEED_EVERY_STEP), a request answered at each decision or once
#: (ANSWER_EACH, ANSWER_ONCE), the speaker keeps its motion or its last move
#: (SPEAKER_KEEP, SPEAKER_LAST_MOVE).
SPEED_CHANGE, ANSWER, SPEAKER = 36, 37, 38
#: When a robot decides: on a change of its state (DECIDE_ON_CHANGE) or every cycle.
DECIDE = 39
#: Values of the answer factor of the speaker's message feature: 3 (none, accepted,
#: refused) when its scheme lets the speaker perceive the answer, else 1.
N_ANSWER = 40
#: How a robot draws its own action (SELECT_FLAT, SELECT_MOVE_OR_SPEAK: learning.selection).
SELECTION = 41
#: Who hears a message (HEAR_ADDRESSEE, HEAR_WITHIN, HEAR_ALL, HEAR_NOBODY: the scheme's
#: ``hearers``) and how far, mm (``case.hearing_range``).
HEARD_BY, HEAR_RANGE = 42, 43
N_PARAMS = 44
SELECT_FLAT, SELECT_MOVE_OR_SPEAK = 0, 1
PERCEIVE_NEAREST, PERCEIVE_AHEAD = 0, 1
SPEED_ONCE, SPEED_EVERY_STEP = 0, 1
ANSWER_EACH, ANSWER_ONCE = 0, 1
SPEAKER_KEEP, SPEAKER_LAST_MOVE = 0, 1
DECIDE_ON_CHANGE, DECIDE_EVERY_CYCLE = 0, 1

MESSAGE_REQUEST, MESSAGE_MOVE, MESSAGE_NONE = (MESSAGES.index(m) for m in ("request", "move",
                                                                          "none"))  # fmt: skip
HEAR_ADDRESSEE, HEAR_WITHIN, HEAR_ALL, HEAR_NOBODY = (
    HEARERS.index(h) for h in ("addressee", "range", "all", "nobody"))  # fmt: skip
#: The answer a speaker perceives (``HEARD``): none yet, accepted, refused.
HEARD_NONE, HEARD_ACCEPTED, HEARD_REFUSED = 0, 1, 2
RULE_BOLTZMANN, RULE_GREEDY, RULE_ALWAYS, RULE_NEVER, RULE_JOINT, RULE_BOTH = range(6)

#: Table 1: moves 0..4; in case A, speech k = 5..9 asks "please do move k - 5"
#: (their names and codes: bodyexp.model.words, imported above).

# --- robot rows ---------------------------------------------------------------
#: rf columns: position, speed (mm/s), distance to goal at the start of the step,
#: distance to the nearest wall point and the exact direction to it, (p - q, r - s)
#: (kept by reset and advance; see bodyexp.geometry).
X, Y, SPEED, DGOAL, WALL_D, WALL_P, WALL_Q, WALL_R, WALL_S = 0, 1, 2, 3, 4, 5, 6, 7, 8
N_RF = 9
#: ri columns: heading index, active (not at goal), outgoing signal (request in A,
#: latest move in B, -1 none), its age in steps, the state at the robot's last
#: decision (-1 none: a robot decides whenever its state differs from it), the action
#: executed at that decision (-1 none), the robot a request is addressed to, and, as
#: of the robot's last observation, the robot it perceives, the message it sees and
#: the robot that sent it (-1 none). Then: the acceleration in force (-1, 0, +1 speed
#: steps per step; ``robot.speed_change = every-step``), the robot's latest move (-1
#: none yet), the number of speech acts it made this trial (a request's identity), and
#: a block of one column per possible sender j: the count of j's request this robot last
#: answered (-1 none; ``case.request_answer = once``). HEARD: the answer to the robot's
#: latest request (HEARD_NONE, HEARD_ACCEPTED, HEARD_REFUSED), kept in every scheme and
#: perceived where the scheme says so. GUESS_OTHER, GUESS_GOAL, GUESS_WALL: the sectors
#: the robot last perceived the other robot, its goal and the wall in, tested first at
#: its next observation (a hint for speed: the sector perceived does not depend on it).
HEAD, ACTIVE, SIGNAL, SIG_AGE, DSTATE, ACTION, TARGET, PERCEIVED, SEEN, SENDER = range(10)
ACCEL, LAST_MOVE, SPOKEN, HEARD = 10, 11, 12, 13
GUESS_OTHER, GUESS_GOAL, GUESS_WALL, ANSWERED = 14, 15, 16, 17
N_RI = ANSWERED + MAX_ROBOTS

# --- learner rows (one per robot; the SMDP transition in progress) ---------------
#: li columns: state and executed action of the transition, whether one is pending.
L_STATE, L_ACTION, L_PENDING = 0, 1, 2
N_LI = 3
#: lf columns: discounted reward sum since the decision (Eq. 1), gamma^N.
RSUM, GPOW = 0, 1
N_LF = 2

# --- outcomes and records -----------------------------------------------------
# OUTCOMES, GOAL .. TIMEOUT and RUNNING: bodyexp.model.words (imported above).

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
    "request_seen", "signal", "reward", "target", "sender", "perceived",
)  # fmt: skip
(T_X, T_Y, T_HEAD, T_SPEED, T_DECIDED, T_ACTION, T_SELFISH, T_SEEN, T_SIGNAL, T_REWARD,
 T_TARGET, T_SENDER, T_PERCEIVED) = range(13)  # fmt: skip
N_TRAJ = len(TRAJ_ROBOT)


def scheme_of(settings: Settings) -> Scheme:
    """The communication scheme of ``settings``' case; a baseline's case (ORCA, which
    drives the robots itself) sends nothing, as case C; any other name is refused."""
    name = settings.case.name
    if name in NAMES:
        return scheme(name)
    if name in CASES:
        return scheme("C")
    raise SettingsError(f"case.name = {name!r} is not allowed: one of {', '.join(CASES)}")


def n_headings(settings: Settings) -> int:
    return round(360.0 / settings.robot.turn_step)


def pack(settings: Settings, n_robots: int = 2) -> np.ndarray:
    """The parameter vector ``p`` for ``settings`` and ``n_robots`` robots."""
    s = settings
    sn = s.sensing
    n_head = n_headings(s)
    tables = [boundary_table(n, sn.sectors_centred, n_head)
              for n in (sn.other_sectors, sn.goal_sectors, sn.wall_sectors)]  # fmt: skip
    tables.append(boundary_table(1, False, n_head))  # boundary 0 of one sector: the heading
    p = np.zeros(N_PARAMS + sum(len(t) for t in tables), dtype=np.float64)
    p[DT] = s.robot.dt
    p[RADIUS] = s.robot.diameter / 2
    p[DIAMETER] = s.robot.diameter
    p[VMIN], p[VMAX], p[VSTEP], p[V0] = (
        s.robot.speed_min,
        s.robot.speed_max,
        s.robot.speed_step,
        s.robot.initial_speed,
    )
    p[NEAR], p[WALL_RANGE] = s.sensing.near_distance, s.sensing.wall_range
    p[FAST], p[GOAL_TOL] = s.sensing.fast_speed, s.sensing.goal_tolerance
    p[ALPHA], p[GAMMA], p[TEMP] = s.learning.alpha, s.learning.gamma, s.learning.temperature
    p[MU_MM] = s.learning.mu / s.learning.distance_unit
    p[R_COLL] = s.learning.collision_reward
    p[N_OTHER], p[N_GOAL] = s.sensing.other_sectors, s.sensing.goal_sectors
    p[N_WALL], p[CENTRED] = s.sensing.wall_sectors, float(s.sensing.sectors_centred)
    sch = scheme_of(s)
    p[MESSAGE] = MESSAGES.index(sch.message)
    p[N_COMM] = sch.message_values
    p[N_ACTIONS] = sch.n_actions
    p[N_ANSWER] = 3 if sch.answer else 1
    p[HEARD_BY] = HEARERS.index(sch.hearers)
    p[HEAR_RANGE] = s.case.hearing_range
    p[RULE] = ADJUSTMENT_RULES.index(s.adjustment.rule)
    p[LIFETIME] = s.case.request_lifetime
    p[MAX_STEPS] = s.run.max_steps
    p[STREAK] = s.run.convergence_streak
    p[STOP_AT_CONV] = float(s.run.stop_at_convergence)
    p[N_HEAD] = n_headings(s)
    p[N_ROBOTS] = n_robots
    p[SHARED] = float(s.learning.shared_table)
    p[PERCEIVE] = PERCEPTIONS.index(s.sensing.perceive)
    p[SPEED_CHANGE] = SPEED_CHANGES.index(s.robot.speed_change)
    p[ANSWER] = REQUEST_ANSWERS.index(s.case.request_answer)
    p[SPEAKER] = SPEAKER_BODIES.index(s.case.speaker_body)
    p[DECIDE] = DECISIONS.index(s.robot.decide)
    p[SELECTION] = SELECTIONS.index(s.learning.selection)
    start = N_PARAMS
    for key, table in zip((B_OTHER, B_GOAL, B_WALL, B_HEAD), tables, strict=True):
        p[key] = start
        p[start : start + len(table)] = table
        start += len(table)
    return p


#: Floats per boundary in the direction tables: bx, by, low parts of bx, by, exact flag.
DIR_STRIDE = 5


def direction(degrees: Fraction) -> tuple[float, float, float, float, float]:
    """A boundary direction for :func:`bodyexp.predicates.side`: at a multiple of 45
    degrees the exact octant vector (components -1, 0, 1; flag 1), else the unit vector
    in double-double (high parts, low parts; flag 0)."""
    if (degrees / 45).denominator == 1:
        bx, by = OCTANTS[int(degrees / 45) % 8]
        return float(bx), float(by), 0.0, 0.0, 1.0
    c, s = cos_sin(degrees)
    ch, sh = float(c), float(s)
    return ch, sh, float(c - Decimal(ch)), float(s - Decimal(sh)), 0.0


def heading_angle(k: int, n_head: int) -> Fraction:
    """The exact angle of heading index ``k``, degrees."""
    return Fraction(360 * k, n_head)


def boundary_table(n: int, centred: bool, n_head: int) -> np.ndarray:
    """Directions of the n sector boundaries in the world frame, for every heading:
    entry ``(h * n + k) * DIR_STRIDE`` is boundary k seen from heading h, at
    ``heading + k * 360/n`` degrees (less half a sector when centred)."""
    off = Fraction(180, n) if centred else Fraction(0)
    out = np.empty(n_head * n * DIR_STRIDE)
    for h in range(n_head):
        for k in range(n):
            e = (h * n + k) * DIR_STRIDE
            out[e : e + DIR_STRIDE] = direction(
                heading_angle(h, n_head) + Fraction(360 * k, n) - off
            )
    return out


def heading_tables(settings: Settings) -> tuple[np.ndarray, np.ndarray]:
    """cos and sin of every heading index (multiples of the turn step), correctly
    rounded: exactly 0 and 1 at multiples of 90 degrees, and cos = sin at 45, so that
    mirror-image headings move mirror-image."""
    n = n_headings(settings)
    c, s = zip(*(cos_sin(heading_angle(k, n)) for k in range(n)), strict=True)
    return np.array([float(v) for v in c]), np.array([float(v) for v in s])


def heading_index(degrees: float, settings: Settings) -> int:
    """Index of a heading given in degrees; it must be a multiple of the turn step."""
    k = degrees / settings.robot.turn_step
    if abs(k - round(k)) > 1e-9:
        from ..config import SettingsError

        raise SettingsError(
            f"initial heading {degrees:g} deg is not a multiple of robot.turn_step "
            f"({settings.robot.turn_step:g})"
        )
    return round(k) % n_headings(settings)


def n_tables(settings: Settings, n_robots: int) -> int:
    """Q-tables of a run: one per robot, or one shared by all."""
    return 1 if settings.learning.shared_table else n_robots


def n_actions(settings: Settings) -> int:
    return scheme_of(settings).n_actions


def state_shape(settings: Settings) -> tuple[int, ...]:
    """Sizes of the state's components: size, other robot, goal, wall, message, speed.
    The message's values are the scheme's (``Scheme.message_values``)."""
    s = settings.sensing
    n_comm = scheme_of(settings).message_values
    return (2, s.other_sectors, s.goal_sectors, s.wall_sectors + 1, n_comm, 2)


def n_states(settings: Settings) -> int:
    return math.prod(state_shape(settings))

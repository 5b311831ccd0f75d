"""Layout of the arrays the compiled code reads: parameters, robots, records.

Settings reach compiled code as one ``float64`` vector ``p`` (never as module
globals, which numba would freeze into its cache). Each robot is a row of a float
array ``rf`` and an int array ``ri``. The names below index those arrays.
"""

from __future__ import annotations

from decimal import Decimal
from fractions import Fraction

import numpy as np

from ..config import (
    ADJUSTMENT_RULES,
    DECISIONS,
    PERCEPTIONS,
    REQUEST_ANSWERS,
    SELECTIONS,
    SPEAKER_BODIES,
    SPEED_CHANGES,
    Settings,
    kernel_settings,
)
from ..registered import DECLARED, playing
from ..schemes import HEARERS, MESSAGES
from ..words import N_MOVES
from ..world.angles import OCTANTS, cos_sin
from ..world.world import MAX_ROBOTS
from .spaces import n_headings, scheme_of

# --- parameter vector p -------------------------------------------------------
#: The slots of p: first every setting the compiled code reads, in the order of the
#: settings' declarations (those declared with ``kernel=True``,
#: :func:`bodyexp.model.declare.setting`; a number as it is, a bool as 0 or 1, a choice
#: as its index), keyed by its dotted name; then the values derived from settings, the
#: scheme and the world, keyed by their names here. ``pack`` fills them; the names below
#: index them.
_DECLARED = kernel_settings()
_DERIVED = (
    "RADIUS",  # robot.diameter / 2
    "MU_MM",  # learning.mu per mm: mu / learning.distance_unit
    "N_COMM",  # values of the message feature (Scheme.message_values)
    "N_CONTENT",  # contents a message may carry: the five moves, or case.symbols symbols
    "SCRAMBLE",  # 1: every message sent carries a random content (an evaluation's ablation)
    "IMPERFECT",  # 1: the channel loses, delays or limits messages, or scrambles them
    "N_ACTIONS",  # the scheme's actions (5, or 10 with speech)
    "MESSAGE",  # what the scheme sends: MESSAGE_REQUEST, MESSAGE_MOVE, MESSAGE_NONE, ..._SYMBOL
    "N_ANSWER",  # values of the answer factor: 3 (none, accepted, refused) or 1
    "HEARD_BY",  # who hears a message: HEAR_ADDRESSEE, HEAR_WITHIN, HEAR_ALL, HEAR_NOBODY
    "N_HEAD",  # headings: 360 / robot.turn_step
    "N_ROBOTS",  # robots of the world
    "B_OTHER", "B_GOAL", "B_WALL", "B_HEAD",  # where each direction table starts in p
)  # fmt: skip
SLOT: dict[str, int] = {key: k for k, (key, _) in enumerate(_DECLARED)}
SLOT.update({name: len(_DECLARED) + k for k, name in enumerate(_DERIVED)})
N_PARAMS = len(SLOT)

DT, DIAMETER = SLOT["robot.dt"], SLOT["robot.diameter"]
VMIN, VMAX, VSTEP = SLOT["robot.speed_min"], SLOT["robot.speed_max"], SLOT["robot.speed_step"]
V0 = SLOT["robot.initial_speed"]
NEAR, WALL_RANGE = SLOT["sensing.near_distance"], SLOT["sensing.wall_range"]
FAST, GOAL_TOL = SLOT["sensing.fast_speed"], SLOT["sensing.goal_tolerance"]
ALPHA, GAMMA, TEMP = SLOT["learning.alpha"], SLOT["learning.gamma"], SLOT["learning.temperature"]
R_COLL = SLOT["learning.collision_reward"]
N_OTHER, N_GOAL = SLOT["sensing.other_sectors"], SLOT["sensing.goal_sectors"]
N_WALL, CENTRED = SLOT["sensing.wall_sectors"], SLOT["sensing.sectors_centred"]
RULE, LIFETIME = SLOT["adjustment.rule"], SLOT["case.request_lifetime"]
MAX_STEPS, STREAK = SLOT["run.max_steps"], SLOT["run.convergence_streak"]
STOP_AT_CONV = SLOT["run.stop_at_convergence"]
#: One Q-table shared by all (1) or one each (0); which other robot a robot perceives
#: (PERCEIVE_NEAREST, PERCEIVE_AHEAD).
SHARED, PERCEIVE = SLOT["learning.shared_table"], SLOT["sensing.perceive"]
#: Readings of the paper (``docs/model.md``): speed changes once or every step
#: (SPEED_ONCE, SPEED_EVERY_STEP), a request answered at each decision or once
#: (ANSWER_EACH, ANSWER_ONCE), the speaker keeps its motion or its last move
#: (SPEAKER_KEEP, SPEAKER_LAST_MOVE).
SPEED_CHANGE, ANSWER = SLOT["robot.speed_change"], SLOT["case.request_answer"]
SPEAKER = SLOT["case.speaker_body"]
#: When a robot decides: on a change of its state (DECIDE_ON_CHANGE) or every cycle.
DECIDE = SLOT["robot.decide"]
#: How a robot draws its own action (SELECT_FLAT, SELECT_MOVE_OR_SPEAK: learning.selection).
SELECTION = SLOT["learning.selection"]
#: How far a message is heard where its scheme's hearers are within a range, mm.
HEAR_RANGE = SLOT["case.hearing_range"]
#: The channel: the probability that a message is lost, the cycles before it is heard, how
#: far it is heard where the scheme sets no range (0: no limit).
LOSS, DELAY, CH_RANGE = SLOT["channel.loss"], SLOT["channel.delay"], SLOT["channel.range"]
N_CONTENT, SCRAMBLE, IMPERFECT = SLOT["N_CONTENT"], SLOT["SCRAMBLE"], SLOT["IMPERFECT"]
RADIUS, MU_MM, N_COMM, N_ACTIONS = SLOT["RADIUS"], SLOT["MU_MM"], SLOT["N_COMM"], SLOT["N_ACTIONS"]
MESSAGE, N_ANSWER, HEARD_BY = SLOT["MESSAGE"], SLOT["N_ANSWER"], SLOT["HEARD_BY"]
N_HEAD, N_ROBOTS = SLOT["N_HEAD"], SLOT["N_ROBOTS"]
B_OTHER, B_GOAL, B_WALL, B_HEAD = SLOT["B_OTHER"], SLOT["B_GOAL"], SLOT["B_WALL"], SLOT["B_HEAD"]


def _indices(choices: tuple[str, ...], *names: str) -> tuple[int, ...]:
    """The slot values of the named choices of a setting (their indices, as ``pack``
    writes them)."""
    return tuple(choices.index(n) for n in names)


SELECT_FLAT, SELECT_MOVE_OR_SPEAK = _indices(SELECTIONS, "flat", "move-or-speak")
PERCEIVE_NEAREST, PERCEIVE_AHEAD = _indices(PERCEPTIONS, "nearest", "nearest-ahead")
SPEED_ONCE, SPEED_EVERY_STEP = _indices(SPEED_CHANGES, "once", "every-step")
ANSWER_EACH, ANSWER_ONCE = _indices(REQUEST_ANSWERS, "each-decision", "once")
SPEAKER_KEEP, SPEAKER_LAST_MOVE = _indices(SPEAKER_BODIES, "keep-motion", "last-move")
DECIDE_ON_CHANGE, DECIDE_EVERY_CYCLE = _indices(DECISIONS, "on-change", "every-cycle")

MESSAGE_REQUEST, MESSAGE_MOVE, MESSAGE_NONE, MESSAGE_SYMBOL = _indices(
    MESSAGES, "request", "move", "none", "symbol")  # fmt: skip
HEAR_ADDRESSEE, HEAR_WITHIN, HEAR_ALL, HEAR_NOBODY = _indices(HEARERS, "addressee", "range",
                                                              "all", "nobody")  # fmt: skip
#: The answer a speaker perceives (``HEARD``): none yet, accepted, refused.
HEARD_NONE, HEARD_ACCEPTED, HEARD_REFUSED = 0, 1, 2
RULE_BOLTZMANN, RULE_GREEDY, RULE_ALWAYS, RULE_NEVER, RULE_JOINT, RULE_BOTH = _indices(
    ADJUSTMENT_RULES, "boltzmann", "greedy", "always", "never", "joint", "both")  # fmt: skip

#: Table 1: moves 0..4; in case A, speech k = 5..9 asks "please do move k - 5"
#: (their names and codes: bodyexp.model.words, imported above).

# --- robot rows ---------------------------------------------------------------
#: rf columns: position, speed (mm/s), distance to goal at the start of the step,
#: distance to the nearest wall point and the exact direction to it, (p - q, r - s)
#: (kept by reset and advance; see bodyexp.model.world.geometry).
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
#: LOST: the robot's standing message was lost by the channel (heard by no robot).
HEAD, ACTIVE, SIGNAL, SIG_AGE, DSTATE, ACTION, TARGET, PERCEIVED, SEEN, SENDER = range(10)
ACCEL, LAST_MOVE, SPOKEN, HEARD = 10, 11, 12, 13
GUESS_OTHER, GUESS_GOAL, GUESS_WALL, LOST, ANSWERED = 14, 15, 16, 17, 18
N_RI = ANSWERED + MAX_ROBOTS

# --- learner rows (one per robot; the SMDP transition in progress) ---------------
#: li columns: state and executed action of the transition, whether one is pending.
L_STATE, L_ACTION, L_PENDING = 0, 1, 2
N_LI = 3
#: lf columns: discounted reward sum since the decision (Eq. 1), gamma^N.
RSUM, GPOW = 0, 1
N_LF = 2

#: The ablations of an evaluation: the learned policy played with every message lost, or
#: with every message's content replaced by a random one.
ABLATIONS = ("dropped", "random")

#: The temperature that stands for 0 in the compiled code: exp((Q - max Q) / T) is then 1
#: for the highest values and 0 for every lower one, so Eq. 3 draws among the best.
GREEDY = 1e-300


def pack(settings: Settings, n_robots: int = 2, *, evaluation: bool = False,
         ablation: str = "") -> np.ndarray:  # fmt: skip
    """The parameter vector ``p`` for ``settings`` and ``n_robots`` robots, each slot
    filled once: a setting's slot from that setting, or from the setting that the run's
    learner reads in its place (``Declared.instead``: the dqn learner's
    ``deep.temperature`` in the slot of ``learning.temperature``). With ``evaluation``,
    the vector of the learned policy's evaluation (``run.evaluation_trials``): no
    learning (alpha 0), the temperature ``run.evaluation_temperature`` (0: greedy), no
    stop at convergence; and an ``ablation`` of it (one of :data:`ABLATIONS`): every
    message ``dropped`` (lost), or ``random`` (its content replaced by a random one)."""
    if ablation not in ("", *ABLATIONS):
        raise ValueError(f"ablation = {ablation!r}: one of {', '.join(ABLATIONS)}")
    s = settings
    sn = s.sensing
    n_head = n_headings(s)
    tables = [boundary_table(n, sn.sectors_centred, n_head)
              for n in (sn.other_sectors, sn.goal_sectors, sn.wall_sectors)]  # fmt: skip
    tables.append(boundary_table(1, False, n_head))  # boundary 0 of one sector: the heading
    p = np.zeros(N_PARAMS + sum(len(t) for t in tables), dtype=np.float64)
    instead = {i.model: i.own for i in DECLARED[playing(s.case.name, s.learning.learner)].instead
               if i.slot}  # fmt: skip
    for key, value in _DECLARED:
        if key in instead:
            section, _, name = instead[key].partition(".")
            p[SLOT[key]] = float(getattr(getattr(s, section), name))
        else:
            p[SLOT[key]] = value(s)
    if evaluation:
        p[ALPHA] = 0.0
        p[TEMP] = s.run.evaluation_temperature or GREEDY
        p[STOP_AT_CONV] = 0.0
    p[RADIUS] = s.robot.diameter / 2
    p[MU_MM] = s.learning.mu / s.learning.distance_unit
    sch = scheme_of(s)
    p[N_COMM] = sch.message_values(s.case.symbols)
    p[N_CONTENT] = s.case.symbols if sch.message == "symbol" else N_MOVES
    if ablation == "dropped":
        p[LOSS] = 1.0
    p[SCRAMBLE] = 1.0 if ablation == "random" else 0.0
    # the paper's perfect channel takes one test per message: none of the channel's own
    imperfect = p[LOSS] > 0 or p[DELAY] > 0 or p[CH_RANGE] > 0 or p[SCRAMBLE] > 0
    p[IMPERFECT] = 1.0 if imperfect else 0.0
    p[N_ACTIONS] = sch.n_actions(s.case.symbols)
    p[MESSAGE] = MESSAGES.index(sch.message)
    p[N_ANSWER] = 3 if sch.answer else 1
    p[HEARD_BY] = HEARERS.index(sch.hearers)
    p[N_HEAD] = n_head
    p[N_ROBOTS] = n_robots
    start = N_PARAMS
    for key, table in zip((B_OTHER, B_GOAL, B_WALL, B_HEAD), tables, strict=True):
        p[key] = start
        p[start : start + len(table)] = table
        start += len(table)
    return p


#: Floats per boundary in the direction tables: bx, by, low parts of bx, by, exact flag.
DIR_STRIDE = 5


def direction(degrees: Fraction) -> tuple[float, float, float, float, float]:
    """A boundary direction for :func:`bodyexp.model.world.predicates.side`: at a multiple of 45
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

"""Settings of the model: typed, frozen, validated, loadable from TOML.

Every field documents its unit and its source: **P** = stated by the paper,
**D** = the project's default where the paper is silent (see ``docs/model.md``).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import itertools
import json
import math
import typing
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from .errors import SettingsError
from .registered import BASELINES
from .registered import NAMES as LEARNER_NAMES
from .schemes import NAMES as SCHEME_NAMES
from .tomlfile import read_toml

#: The paper's worlds (shipped scenarios); any other shipped scenario or a scenario file
#: may be named too (see bodyexp.model.world.scenario).
WORLDS = ("straightway", "crossroad")
#: The learning cases: the communication schemes (bodyexp.model.schemes; the paper's A,
#: B, C first); ORCA is the classical baseline.
LEARNING_CASES = SCHEME_NAMES
CASES = (*LEARNING_CASES, *BASELINES)
ADJUSTMENT_RULES = ("boltzmann", "greedy", "always", "never", "joint", "both")
#: How a robot with speech acts draws its own action: from every action at once (Eq. 3), or
#: first between moving and speaking, then within that group.
SELECTIONS = ("flat", "move-or-speak")
PERCEPTIONS = ("nearest", "nearest-ahead")
SPEED_CHANGES = ("once", "every-step")
#: When a robot decides: when its discrete state changes (an SMDP option lasts until then),
#: or at every decision cycle dt.
DECISIONS = ("on-change", "every-cycle")
REQUEST_ANSWERS = ("each-decision", "once")
SPEAKER_BODIES = ("keep-motion", "last-move")
STEPS_MEASURES = ("streak-mean", "all-steps", "first-goal")
OBSERVATIONS = ("table-2", "rich")

#: Settings (a dotted key, or a whole section) added after results databases of schema 3
#: were written: left out of the settings hash while they hold their defaults, so that a
#: run stored before they existed keeps its identity (and is not computed again).
ADDED_LATER = ("robot.speed_change", "case.request_answer", "case.speaker_body", "orca",
               "robot.decide", "learning.learner", "deep", "learning.selection", "ppo",
               "run.evaluation_trials", "run.evaluation_temperature",
               "case.hearing_range")  # fmt: skip
#: Settings added after runs of one learner were stored, that change what that learner
#: computes at their defaults: part of the hash of that learner's runs even at their
#: defaults (so that its earlier runs are not taken for new ones), left out of the others'
#: as ``ADDED_LATER`` says.
CHANGES_LEARNER = {"deep.temperature": "dqn"}
#: Settings that choose how a stored run is summarised, not what is computed: never
#: part of the settings hash.
ANALYSIS_ONLY = ("run.steps_measure",)


#: Largest length of a map, mm (10 km), and largest speed or body size: beyond them
#: squared distances could overflow.
MAX_LENGTH = 1e7
#: Largest magnitude of a reward-like setting (keeps every Q value finite).
MAX_REWARD = 1e6
#: Largest step limit of a trial, and largest integer setting otherwise.
MAX_STEPS = 10_000_000
MAX_INT = 10**9


def _check(cond: bool, key: str, allowed: str, value: Any) -> None:
    if not cond:
        raise SettingsError(f"{key} = {value!r} is not allowed: {allowed}")


def _num(v: float) -> str:
    return str(int(v)) if float(v).is_integer() and abs(v) < 1e15 else f"{v:g}"


def _within(key: str, value: Any, lo: float, hi: float, *, lo_open: bool = False,
            hi_open: bool = False, unit: str = "") -> None:  # fmt: skip
    """value in the interval (lo, hi], [lo, hi), ... as the flags say."""
    ok = (lo < value if lo_open else lo <= value) and (value < hi if hi_open else value <= hi)
    interval = f"{'(' if lo_open else '['}{_num(lo)}, {_num(hi)}{')' if hi_open else ']'}"
    _check(ok, key, f"a number in {interval}{' ' + unit if unit else ''}", value)


@dataclass(frozen=True)
class WorldSettings:
    """The map the robots move in: a scenario and the parameters it takes."""

    name: str = "straightway"
    """Scenario: 'straightway' or 'crossroad' (P: Fig. 6), another shipped scenario
    (`bodyexp scenario list`), or a scenario file (.toml)."""
    width: float = 1500.0
    """Road width x, mm (P: swept 800..3000 in Sim. 1, 600..3000 in Sim. 2); the
    scenario's parameter `width`."""
    length: float = 3000.0
    """Length of the straightway and side of the crossroad square, mm (P for the
    crossroad; D for the straightway); the scenario's parameter `length`."""
    start_offset: float = 500.0
    """Distance of each start from its end of the road, mm (P); the scenario's
    parameter `offset`."""
    robots: int = 0
    """Number of robots, for a scenario that generates them (2..16); 0 = the scenario's
    own (P: 2 in the paper's worlds)."""

    def validate(self) -> None:
        _check(isinstance(self.name, str) and self.name.strip() != "", "world.name",
               "a scenario name or file", self.name)  # fmt: skip
        _within("world.length", self.length, 0, MAX_LENGTH, lo_open=True, unit="mm")
        _within("world.width", self.width, 0, MAX_LENGTH, lo_open=True, unit="mm")
        _check(
            0 < self.start_offset < self.length / 2,
            "world.start_offset",
            f"between 0 and half the length ({self.length / 2:g} mm)",
            self.start_offset,
        )
        _check(self.robots == 0 or 2 <= self.robots <= 16, "world.robots",
               "0 (the scenario's own) or an integer in [2, 16]", self.robots)  # fmt: skip


@dataclass(frozen=True)
class RobotSettings:
    """Body and motion of each robot."""

    diameter: float = 300.0
    """Disc diameter, mm (P)."""
    speed_min: float = 10.0
    """Minimum speed, mm/s (P)."""
    speed_max: float = 40.0
    """Maximum speed, mm/s (P)."""
    speed_step: float = 2.0
    """Change of speed by actions 1 and 2, mm/s (P: Table 1)."""
    turn_step: float = 45.0
    """Change of direction by actions 3 and 4, degrees (P: Table 1)."""
    initial_speed: float = 40.0
    """Speed at the start of a trial, mm/s (D: the maximum)."""
    dt: float = 1.0
    """Decision cycle, s (P)."""
    speed_change: str = "once"
    """What 'slower' and 'faster' do (D; Table 1 gives -2 and +2 mm/s): 'once' changes
    the speed by speed_step at the decision; 'every-step' accelerates by speed_step at
    every step until the robot's next decision (within the speed limits)."""
    decide: str = "on-change"
    """When a robot decides (D; "dt is cycle time for decision making"): 'on-change' when
    its discrete state differs from its state at its previous decision (an option of the
    SMDP lasts until then); 'every-cycle' at every cycle dt (options of one step)."""

    def validate(self) -> None:
        _check(self.speed_change in SPEED_CHANGES, "robot.speed_change",
               f"one of {', '.join(SPEED_CHANGES)}", self.speed_change)  # fmt: skip
        _check(self.decide in DECISIONS, "robot.decide", f"one of {', '.join(DECISIONS)}",
               self.decide)  # fmt: skip
        _within("robot.diameter", self.diameter, 0, MAX_LENGTH, lo_open=True, unit="mm")
        _within("robot.speed_min", self.speed_min, 0, MAX_LENGTH, lo_open=True, unit="mm/s")
        _within("robot.speed_max", self.speed_max, self.speed_min, MAX_LENGTH,
                unit="mm/s (>= robot.speed_min)")  # fmt: skip
        _within("robot.speed_step", self.speed_step, 0, MAX_LENGTH, lo_open=True, unit="mm/s")
        _within("robot.turn_step", self.turn_step, 1, 360, unit="degrees")
        n = 360.0 / self.turn_step
        _check(
            abs(n - round(n)) < 1e-9,
            "robot.turn_step",
            "a divisor of 360 degrees (e.g. 45, 30, 90)",
            self.turn_step,
        )
        _check(
            self.speed_min <= self.initial_speed <= self.speed_max,
            "robot.initial_speed",
            f"within [{self.speed_min:g}, {self.speed_max:g}] mm/s",
            self.initial_speed,
        )
        _within("robot.dt", self.dt, 0, 3600, lo_open=True, unit="s")
        _check(
            self.speed_max * self.dt <= MAX_LENGTH,
            "robot.dt",
            f"a cycle in which a robot moves at most {MAX_LENGTH:g} mm",
            self.dt,
        )


@dataclass(frozen=True)
class SensingSettings:
    """The discrete state of Table 2 and its thresholds."""

    near_distance: float = 1000.0
    """The other robot looks 'large' when the centre distance is below this, mm (D)."""
    other_sectors: int = 6
    """Sectors for the direction of the other robot (P: 6)."""
    goal_sectors: int = 6
    """Sectors for the direction of the goal (P: 6)."""
    wall_sectors: int = 4
    """Sectors for the direction of the nearest wall; one more value means none (P: 4+1)."""
    sectors_centred: bool = True
    """Sector 0 is centred on the heading (D); False: sector 0 starts at the heading."""
    wall_range: float = 500.0
    """Walls and boundary are sensed within this distance of the centre, mm (D)."""
    fast_speed: float = 25.0
    """Own speed counts as 'fast' at or above this, mm/s (D)."""
    goal_tolerance: float = 150.0
    """A goal is reached when the centre is within this distance of it, mm (D)."""
    perceive: str = "nearest"
    """With more than two robots, the "other robot" of Table 2: 'nearest' (D), or
    'nearest-ahead' (the nearest one less than 90 degrees off the heading; the nearest
    one when none is)."""

    def validate(self) -> None:
        for key in ("other_sectors", "goal_sectors", "wall_sectors"):
            v = getattr(self, key)
            _check(isinstance(v, int) and 1 <= v <= 360, f"sensing.{key}", "an integer 1..360", v)
        _within("sensing.near_distance", self.near_distance, 0, MAX_LENGTH, lo_open=True,
                unit="mm")  # fmt: skip
        _within("sensing.wall_range", self.wall_range, 0, MAX_LENGTH, unit="mm")
        _within("sensing.fast_speed", self.fast_speed, 0, MAX_LENGTH, unit="mm/s")
        _within("sensing.goal_tolerance", self.goal_tolerance, 0, MAX_LENGTH, lo_open=True,
                unit="mm")  # fmt: skip
        _check(self.perceive in PERCEPTIONS, "sensing.perceive",
               f"one of {', '.join(PERCEPTIONS)}", self.perceive)  # fmt: skip


@dataclass(frozen=True)
class LearningSettings:
    """SMDP Q-learning (Eq. 1-2), Boltzmann selection (Eq. 3) and reward (Eq. 4)."""

    alpha: float = 0.04
    """Learning rate, in (0, 1] (P)."""
    gamma: float = 0.9
    """Discount factor, in [0, 1] (P)."""
    temperature: float = 0.2
    """Boltzmann temperature T, > 0 (P)."""
    mu: float = 0.1
    """Weight of the progress reward per distance unit (P)."""
    distance_unit: float = 10.0
    """Length of the reward's distance unit, mm (D: 10 = progress measured in cm; 1 = mm,
    1000 = m). See docs/sensitivity.md for why cm."""
    collision_reward: float = -5.0
    """Reward of a robot that collides with the other robot or a wall (P)."""
    q_init: float = 0.0
    """Initial value of every Q-table entry (D)."""
    shared_table: bool = False
    """One Q-table shared by all robots instead of one each (D: one each, P for two
    robots)."""
    learner: str = "q-table"
    """Which learner plays the communication cases (bodyexp.model.learners): 'q-table'
    the paper's SMDP Q-learning with a table per robot (P); 'dqn' SMDP Q-learning with one
    Q-network shared by the robots (deep.*; the extra bodyexp[deep]). The ORCA baseline is
    its case, 'ORCA', and takes no learner."""
    selection: str = "flat"
    """How a robot with speech acts draws its own (selfish) action: 'flat', Eq. 3 over its
    moves and speech acts at once (D); 'move-or-speak', first between moving and speaking
    (Boltzmann over the best Q-value of each group), then Eq. 3 within the chosen group
    (D: a reading of "the Q value from RL is used for two-step action selection")."""

    def validate(self) -> None:
        _check(self.learner in LEARNER_NAMES, "learning.learner",
               f"one of {', '.join(LEARNER_NAMES)}", self.learner)  # fmt: skip
        _check(self.selection in SELECTIONS, "learning.selection",
               f"one of {', '.join(SELECTIONS)}", self.selection)  # fmt: skip
        _within("learning.alpha", self.alpha, 0, 1, lo_open=True)
        _within("learning.gamma", self.gamma, 0, 1)
        _within("learning.temperature", self.temperature, 0, MAX_REWARD, lo_open=True)
        _within("learning.mu", self.mu, -MAX_REWARD, MAX_REWARD)
        _within("learning.distance_unit", self.distance_unit, 1e-6, MAX_LENGTH, unit="mm")
        _within("learning.collision_reward", self.collision_reward, -MAX_REWARD, MAX_REWARD)
        _within("learning.q_init", self.q_init, -MAX_REWARD, MAX_REWARD)


@dataclass(frozen=True)
class AdjustmentSettings:
    """The action adjustment function of case A (D: the paper's Fig. 4/5 are missing)."""

    rule: str = "boltzmann"
    """How a robot answers a request: 'boltzmann' (Boltzmann over the selfish and the
    requested action, D), 'greedy' (accept iff Q(s, request) >= Q(s, selfish)),
    'always' (obey every request), 'never' (ignore every request), 'joint' (a request
    carries the speaker's Q-value of it, which the receiver adds to its own value of the
    requested move before the Boltzmann choice: the two robots' joint value, D), 'both'
    (Sec. 4's "accept requests only when the situations of both robots seem to improve":
    accepted iff the receiver's Q of the requested move is not below its selfish
    action's and the speaker's Q of its request, which the request carries, is not
    below its best move's; 'seem to improve' read as by the robots' own values, D)."""

    def validate(self) -> None:
        _check(
            self.rule in ADJUSTMENT_RULES,
            "adjustment.rule",
            f"one of {', '.join(ADJUSTMENT_RULES)}",
            self.rule,
        )


@dataclass(frozen=True)
class CaseSettings:
    """Which of the paper's three cases, and how long a message stands."""

    name: str = "A"
    """'A' requests (speech actions), 'B' own move broadcast as information, 'C' no
    communication (P: Sec. 5.1); 'ORCA' the classical baseline, no learning (see
    orca.*; needs the extra bodyexp[orca])."""
    request_lifetime: int = 0
    """Steps a request (case A) or broadcast (case B) stays visible; 0 = until the
    sender's next decision (D)."""
    request_answer: str = "each-decision"
    """How a request is answered (case A, D): 'each-decision' offers a standing request
    at every decision of its receiver (it can be obeyed several times); 'once' lets the
    receiver answer it at one decision (obeyed or refused), after which that request is
    gone for it (a new speech act of the sender is a new request)."""
    speaker_body: str = "keep-motion"
    """What the speaker's body does at a speech decision (case A, D): 'keep-motion' keeps
    its speed and heading; 'last-move' executes its latest move (Table 1) again."""
    hearing_range: float = 1000.0
    """How far a message is heard, mm, for a scheme whose messages every robot within a
    range hears (``hearers = "range"``, case E): a robot hears a standing message while
    it is at most this far from the speaker (D: `sensing.near_distance`, the distance
    at which another robot is perceived as near)."""

    def validate(self) -> None:
        _check(self.name in CASES, "case.name", f"one of {', '.join(CASES)}", self.name)
        _within("case.hearing_range", self.hearing_range, 0, MAX_LENGTH, unit="mm")
        _check(self.request_answer in REQUEST_ANSWERS, "case.request_answer",
               f"one of {', '.join(REQUEST_ANSWERS)}", self.request_answer)  # fmt: skip
        _check(self.speaker_body in SPEAKER_BODIES, "case.speaker_body",
               f"one of {', '.join(SPEAKER_BODIES)}", self.speaker_body)  # fmt: skip
        _check(
            0 <= self.request_lifetime <= MAX_STEPS,
            "case.request_lifetime",
            f"an integer in [0, {MAX_STEPS}] steps (0 = until the sender's next decision)",
            self.request_lifetime,
        )


@dataclass(frozen=True)
class OrcaSettings:
    """The ORCA baseline (case 'ORCA'; D throughout: the paper has no baseline)."""

    neighbor_distance: float = 1500.0
    """Other robots within this distance are taken into account, mm (D)."""
    max_neighbors: int = 10
    """At most this many other robots are taken into account (D)."""
    time_horizon: float = 10.0
    """Velocities are kept free of collisions with other robots for this long, s (D)."""
    time_horizon_obstacles: float = 5.0
    """Velocities are kept free of collisions with walls for this long, s (D)."""
    margin: float = 5.0
    """Added to the radius in ORCA's planning (not in bodyexp's collision test), mm (D)."""
    perturbation: float = 0.5
    """Largest random change of a preferred velocity per step (from the run's seed),
    mm/s; breaks perfect symmetry (D)."""

    def validate(self) -> None:
        _within("orca.neighbor_distance", self.neighbor_distance, 0, MAX_LENGTH,
                lo_open=True, unit="mm")  # fmt: skip
        _check(1 <= self.max_neighbors <= 1000, "orca.max_neighbors", "an integer in [1, 1000]",
               self.max_neighbors)  # fmt: skip
        _within("orca.time_horizon", self.time_horizon, 0, 3600, lo_open=True, unit="s")
        _within("orca.time_horizon_obstacles", self.time_horizon_obstacles, 0, 3600,
                lo_open=True, unit="s")  # fmt: skip
        _within("orca.margin", self.margin, 0, MAX_LENGTH, unit="mm")
        _within("orca.perturbation", self.perturbation, 0, MAX_LENGTH, unit="mm/s")


@dataclass(frozen=True)
class DeepSettings:
    """The deep learner (``learning.learner = "dqn"``; D throughout: not in the paper)."""

    worlds: int = 32
    """Worlds trained on at once (a batched world); trials are counted as they end. (D)"""
    hidden: int = 64
    """Units of each of the Q-network's two hidden layers. (D)"""
    lr: float = 1e-3
    """Adam's learning rate. (D)"""
    batch: int = 128
    """Transitions per gradient step (drawn from the replay buffer). (D)"""
    replay: int = 50_000
    """Transitions the replay buffer keeps (the oldest are dropped). (D)"""
    train_every: int = 4
    """Steps of the batched world between gradient steps. (D)"""
    target_every: int = 250
    """Gradient steps between copies of the network into the target network. (D)"""
    warmup: int = 1000
    """Transitions stored before the first gradient step. (D)"""
    device: str = "cpu"
    """Where the network trains: 'cpu', or 'cuda' where a CUDA device is present. (D)"""
    observation: str = "table-2"
    """The network's input: 'table-2', Table 2's state one-hot per component (D: the
    paper's state); 'rich', that and, in the robot's frame, the vector to its goal, its
    speed, the nearest deep.neighbours robots (vector and relative velocity) and the
    nearest points of the deep.walls nearest walls (bodyexp.model.loop.features). (D)"""
    neighbours: int = 2
    """Other robots in a rich observation, nearest first. (D)"""
    walls: int = 2
    """Walls in a rich observation, nearest first. (D)"""
    double: bool = False
    """Double DQN: the target's next action chosen by the network, valued by the target
    network (Eq. 2's max otherwise). (D)"""
    temperature: float = 0.02
    """Boltzmann temperature of the network's selection and action adjustment while it
    learns, > 0. (D: the paper's T = 0.2 is a table's, whose values grow from 0 and
    part early; the network's values are near their true level from the first updates,
    where most actions differ by a tenth or two, so that at T = 0.2 it explores almost
    at random: docs/deep.md.)"""

    def validate(self) -> None:
        for key, v, lo, hi in (("worlds", self.worlds, 1, 100_000),
                               ("hidden", self.hidden, 1, 4096),
                               ("batch", self.batch, 1, 1_000_000),
                               ("replay", self.replay, 1, 100_000_000),
                               ("train_every", self.train_every, 1, 1_000_000),
                               ("target_every", self.target_every, 1, 100_000_000),
                               ("warmup", self.warmup, 0, 100_000_000),
                               ("neighbours", self.neighbours, 0, 64),
                               ("walls", self.walls, 0, 64)):  # fmt: skip
            _check(lo <= v <= hi, f"deep.{key}", f"an integer in [{lo}, {hi}]", v)
        _within("deep.lr", self.lr, 0, 1, lo_open=True)
        _within("deep.temperature", self.temperature, 0, MAX_REWARD, lo_open=True)
        _check(self.device in ("cpu", "cuda"), "deep.device", "one of cpu, cuda", self.device)
        _check(self.observation in OBSERVATIONS, "deep.observation",
               f"one of {', '.join(OBSERVATIONS)}", self.observation)  # fmt: skip


#: Critics of the policy-gradient learner: each robot's value of its own observation
#: (IPPO), or of every robot's (MAPPO).
CRITICS = ("local", "central")


@dataclass(frozen=True)
class PolicySettings:
    """The policy-gradient learner (``learning.learner = "ppo"``; D throughout: not in
    the paper): TorchRL's PPO losses on the batched world's decision epochs."""

    worlds: int = 64
    """Worlds trained on at once; trials are counted as they end. (D)"""
    horizon: int = 16
    """Decision epochs of every world collected between updates. (D)"""
    passes: int = 4
    """Passes of PPO over each collected batch. (D)"""
    minibatch: int = 1024
    """Robot decisions per gradient step. (D)"""
    lr: float = 3e-4
    """Adam's learning rate. (D)"""
    hidden: int = 64
    """Units of each of the two hidden layers of the policy and of the critic. (D)"""
    clip: float = 0.2
    """PPO's clipping of the probability ratio. (D)"""
    entropy: float = 0.01
    """Weight of the policy's entropy in the loss. (D)"""
    lmbda: float = 0.95
    """GAE's lambda; its discount per epoch is gamma to the power of the epoch's cycles
    (learning.gamma, P). (D)"""
    critic: str = "local"
    """'local': each robot's value of its own observation (IPPO); 'central': of every
    robot's observation, its own first (MAPPO). (D)"""
    device: str = "cpu"
    """Where the networks train: 'cpu', or 'cuda' where a CUDA device is present. (D)"""

    def validate(self) -> None:
        for key, v, lo, hi in (("worlds", self.worlds, 1, 100_000),
                               ("horizon", self.horizon, 1, 100_000),
                               ("passes", self.passes, 1, 1000),
                               ("minibatch", self.minibatch, 1, 10_000_000),
                               ("hidden", self.hidden, 1, 4096)):  # fmt: skip
            _check(lo <= v <= hi, f"ppo.{key}", f"an integer in [{lo}, {hi}]", v)
        _within("ppo.lr", self.lr, 0, 1, lo_open=True)
        _within("ppo.clip", self.clip, 0, 1, lo_open=True)
        _within("ppo.entropy", self.entropy, 0, MAX_REWARD)
        _within("ppo.lmbda", self.lmbda, 0, 1)
        _check(self.critic in CRITICS, "ppo.critic", f"one of {', '.join(CRITICS)}", self.critic)
        _check(self.device in ("cpu", "cuda"), "ppo.device", "one of cpu, cuda", self.device)


@dataclass(frozen=True)
class RunSettings:
    """One learning run: trial budget and convergence."""

    trials: int = 30000
    """Trial budget (P: 30,000 in Sim. 1, 100,000 in Sim. 2)."""
    max_steps: int = 3000
    """A trial ends at this step (P)."""
    convergence_streak: int = 100
    """Convergence = this many trials in a row where both robots reach their goals (P)."""
    stop_at_convergence: bool = True
    """Stop the run at convergence (D); False runs the whole budget."""
    steps_measure: str = "streak-mean"
    """What Fig. 8's "number of steps" of a converged run is (D; a reading, not part of
    the run): 'streak-mean' the mean trial length over the converged streak; 'all-steps'
    every environment step of every trial until convergence; 'first-goal' the steps of
    the run's first trial in which every robot reached its goal. Not in the settings
    hash: a stored run has them all."""
    evaluation_trials: int = 0
    """Trials the learned Q-values are played after learning, with no learning (alpha 0)
    and the choices of ``run.evaluation_temperature``: the share of them in which every
    robot reached its goal is the run's success rate (D: not in the paper, whose
    convergence test judges the learning policy; 0 = no evaluation). ORCA, which does not
    learn, takes none: its run is its evaluation."""
    evaluation_temperature: float = 0.0
    """Boltzmann temperature of the evaluation's selection and action adjustment; 0 = the
    greedy policy: the action of the highest Q-value, ties broken at random, and a request
    answered by adjustment.rule at that temperature ('boltzmann': obeyed when its value is
    the higher) (D)."""

    def validate(self) -> None:
        _check(self.steps_measure in STEPS_MEASURES, "run.steps_measure",
               f"one of {', '.join(STEPS_MEASURES)}", self.steps_measure)  # fmt: skip
        _check(1 <= self.trials <= MAX_INT, "run.trials", f"an integer in [1, {MAX_INT}]",
               self.trials)  # fmt: skip
        _check(1 <= self.max_steps <= MAX_STEPS, "run.max_steps",
               f"an integer in [1, {MAX_STEPS}]", self.max_steps)  # fmt: skip
        _check(0 <= self.evaluation_trials <= MAX_INT, "run.evaluation_trials",
               f"an integer in [0, {MAX_INT}] (0 = no evaluation)",
               self.evaluation_trials)  # fmt: skip
        _within("run.evaluation_temperature", self.evaluation_temperature, 0, MAX_REWARD)
        _check(
            1 <= self.convergence_streak <= MAX_INT,
            "run.convergence_streak",
            f"an integer in [1, {MAX_INT}]",
            self.convergence_streak,
        )


@dataclass(frozen=True)
class Settings:
    """Every setting of one learning run."""

    world: WorldSettings = field(default_factory=WorldSettings)
    robot: RobotSettings = field(default_factory=RobotSettings)
    sensing: SensingSettings = field(default_factory=SensingSettings)
    learning: LearningSettings = field(default_factory=LearningSettings)
    adjustment: AdjustmentSettings = field(default_factory=AdjustmentSettings)
    case: CaseSettings = field(default_factory=CaseSettings)
    run: RunSettings = field(default_factory=RunSettings)
    orca: OrcaSettings = field(default_factory=OrcaSettings)
    deep: DeepSettings = field(default_factory=DeepSettings)
    ppo: PolicySettings = field(default_factory=PolicySettings)

    def validate(self, world: bool = True) -> Settings:
        """Check every section and (``world``) the geometry of the scenario; return self,
        or raise SettingsError."""
        for f in fields(self):
            section = getattr(self, f.name)
            if not isinstance(section, SECTIONS[f.name]):
                raise TypeError(
                    f"Settings.{f.name} must be a {SECTIONS[f.name].__name__}, not "
                    f"{type(section).__name__}"
                )
            for name, typ in _field_types(type(section)).items():
                _coerce(f"{f.name}.{name}", typ, getattr(section, name))
            section.validate()
        if world:
            self.build_world()  # the scenario with these parameters: refused here if unusable
        return self

    def build_world(self):
        """The world of ``world.name`` with these settings' parameters (checked)."""
        from .world.scenario import build

        ws = self.world
        return build(ws.name, {"width": ws.width, "length": ws.length,
                               "offset": ws.start_offset, "robots": ws.robots or None},
                     self.robot.diameter, self.robot.turn_step)  # fmt: skip

    def to_dict(self) -> dict[str, dict[str, Any]]:
        # every setting is a bool, int, float or str (immutable): no deep copy is needed
        return {f.name: {g.name: getattr(section, g.name) for g in fields(section)}
                for f in fields(self) for section in (getattr(self, f.name),)}  # fmt: skip

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))

    @functools.cached_property
    def hash(self) -> str:
        """A stable 16-hex-digit hash of every setting and of the scenario's text (but
        those of ``ANALYSIS_ONLY``, and those of ``ADDED_LATER`` at their defaults, as
        :meth:`hashed` gives them); computed once per value (its scenario is read once
        per process)."""
        from .world.scenario import digest

        return self.hash_with(digest(self.world.name))

    def hash_with(self, scenario_digest: str) -> str:
        """The hash of these settings in a scenario of the given digest (the stored
        scenario's text, :func:`bodyexp.model.world.scenario.text_digest`, rather than the
        file of that name here)."""
        text = json.dumps(self.hashed(), sort_keys=True, separators=(",", ":"))
        text += scenario_digest
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def hashed(self) -> dict:
        """The settings the hash is taken of: all but those of ``ANALYSIS_ONLY``, and
        but those of ``ADDED_LATER`` at their defaults unless ``CHANGES_LEARNER`` names
        them for this run's learner."""
        d = self.to_dict()
        for key in ANALYSIS_ONLY:
            section, _, name = key.partition(".")
            del d[section][name]
        default = _defaults_dict()
        learner = self.learning.learner
        for key in ADDED_LATER:
            section, _, name = key.partition(".")
            for k in [name] if name else list(d[section]):
                if CHANGES_LEARNER.get(f"{section}.{k}") == learner:
                    continue
                if d[section][k] == default[section][k]:
                    del d[section][k]
            if not d[section]:
                del d[section]
        return d

    def replace(self, **changes: Any) -> Settings:
        """A copy with dotted keys changed, e.g. ``replace(**{"world.width": 900})``."""
        return from_dict(changes, base=self)


SECTIONS: dict[str, type] = {f.name: f.default_factory for f in fields(Settings)}  # type: ignore[misc]
#: The defaults, for the settings hash.
_DEFAULTS = Settings()


@functools.cache
def _defaults_dict() -> dict[str, dict[str, Any]]:
    return _DEFAULTS.to_dict()


@functools.cache
def _field_types(cls: type) -> dict[str, type]:
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in fields(cls)}


def _coerce(key: str, typ: type, value: Any) -> Any:
    """Coerce a TOML/CLI/Python value to the field's type, or raise SettingsError.

    Numbers must be finite; integers fit in 64 bits; numpy scalars count as numbers.
    """
    if isinstance(value, (dict, list, tuple, set)):
        kind = {bool: "true or false", int: "an integer", float: "a number", str: "a string"}
        raise SettingsError(
            f"{key} = {value!r} is not allowed: {kind.get(typ, typ.__name__)}, not a "
            f"{'table' if isinstance(value, dict) else 'list'}"
        )
    if hasattr(value, "dtype") and hasattr(value, "item") and getattr(value, "ndim", 1) == 0:
        value = value.item()  # a numpy scalar: its Python value
    if isinstance(value, str) and typ is not str:
        text = value.strip()
        if typ is bool:
            low = text.lower()
            if low in ("true", "1", "yes", "on"):
                return True
            if low in ("false", "0", "no", "off"):
                return False
            raise SettingsError(f"{key} = {value!r} is not allowed: true or false")
        try:
            value = int(text) if typ is int else float(text)
        except ValueError:
            kind = "an integer" if typ is int else "a number"
            raise SettingsError(f"{key} = {value!r} is not allowed: {kind}") from None
    if typ is bool:
        if not isinstance(value, bool):
            raise SettingsError(f"{key} = {value!r} is not allowed: true or false")
        return value
    if typ is int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and math.isfinite(value) and value.is_integer():
                value = int(value)
            else:
                raise SettingsError(f"{key} = {value!r} is not allowed: an integer")
        if not -(2**63) <= value < 2**63:
            raise SettingsError(f"{key} = {value!r} is not allowed: an integer of 64 bits")
        return value
    if typ is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SettingsError(f"{key} = {value!r} is not allowed: a number")
        try:
            value = float(value)
        except OverflowError:
            value = math.inf
        if not math.isfinite(value):
            raise SettingsError(f"{key} = {value!r} is not allowed: a finite number")
        return value
    if typ is str:
        if not isinstance(value, str):
            raise SettingsError(f"{key} = {value!r} is not allowed: a string")
        return value
    raise SettingsError(f"{key}: unsupported type {typ}")  # pragma: no cover


def flatten(data: dict[str, Any]) -> dict[str, Any]:
    """Accept nested sections ({'world': {'width': 9}}) and dotted keys alike.

    Only a section is a table; a table given for a setting stays a value (and is then
    refused as the wrong shape, not silently dropped).
    """
    if not isinstance(data, dict):
        raise SettingsError(f"settings must be a table of sections, not {type(data).__name__}")
    flat: dict[str, Any] = {}
    for key, value in data.items():
        if not isinstance(key, str):
            raise SettingsError(f"setting names are strings, not {key!r}")
        if isinstance(value, dict) and "." not in key and key in SECTIONS:
            for sub, v in value.items():
                flat[f"{key}.{sub}"] = v
        else:
            flat[key] = value
    return flat


def from_dict(data: dict[str, Any], base: Settings | None = None,
              world: bool = True) -> Settings:  # fmt: skip
    """Settings from nested or dotted keys over ``base``; validated (the scenario's world
    too, unless not ``world``: settings read from a database, whose scenario file may be
    elsewhere).

    Raises:
        SettingsError: an unknown key or a bad value, named in the message.
    """
    base = base or Settings()
    changes: dict[str, dict[str, Any]] = {}
    for key, value in flatten(data).items():
        section, _, name = key.partition(".")
        if section not in SECTIONS:
            raise SettingsError(f"unknown setting {key!r}: sections are {', '.join(SECTIONS)}")
        types = _field_types(SECTIONS[section])
        if name not in types:
            raise SettingsError(f"unknown setting {key!r}: {section}.* has {', '.join(types)}")
        changes.setdefault(section, {})[name] = _coerce(key, types[name], value)
    new = {s: dataclasses.replace(getattr(base, s), **changes.get(s, {})) for s in SECTIONS}
    return Settings(**new).validate(world)


def load_toml(path: str | Path, base: Settings | None = None) -> Settings:
    """Settings from a TOML file with sections [world], [robot], ... over ``base``."""
    return from_dict(read_toml(path), base)


def parse_assignment(text: str) -> tuple[str, str]:
    """'section.key=value' -> (key, value)."""
    key, sep, value = text.partition("=")
    if not sep or "." not in key:
        raise SettingsError(f"--set {text!r}: expected SECTION.KEY=VALUE, e.g. learning.alpha=0.05")
    return key.strip(), value.strip()


def flat_dict(settings: Settings | dict[str, Any]) -> dict[str, Any]:
    """Every setting as a dotted key (``world.width``) and its value."""
    d = settings.to_dict() if isinstance(settings, Settings) else settings
    return {f"{sec}.{k}": v for sec, values in d.items() for k, v in values.items()}


def non_defaults(settings: Settings | dict[str, Any], skip: tuple[str, ...] = ()
                 ) -> dict[str, Any]:  # fmt: skip
    """The settings that differ from the defaults (dotted keys), but those in ``skip``."""
    default = flat_dict(Settings())
    return {k: v for k, v in flat_dict(settings).items()
            if k not in skip and default.get(k) != v}  # fmt: skip


def describe() -> list[tuple[str, str, Any, str]]:
    """(key, type, default, doc) for every setting, from the dataclass docstrings."""
    import ast
    import inspect

    rows = []
    for section, cls in SECTIONS.items():
        docs: dict[str, str] = {}
        tree = ast.parse(inspect.getsource(cls))
        body = tree.body[0].body  # type: ignore[attr-defined]
        for node, nxt in itertools.pairwise(body):
            if (
                isinstance(node, ast.AnnAssign)
                and isinstance(nxt, ast.Expr)
                and isinstance(nxt.value, ast.Constant)
            ):
                docs[node.target.id] = " ".join(str(nxt.value.value).split())  # type: ignore[attr-defined]
        inst = cls()
        for name, typ in _field_types(cls).items():
            default = getattr(inst, name)
            rows.append((f"{section}.{name}", typ.__name__, default, docs.get(name, "")))
    return rows

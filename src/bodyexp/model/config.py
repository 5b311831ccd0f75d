"""Settings of the model: typed, frozen, validated, loadable from TOML.

Every field documents its unit and its source: **P** = stated by the paper,
**D** = the project's default where the paper is silent (see ``docs/model.md``).
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import json
import math
import textwrap
import typing
import weakref
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from . import keys as _keys
from . import readers as _readers
from .declare import (
    MAX_INT,
    MAX_LENGTH,
    MAX_REWARD,
    MAX_STEPS,
    Section,
    _check,
    _declared,
    _within,
    setting,
)
from .errors import SettingsError
from .registered import BASELINES
from .registered import NAMES as LEARNER_NAMES
from .registered import SECTIONS as LEARNER_SECTIONS
from .schemes import NAMES as SCHEME_NAMES
from .schemes.base import MAX_SYMBOLS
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

#: Settings that choose how a stored run is summarised, not what is computed (declared
#: ``by = "analysis"``): never part of a run's key.
ANALYSIS_ONLY = ("run.steps_measure",)


def kernel_settings(cls: type | None = None) -> tuple[tuple[str, Callable[[Any], float]], ...]:
    """The settings the compiled code reads (of :class:`Settings`, or of ``cls``), in the
    order of their declarations: each dotted key and how its value becomes a float of the
    parameter vector (a number as it is, a bool as 0 or 1, a choice as its index among the
    choices)."""
    out = []
    for sec in fields(cls or Settings):
        for f in fields(sec.default_factory):
            if not f.metadata.get("kernel"):
                continue
            choices = f.metadata["choices"]

            def value(s, sec=sec.name, name=f.name, choices=choices):
                v = getattr(getattr(s, sec), name)
                return float(choices.index(v) if choices is not None else v)

            out.append((f"{sec.name}.{f.name}", value))
    return tuple(out)


@dataclass(frozen=True)
class WorldSettings(Section):
    """The map the robots move in: a scenario and the parameters it takes."""

    name: str = "straightway"
    """Scenario: 'straightway' or 'crossroad' (P: Fig. 6), another shipped scenario
    (`bodyexp scenario list`), or a scenario file (.toml)."""
    width: float = setting(1500.0, lo=0, hi=MAX_LENGTH, lo_open=True, unit="mm")
    """Road width x, mm (P: swept 800..3000 in Sim. 1, 600..3000 in Sim. 2); the
    scenario's parameter `width`."""
    length: float = setting(3000.0, lo=0, hi=MAX_LENGTH, lo_open=True, unit="mm")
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
        _check(
            0 < self.start_offset < self.length / 2,
            "world.start_offset",
            f"between 0 and half the length ({self.length / 2:g} mm)",
            self.start_offset,
        )
        _check(self.robots == 0 or 2 <= self.robots <= 16, "world.robots",
               "0 (the scenario's own) or an integer in [2, 16]", self.robots)  # fmt: skip


@dataclass(frozen=True)
class RobotSettings(Section):
    """Body and motion of each robot."""

    diameter: float = setting(300.0, lo=0, hi=MAX_LENGTH, lo_open=True, unit="mm", kernel=True)
    """Disc diameter, mm (P)."""
    speed_min: float = setting(
        10.0, lo=0, hi=MAX_LENGTH, lo_open=True, unit="mm/s", kernel=True, by="learners"
    )
    """Minimum speed, mm/s (P)."""
    speed_max: float = setting(40.0, kernel=True)
    """Maximum speed, mm/s (P)."""
    speed_step: float = setting(
        2.0, lo=0, hi=MAX_LENGTH, lo_open=True, unit="mm/s", kernel=True, by="learners"
    )
    """Change of speed by actions 1 and 2, mm/s (P: Table 1)."""
    turn_step: float = setting(45.0, lo=1, hi=360, unit="degrees")
    """Change of direction by actions 3 and 4, degrees (P: Table 1)."""
    initial_speed: float = setting(40.0, kernel=True, by="learners")
    """Speed at the start of a trial, mm/s (D: the maximum)."""
    dt: float = setting(1.0, lo=0, hi=3600, lo_open=True, unit="s", kernel=True)
    """Decision cycle, s (P)."""
    speed_change: str = setting("once", choices=SPEED_CHANGES, kernel=True, by="learners")
    """What 'slower' and 'faster' do (D; Table 1 gives -2 and +2 mm/s): 'once' changes
    the speed by speed_step at the decision; 'every-step' accelerates by speed_step at
    every step until the robot's next decision (within the speed limits)."""
    decide: str = setting("on-change", choices=DECISIONS, kernel=True, by="learners")
    """When a robot decides (D; "dt is cycle time for decision making"): 'on-change' when
    its discrete state differs from its state at its previous decision (an option of the
    SMDP lasts until then); 'every-cycle' at every cycle dt (options of one step)."""

    def validate(self) -> None:
        _within("robot.speed_max", self.speed_max, self.speed_min, MAX_LENGTH,
                unit="mm/s (>= robot.speed_min)")  # fmt: skip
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
        _check(
            self.speed_max * self.dt <= MAX_LENGTH,
            "robot.dt",
            f"a cycle in which a robot moves at most {MAX_LENGTH:g} mm",
            self.dt,
        )


@dataclass(frozen=True)
class SensingSettings(Section):
    """The discrete state of Table 2 and its thresholds."""

    near_distance: float = setting(
        1000.0, lo=0, hi=MAX_LENGTH, lo_open=True, unit="mm", kernel=True, by="learners"
    )
    """The other robot looks 'large' when the centre distance is below this, mm (D)."""
    other_sectors: int = setting(6, lo=1, hi=360, kernel=True, by="learners")
    """Sectors for the direction of the other robot (P: 6)."""
    goal_sectors: int = setting(6, lo=1, hi=360, kernel=True, by="learners")
    """Sectors for the direction of the goal (P: 6)."""
    wall_sectors: int = setting(4, lo=1, hi=360, kernel=True, by="learners")
    """Sectors for the direction of the nearest wall; one more value means none (P: 4+1)."""
    sectors_centred: bool = setting(True, kernel=True, by="learners")
    """Sector 0 is centred on the heading (D); False: sector 0 starts at the heading."""
    wall_range: float = setting(500.0, lo=0, hi=MAX_LENGTH, unit="mm", kernel=True, by="learners")
    """Walls and boundary are sensed within this distance of the centre, mm (D)."""
    fast_speed: float = setting(25.0, lo=0, hi=MAX_LENGTH, unit="mm/s", kernel=True, by="learners")
    """Own speed counts as 'fast' at or above this, mm/s (D)."""
    goal_tolerance: float = setting(
        150.0, lo=0, hi=MAX_LENGTH, lo_open=True, unit="mm", kernel=True
    )
    """A goal is reached when the centre is within this distance of it, mm (D)."""
    perceive: str = setting("nearest", choices=PERCEPTIONS, kernel=True, by="learners")
    """With more than two robots, the "other robot" of Table 2: 'nearest' (D), or
    'nearest-ahead' (the nearest one less than 90 degrees off the heading; the nearest
    one when none is)."""


@dataclass(frozen=True)
class LearningSettings(Section):
    """SMDP Q-learning (Eq. 1-2), Boltzmann selection (Eq. 3) and reward (Eq. 4)."""

    alpha: float = setting(0.04, lo=0, hi=1, lo_open=True, kernel=True, by="declared")
    """Learning rate, in (0, 1] (P)."""
    gamma: float = setting(0.9, lo=0, hi=1, kernel=True, by="learners")
    """Discount factor, in [0, 1] (P)."""
    temperature: float = setting(0.2, lo=0, hi=MAX_REWARD, lo_open=True, kernel=True, by="declared")
    """Boltzmann temperature T, > 0 (P), of the tables' selection and action adjustment
    while they learn (a network learner explores at a temperature of its own:
    deep.temperature, vdn.temperature)."""
    mu: float = setting(0.1, lo=-MAX_REWARD, hi=MAX_REWARD, by="learners")
    """Weight of the progress reward per distance unit (P)."""
    distance_unit: float = setting(10.0, lo=1e-6, hi=MAX_LENGTH, unit="mm", by="learners")
    """Length of the reward's distance unit, mm (D: 10 = progress measured in cm; 1 = mm,
    1000 = m). See docs/sensitivity.md for why cm."""
    collision_reward: float = setting(
        -5.0, lo=-MAX_REWARD, hi=MAX_REWARD, kernel=True, by="learners"
    )
    """Reward of a robot that collides with the other robot or a wall (P)."""
    q_init: float = setting(0.0, lo=-MAX_REWARD, hi=MAX_REWARD, by="declared")
    """Initial value of every Q-table entry (D)."""
    shared_table: bool = setting(False, kernel=True, by="declared")
    """One Q-table shared by all robots instead of one each (D: one each, P for two
    robots)."""
    learner: str = setting("q-table", choices=LEARNER_NAMES, by="learners")
    """Which learner plays the communication cases: 'q-table' is the paper's SMDP
    Q-learning with a table per robot (P); every other value is a learner this project
    added (D), declared in bodyexp.model.registered with its title, its extra and its own
    section of the settings (`bodyexp settings` lists them). A baseline is its case
    ('ORCA') and takes no learner."""
    selection: str = setting(
        "flat", choices=SELECTIONS, kernel=True, by="declared", scheme="speech"
    )
    """How a robot with speech acts draws its own (selfish) action: 'flat', Eq. 3 over its
    moves and speech acts at once (D); 'move-or-speak', first between moving and speaking
    (Boltzmann over the best Q-value of each group), then Eq. 3 within the chosen group
    (D: a reading of "the Q value from RL is used for two-step action selection")."""


@dataclass(frozen=True)
class AdjustmentSettings(Section):
    """The action adjustment function of case A (D: the paper's Fig. 4/5 are missing)."""

    rule: str = setting(
        "boltzmann", choices=ADJUSTMENT_RULES, kernel=True, by="declared", scheme="requests"
    )
    """How a robot answers a request: 'boltzmann' (Boltzmann over the selfish and the
    requested action, D), 'greedy' (accept iff Q(s, request) >= Q(s, selfish)),
    'always' (obey every request), 'never' (ignore every request), 'joint' (a request
    carries the speaker's Q-value of it, which the receiver adds to its own value of the
    requested move before the Boltzmann choice: the two robots' joint value, D), 'both'
    (Sec. 4's "accept requests only when the situations of both robots seem to improve":
    accepted iff the receiver's Q of the requested move is not below its selfish
    action's and the speaker's Q of its request, which the request carries, is not
    below its best move's; 'seem to improve' read as by the robots' own values, D)."""


@dataclass(frozen=True)
class CaseSettings(Section):
    """Which communication scheme (the paper's cases A, B, C and this project's), and how
    long a message stands."""

    name: str = setting("A", choices=CASES)
    """'A' requests (speech actions), 'B' own move broadcast as information, 'C' no
    communication (P: Sec. 5.1); 'ORCA' the classical baseline, no learning (see
    orca.*; needs the extra bodyexp[orca])."""
    request_lifetime: int = setting(
        0,
        lo=0,
        hi=MAX_STEPS,
        unit="steps",
        note="0 = until the sender's next decision",
        kernel=True,
        by="learners",
        scheme="messages",
    )
    """Steps a request (case A) or broadcast (case B) stays visible; 0 = until the
    sender's next decision (D)."""
    request_answer: str = setting(
        "each-decision", choices=REQUEST_ANSWERS, kernel=True, by="learners", scheme="requests"
    )
    """How a request is answered (case A, D): 'each-decision' offers a standing request
    at every decision of its receiver (it can be obeyed several times); 'once' lets the
    receiver answer it at one decision (obeyed or refused), after which that request is
    gone for it (a new speech act of the sender is a new request)."""
    speaker_body: str = setting(
        "keep-motion", choices=SPEAKER_BODIES, kernel=True, by="learners", scheme="speech"
    )
    """What the speaker's body does at a speech decision (case A, D): 'keep-motion' keeps
    its speed and heading; 'last-move' executes its latest move (Table 1) again."""
    hearing_range: float = setting(
        1000.0, lo=0, hi=MAX_LENGTH, unit="mm", kernel=True, by="learners", scheme="range"
    )
    """How far a message is heard, mm, for a scheme whose messages every robot within a
    range hears (``hearers = "range"``, case E): a robot hears a standing message while
    it is at most this far from the speaker (D: `sensing.near_distance`, the distance
    at which another robot is perceived as near)."""
    symbols: int = setting(
        4, lo=2, hi=MAX_SYMBOLS, kernel=True, by="learners", scheme="symbols", later=True
    )
    """How many symbols a robot may say, for a scheme whose messages are symbols (case F):
    its speech actions are one per symbol, and a hearer's message feature has one value
    per symbol and one for none (D: 4, between the paper's two-valued "request or not"
    and its five requests; 2..8)."""


@dataclass(frozen=True)
class ChannelSettings(Section):
    """The channel every message crosses (D throughout: the paper's channel is perfect,
    and so are the defaults): a message may be lost, may arrive late, and may be heard
    only within a range. A scheme that sends nothing reads none of these."""

    loss: float = setting(0.0, lo=0, hi=1, kernel=True, by="learners", scheme="messages",
                          later=True)  # fmt: skip
    """Probability that a message is lost: drawn once when it is sent, a lost message is
    heard by no robot while it stands (D: 0, none lost, the paper's channel; 1: none
    heard)."""
    delay: int = setting(0, lo=0, hi=MAX_STEPS, unit="cycles", kernel=True, by="learners",
                         scheme="messages", later=True)  # fmt: skip
    """Cycles a message is heard later than on the paper's channel; it then stands as long
    as it would have (``case.request_lifetime``) (D: 0, heard at once, the paper's)."""
    range: float = setting(0.0, lo=0, hi=MAX_LENGTH, unit="mm", note="0 = no limit",
                           kernel=True, by="learners", scheme="open", later=True)  # fmt: skip
    """How far a message is heard, mm, where the scheme sets no range of its own (case E
    hears within case.hearing_range): a robot hears a standing message only while it is
    at most this far from the speaker (D: 0, at any distance, the paper's)."""


@dataclass(frozen=True)
class RunSettings(Section):
    """One learning run: trial budget and convergence."""

    trials: int = setting(30000, lo=1, hi=MAX_INT, by="learners")
    """Trial budget (P: 30,000 in Sim. 1, 100,000 in Sim. 2)."""
    max_steps: int = setting(3000, lo=1, hi=MAX_STEPS, kernel=True)
    """A trial ends at this step (P)."""
    convergence_streak: int = setting(100, lo=1, hi=MAX_INT, kernel=True, by="learners")
    """Convergence = this many trials in a row where both robots reach their goals (P)."""
    stop_at_convergence: bool = setting(True, kernel=True, by="learners")
    """Stop the run at convergence (D); False runs the whole budget."""
    steps_measure: str = setting("streak-mean", choices=STEPS_MEASURES, by="analysis")
    """What Fig. 8's "number of steps" of a converged run is (D; a reading, not part of
    the run): 'streak-mean' the mean trial length over the converged streak; 'all-steps'
    every environment step of every trial until convergence; 'first-goal' the steps of
    the run's first trial in which every robot reached its goal. Not in the settings
    hash: a stored run has them all."""
    evaluation_trials: int = setting(0, lo=0, hi=MAX_INT, note="0 = no evaluation", by="learners")
    """Trials the learned Q-values are played after learning, with no learning (alpha 0)
    and the choices of ``run.evaluation_temperature``: the share of them in which every
    robot reached its goal is the run's success rate (D: not in the paper, whose
    convergence test judges the learning policy; 0 = no evaluation). ORCA, which does not
    learn, takes none: its run is its evaluation."""
    evaluation_temperature: float = setting(
        0.0, lo=0, hi=MAX_REWARD, by="learners", given=("run.evaluation_trials", "positive")
    )
    """Boltzmann temperature of the evaluation's selection and action adjustment; 0 = the
    greedy policy: the action of the highest Q-value, ties broken at random, and a request
    answered by adjustment.rule at that temperature ('boltzmann': obeyed when its value is
    the higher) (D)."""


@dataclass(frozen=True)
class Settings:
    """Every setting of one learning run."""

    world: WorldSettings = field(default_factory=WorldSettings)
    robot: RobotSettings = field(default_factory=RobotSettings)
    sensing: SensingSettings = field(default_factory=SensingSettings)
    learning: LearningSettings = field(default_factory=LearningSettings)
    adjustment: AdjustmentSettings = field(default_factory=AdjustmentSettings)
    case: CaseSettings = field(default_factory=CaseSettings)
    channel: ChannelSettings = field(default_factory=ChannelSettings)
    run: RunSettings = field(default_factory=RunSettings)
    # then each learner's own section, as the learner declares it (orca.*, deep.*, ppo.*:
    # bodyexp.model.registered)
    for _name, _cls in LEARNER_SECTIONS.items():
        if _name in __annotations__:
            raise ImportError(f"a learner declares the model's own section {_name!r}")
        __annotations__[_name] = _cls.__name__
        vars()[_name] = field(default_factory=_cls)
    del _name, _cls

    def validate(self, world: bool = True, sections: set[str] | None = None) -> Settings:
        """Check every section (or those named in ``sections``: the others are known to be
        valid) and (``world``) the geometry of the scenario; return self, or raise
        SettingsError."""
        for f in fields(self):
            if sections is not None and f.name not in sections:
                continue
            section = getattr(self, f.name)
            if not isinstance(section, SECTIONS[f.name]):
                raise TypeError(
                    f"Settings.{f.name} must be a {SECTIONS[f.name].__name__}, not "
                    f"{type(section).__name__}"
                )
            for name, typ in _field_types(type(section)).items():
                _coerce(f"{f.name}.{name}", typ, getattr(section, name))
            _declared(f.name, section)
            section.validate()
        if world:
            self.build_world()  # the scenario with these parameters: refused here if unusable
        return self

    def build_world(self, scenario_text: str | None = None):
        """The world of ``world.name`` with these settings' parameters (checked); of the
        scenario of the stored text ``scenario_text`` where given (no file is opened)."""
        from .world.scenario import build, build_text

        ws = self.world
        params = {"width": ws.width, "length": ws.length, "offset": ws.start_offset,
                  "robots": ws.robots or None}  # fmt: skip
        if scenario_text is not None:
            return build_text(scenario_text, params, self.robot.diameter, self.robot.turn_step)
        return build(ws.name, params, self.robot.diameter, self.robot.turn_step)

    def to_dict(self) -> dict[str, dict[str, Any]]:
        # every setting is a bool, int, float or str (immutable): no deep copy is needed
        return {f.name: {g.name: getattr(section, g.name) for g in fields(section)}
                for f in fields(self) for section in (getattr(self, f.name),)}  # fmt: skip

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))

    @functools.cached_property
    def hash(self) -> str:
        """The run's key: a stable 16-hex-digit hash of the settings a run of these reads
        and of the scenario's text (:mod:`bodyexp.model.keys`); computed once per value (its
        scenario is read once per process). Two settings that differ only in what their
        run does not read have one key."""
        return _keys.key(self)

    def key_with(self, scenario_text: str) -> str:
        """The key of a run of these settings in the scenario of the stored text
        ``scenario_text`` (rather than the file of that name here)."""
        return _keys.key(self, scenario_text)

    def hashed(self) -> dict:
        """The settings the key is taken of (:func:`bodyexp.model.keys.read_dict`)."""
        return _keys.read_dict(self)

    def reads(self, key: str, learner: str | None = "run") -> bool:
        """Does a run of these settings read setting ``key``? (``learner``: the one these
        settings name, or None for a learner from outside, as an environment's.)"""
        return _readers.reads(self, key, _readers.reading(self, learner=learner))

    def unread(self, learner: str | None = "run") -> list[str]:
        """The settings changed from their defaults that a run of these does not read."""
        return _readers.unread(self, _readers.reading(self, learner=learner))

    def normalised(self, learner: str | None = "run") -> Settings:
        """These settings with every one their run does not read at its default."""
        return _readers.normalised(self, _readers.reading(self, learner=learner))

    def check_read(self, learner: str | None = "run") -> Settings:
        """Return self, or raise SettingsError naming a changed setting that a run of
        these settings does not read and what would read it."""
        _readers.check_read(self, _readers.reading(self, learner=learner))
        return self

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


#: The Settings that :func:`from_dict` validated, while they live: a base among them is
#: taken as valid (a Settings is frozen, and one equal to a valid one is valid).
_VALID: weakref.WeakSet = weakref.WeakSet()


def from_dict(data: dict[str, Any], base: Settings | None = None,
              world: bool = True) -> Settings:  # fmt: skip
    """Settings from nested or dotted keys over ``base``; validated (the scenario's world
    too, unless not ``world``: settings read from a database, whose scenario file may be
    elsewhere).

    Raises:
        SettingsError: an unknown key or a bad value, named in the message.
    """
    given = base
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
    new = {s: dataclasses.replace(getattr(base, s), **changes[s]) if s in changes
           else getattr(base, s) for s in SECTIONS}  # fmt: skip
    # a base of this module's own making was validated: only the changed sections are checked
    # again (and the world, which takes the world's and the robot's)
    known = given is not None and base in _VALID
    out = Settings(**new).validate(world, sections=set(changes) if known else None)
    _VALID.add(out)
    return out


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
        # a section on a shared base: the base's docstrings, then the section's own
        for klass in reversed([k for k in cls.__mro__ if dataclasses.is_dataclass(k)]):
            tree = ast.parse(textwrap.dedent(inspect.getsource(klass)))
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

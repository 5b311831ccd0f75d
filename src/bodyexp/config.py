"""Settings of the model: typed, frozen, validated, loadable from TOML.

Every field documents its unit and its source: **P** = stated by the paper,
**D** = the project's default where the paper is silent (see ``docs/model.md``).
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import tomllib
import typing
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

WORLDS = ("straightway", "crossroad")
CASES = ("A", "B", "C")
ADJUSTMENT_RULES = ("boltzmann", "greedy", "always", "never")


class SettingsError(ValueError):
    """A setting is unknown or has a bad value; the message names it."""


def _check(cond: bool, key: str, allowed: str, value: Any) -> None:
    if not cond:
        raise SettingsError(f"{key} = {value!r} is not allowed: {allowed}")


@dataclass(frozen=True)
class WorldSettings:
    """The map the robots move in."""

    name: str = "straightway"
    """Map: 'straightway' or 'crossroad' (P: Fig. 6)."""
    width: float = 1500.0
    """Road width x, mm (P: swept 800..3000 in Sim. 1, 600..3000 in Sim. 2)."""
    length: float = 3000.0
    """Length of the straightway and side of the crossroad square, mm
    (P for the crossroad; D for the straightway)."""
    start_offset: float = 500.0
    """Distance of each start from its end of the road, mm (P)."""

    def validate(self) -> None:
        _check(self.name in WORLDS, "world.name", f"one of {', '.join(WORLDS)}", self.name)
        _check(self.length > 0, "world.length", "> 0 mm", self.length)
        _check(self.width > 0, "world.width", "> 0 mm", self.width)
        _check(
            0 < self.start_offset < self.length / 2,
            "world.start_offset",
            f"between 0 and half the length ({self.length / 2:g} mm)",
            self.start_offset,
        )
        if self.name == "crossroad":
            _check(
                self.width <= self.length,
                "world.width",
                f"<= world.length ({self.length:g} mm) for a crossroad",
                self.width,
            )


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

    def validate(self) -> None:
        _check(self.diameter > 0, "robot.diameter", "> 0 mm", self.diameter)
        _check(self.speed_min > 0, "robot.speed_min", "> 0 mm/s", self.speed_min)
        _check(
            self.speed_max >= self.speed_min,
            "robot.speed_max",
            f">= robot.speed_min ({self.speed_min:g})",
            self.speed_max,
        )
        _check(self.speed_step > 0, "robot.speed_step", "> 0 mm/s", self.speed_step)
        n = 360.0 / self.turn_step if self.turn_step > 0 else 0.0
        _check(
            self.turn_step > 0 and abs(n - round(n)) < 1e-9,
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
        _check(self.dt > 0, "robot.dt", "> 0 s", self.dt)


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

    def validate(self) -> None:
        for key in ("other_sectors", "goal_sectors", "wall_sectors"):
            v = getattr(self, key)
            _check(isinstance(v, int) and 1 <= v <= 360, f"sensing.{key}", "an integer 1..360", v)
        _check(self.near_distance > 0, "sensing.near_distance", "> 0 mm", self.near_distance)
        _check(self.wall_range >= 0, "sensing.wall_range", ">= 0 mm", self.wall_range)
        _check(self.fast_speed >= 0, "sensing.fast_speed", ">= 0 mm/s", self.fast_speed)
        _check(self.goal_tolerance > 0, "sensing.goal_tolerance", "> 0 mm", self.goal_tolerance)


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

    def validate(self) -> None:
        _check(0 < self.alpha <= 1, "learning.alpha", "in (0, 1]", self.alpha)
        _check(0 <= self.gamma <= 1, "learning.gamma", "in [0, 1]", self.gamma)
        _check(self.temperature > 0, "learning.temperature", "> 0", self.temperature)
        _check(self.distance_unit > 0, "learning.distance_unit", "> 0 mm", self.distance_unit)


@dataclass(frozen=True)
class AdjustmentSettings:
    """The action adjustment function of case A (D: the paper's Fig. 4/5 are missing)."""

    rule: str = "boltzmann"
    """How a robot answers a request: 'boltzmann' (Boltzmann over the selfish and the
    requested action, D), 'greedy' (accept iff Q(s, request) >= Q(s, selfish)),
    'always' (obey every request), 'never' (ignore every request)."""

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
    communication (P: Sec. 5.1)."""
    request_lifetime: int = 0
    """Steps a request (case A) or broadcast (case B) stays visible; 0 = until the
    sender's next decision (D)."""

    def validate(self) -> None:
        _check(self.name in CASES, "case.name", f"one of {', '.join(CASES)}", self.name)
        _check(
            isinstance(self.request_lifetime, int) and self.request_lifetime >= 0,
            "case.request_lifetime",
            "an integer >= 0 (0 = until the sender's next decision)",
            self.request_lifetime,
        )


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

    def validate(self) -> None:
        _check(self.trials >= 1, "run.trials", "an integer >= 1", self.trials)
        _check(self.max_steps >= 1, "run.max_steps", "an integer >= 1", self.max_steps)
        _check(
            self.convergence_streak >= 1,
            "run.convergence_streak",
            "an integer >= 1",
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

    def validate(self) -> Settings:
        """Check every section and the geometry; return self, or raise SettingsError."""
        for f in fields(self):
            getattr(self, f.name).validate()
        r = self.robot.diameter / 2
        _check(
            self.world.width >= self.robot.diameter,
            "world.width",
            f">= robot.diameter ({self.robot.diameter:g} mm): the road must fit a robot",
            self.world.width,
        )
        _check(
            self.world.start_offset >= r,
            "world.start_offset",
            f">= the robot radius ({r:g} mm)",
            self.world.start_offset,
        )
        return self

    def to_dict(self) -> dict[str, dict[str, Any]]:
        return dataclasses.asdict(self)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))

    @property
    def hash(self) -> str:
        """A stable 16-hex-digit hash of every setting."""
        return hashlib.sha256(self.to_json().encode()).hexdigest()[:16]

    def replace(self, **changes: Any) -> Settings:
        """A copy with dotted keys changed, e.g. ``replace(**{"world.width": 900})``."""
        return from_dict(changes, base=self)


SECTIONS: dict[str, type] = {f.name: f.default_factory for f in fields(Settings)}  # type: ignore[misc]


def _field_types(cls: type) -> dict[str, type]:
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in fields(cls)}


def _coerce(key: str, typ: type, value: Any) -> Any:
    """Coerce a TOML/CLI value to the field's type, or raise SettingsError."""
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
            if isinstance(value, float) and value.is_integer():
                return int(value)
            raise SettingsError(f"{key} = {value!r} is not allowed: an integer")
        return value
    if typ is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SettingsError(f"{key} = {value!r} is not allowed: a number")
        return float(value)
    if typ is str:
        if not isinstance(value, str):
            raise SettingsError(f"{key} = {value!r} is not allowed: a string")
        return value
    raise SettingsError(f"{key}: unsupported type {typ}")  # pragma: no cover


def flatten(data: dict[str, Any]) -> dict[str, Any]:
    """Accept nested sections ({'world': {'width': 9}}) and dotted keys alike."""
    flat: dict[str, Any] = {}
    for key, value in data.items():
        if isinstance(value, dict):
            for sub, v in flatten(value).items():
                flat[f"{key}.{sub}"] = v
        else:
            flat[key] = value
    return flat


def from_dict(data: dict[str, Any], base: Settings | None = None) -> Settings:
    """Settings from nested or dotted keys over ``base``; validated.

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
    return Settings(**new).validate()


def read_toml(path: str | Path, what: str = "settings file") -> dict[str, Any]:
    """The contents of a TOML file; a missing or malformed file is a SettingsError."""
    p = Path(path)
    try:
        return tomllib.loads(p.read_text())
    except FileNotFoundError:
        raise SettingsError(f"{what} {str(p)!r} does not exist") from None
    except tomllib.TOMLDecodeError as e:
        raise SettingsError(f"{what} {str(p)!r} is not valid TOML: {e}") from None


def load_toml(path: str | Path, base: Settings | None = None) -> Settings:
    """Settings from a TOML file with sections [world], [robot], ... over ``base``."""
    return from_dict(read_toml(path), base)


def parse_assignment(text: str) -> tuple[str, str]:
    """'section.key=value' -> (key, value)."""
    key, sep, value = text.partition("=")
    if not sep or "." not in key:
        raise SettingsError(f"--set {text!r}: expected SECTION.KEY=VALUE, e.g. learning.alpha=0.05")
    return key.strip(), value.strip()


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

"""Scenarios as files: a map and its robots, in TOML.

A scenario names the bounds, the walls (segments, rectangles, polygons) and the robots
(start, goal, initial heading). Any number in it may be an expression (a string) of the
scenario's parameters, so that one file describes a family of maps::

    [scenario]
    name = "t-junction"
    size = ["length", "length / 2 + width / 2"]  # the bounds [0, W] x [0, H]
    boundary = true                    # the bounds' edges are walls (the default)
    requires = ["width >= diameter"]   # checked for every parameter value

    [parameters]                       # defaults; world.width, world.length,
    width = 1000                       # world.start_offset and world.robots set
    length = 3000                      # width, length, offset and robots
    offset = 500

    [[walls]]                          # a solid rectangle; by default its four edges are
    rectangle = [0, 0, "length / 2 - width / 2", "length / 2 - width / 2"]
    faces = ["top", "right"]           # walls, here only the two a robot can meet
    [[walls]]
    segment = [0, 0, 3000, 0]          # a wall of no thickness
    [[walls]]
    polygon = [[100, 100], [400, 100], [250, 300]]   # a solid polygon

    [[robots]]                         # one table per robot (2 to 16), or [each_robot]
    start = ["offset", "length / 2"]
    goal = ["length / 2", "offset"]
    heading = "goal"                   # degrees, or "goal": the multiple of the turn
                                       # step nearest the direction of the goal

    [each_robot]                       # instead of [[robots]]: robots k = 0 .. count - 1
    count = "robots"
    start = ["1500 + 1200 * cos(360 * k / count)", "1500 + 1200 * sin(360 * k / count)"]
    goal = ["1500 - 1200 * cos(360 * k / count)", "1500 - 1200 * sin(360 * k / count)"]
    heading = "goal"

Expressions: numbers, the parameters, ``diameter`` and ``radius`` (of a robot), ``k``
and ``count`` in ``[each_robot]``, ``pi``; + - * / // % ** and parentheses; the functions
cos, sin, tan (of degrees, correctly rounded: cos 90 is exactly 0), sqrt, abs, min, max,
floor, ceil, round.

Shipped scenarios (``bodyexp scenario list``): the paper's ``straightway`` and
``crossroad``, and ``t-junction``, ``doorway``, ``crossroad-4``, ``corridor-3``,
``circle-6``.
"""

from __future__ import annotations

import ast
import dataclasses
import hashlib
import math
import operator
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import SettingsError
from ..files import check_path_text, clipped, regular_file
from ..shipped import folder
from ..tomlfile import read_toml
from .angles import cos_sin_float
from .world import MAX_ROBOTS, World

#: The folder of the shipped scenario files.
SHIPPED = folder("bodyexp.model.world", "scenarios")
#: The settings that set a scenario parameter, by parameter.
PARAMETER_SETTINGS = {"width": "world.width", "length": "world.length",
                      "offset": "world.start_offset", "robots": "world.robots"}  # fmt: skip
TOP_KEYS = ("scenario", "parameters", "walls", "robots", "each_robot")
SCENARIO_KEYS = ("name", "size", "boundary", "requires", "description")
WALL_KINDS = ("segment", "rectangle", "polygon")
FACES = ("bottom", "right", "top", "left")


#: Where a scenario file's format is documented; every error about a file names it.
FORMAT_HINT = "(the format: docs/scenarios.md, or `bodyexp scenario format`)"


def format_text() -> str:
    """The documentation of the scenario format (docs/scenarios.md), as shipped."""
    return (SHIPPED / "FORMAT.md").read_text(encoding="utf-8")


def shipped() -> list[str]:
    """Names of the shipped scenarios."""
    return sorted(p.stem for p in SHIPPED.glob("*.toml"))


def resolve(name: str) -> Path:
    """The file of a scenario given by shipped name or by path."""
    check_path_text(name, "world.name =")
    here = SHIPPED / f"{name}.toml"
    if "/" not in name and not name.endswith(".toml") and here.exists():
        return here
    p = Path(name)
    if p.suffix == ".toml" and p.is_file():
        return p
    raise SettingsError(
        f"world.name = {clipped(repr(name))} is not allowed: a shipped scenario "
        f"({', '.join(shipped())}) or a scenario file (.toml) that exists {FORMAT_HINT}"
    )


def _version(path: Path) -> tuple[int, int]:
    """What identifies one version of a file: its modification time and size."""
    st = path.stat()
    return st.st_mtime_ns, st.st_size


@lru_cache(maxsize=256)
def _digest(path: Path, version: tuple[int, int]) -> str:
    return bytes_digest(regular_file(path, "scenario").read_bytes())


def bytes_digest(data: bytes) -> str:
    """The digest of a scenario file's bytes (:func:`digest`)."""
    return hashlib.sha256(data).hexdigest()[:16]


def text_digest(text: str) -> str:
    """The digest of a scenario file of this text, as a results database stores it
    (UTF-8)."""
    return bytes_digest(text.encode("utf-8"))


def digest(name: str) -> str:
    """A hash of the scenario's text: part of the identity of every run in it. Each
    version of a file is read once per process."""
    path = resolve(name)
    return _digest(path, _version(path))


# --- expressions ---------------------------------------------------------------------
#: Bounds of the expression language (docs/scenarios.md): characters of one expression,
#: depth of nesting, magnitude of every value, of an exponent, of round's digits, and
#: the number of arguments of min and max.
MAX_EXPRESSION = 500
MAX_DEPTH = 32
MAX_VALUE = 1e12
MAX_EXPONENT = 64
MAX_DIGITS = 12
MAX_ARGS = 16
#: Walls (and polygon corners) of one scenario, and its conditions.
MAX_WALLS = 1000
MAX_RULES = 64


def _pow(base: float, exponent: float) -> float:
    if abs(exponent) > MAX_EXPONENT:
        raise SettingsError(f"the exponent {exponent:g} is too large: at most {MAX_EXPONENT} in "
                            "magnitude")  # fmt: skip
    if base < 0 and exponent != int(exponent):
        raise SettingsError(f"{base:g} ** {exponent:g} is not a real number")
    return math.pow(base, exponent)


def _round(x: float, digits: float = 0.0) -> float:
    if digits != int(digits) or abs(digits) > MAX_DIGITS:
        raise SettingsError(f"round's digits = {digits:g} is not allowed: an integer in "
                            f"-{MAX_DIGITS}..{MAX_DIGITS}")  # fmt: skip
    return float(round(x, int(digits)))


def _tan(d: float) -> float:
    c, s = cos_sin_float(d)
    return operator.truediv(s, c)


_BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
           ast.Div: operator.truediv, ast.FloorDiv: operator.floordiv, ast.Mod: operator.mod,
           ast.Pow: _pow}  # fmt: skip
_COMPARE = {ast.Lt: operator.lt, ast.LtE: operator.le, ast.Gt: operator.gt,
            ast.GtE: operator.ge, ast.Eq: operator.eq, ast.NotEq: operator.ne}  # fmt: skip
#: Each function with the numbers of arguments it takes.
_FUNCTIONS = {
    "cos": (lambda d: cos_sin_float(d)[0], (1, 1)), "sin": (lambda d: cos_sin_float(d)[1], (1, 1)),
    "tan": (_tan, (1, 1)), "sqrt": (math.sqrt, (1, 1)), "abs": (abs, (1, 1)),
    "min": (min, (1, MAX_ARGS)), "max": (max, (1, MAX_ARGS)), "floor": (math.floor, (1, 1)),
    "ceil": (math.ceil, (1, 1)), "round": (_round, (1, 2)),
}  # fmt: skip


def _bounded(value: Any) -> float:
    """A value of the language: a real, finite number of bounded magnitude."""
    if isinstance(value, complex):
        raise SettingsError("the result is a complex number")
    value = float(value)
    if not math.isfinite(value):
        raise SettingsError("the result is not a finite number")
    if abs(value) > MAX_VALUE:
        raise SettingsError(f"a value ({value:.3g}) exceeds {MAX_VALUE:g} in magnitude")
    return value


def evaluate(expr: Any, names: dict[str, float], where: str) -> float:
    """The value of a number or an expression string; a SettingsError naming ``where``.

    Every expression is evaluated in bounded time and memory: its length, its nesting
    and every value in it are bounded (:data:`MAX_EXPRESSION`, :data:`MAX_DEPTH`,
    :data:`MAX_VALUE`), and so are exponents and round's digits; a complex, infinite or
    NaN value is refused.
    """
    if isinstance(expr, bool) or not isinstance(expr, (int, float, str)):
        raise SettingsError(f"{where} = {expr!r} is not allowed: a number or an expression")
    shown = repr(expr) if not isinstance(expr, str) or len(expr) <= 80 else repr(expr[:77] + "...")
    try:
        if not isinstance(expr, str):
            return _bounded(expr)
        if len(expr) > MAX_EXPRESSION:
            raise SettingsError(f"too long: {len(expr)} characters, at most {MAX_EXPRESSION}")
        return _eval(_parsed(expr.strip()), names, 0)
    except SettingsError as e:
        raise SettingsError(f"{where} = {shown}: {e}") from None
    except RecursionError:
        raise SettingsError(f"{where} = {shown}: nested too deeply") from None
    except (ArithmeticError, ValueError, TypeError) as e:
        raise SettingsError(f"{where} = {shown} cannot be computed: {e}") from None


@lru_cache(maxsize=4096)
def _parsed(expr: str) -> ast.AST:
    """An expression's tree, parsed once per text (a sweep builds one map many times)."""
    try:
        return ast.parse(expr, mode="eval").body
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        raise SettingsError("not a valid expression") from None


def _eval(node: ast.AST, names: dict[str, float], depth: int) -> float:
    if depth > MAX_DEPTH:
        raise SettingsError(f"nested too deeply: at most {MAX_DEPTH} levels")
    depth += 1
    if (
        isinstance(node, ast.Constant)
        and isinstance(node.value, (int, float))
        and not isinstance(node.value, bool)
    ):
        return _bounded(node.value)
    if isinstance(node, ast.Name):
        if node.id not in names:
            raise SettingsError(f"unknown name {node.id!r}: known are {', '.join(sorted(names))}")
        return _bounded(names[node.id])
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        v = _eval(node.operand, names, depth)
        return -v if isinstance(node.op, ast.USub) else v
    if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
        left, right = _eval(node.left, names, depth), _eval(node.right, names, depth)
        return _bounded(_BINARY[type(node.op)](left, right))
    if isinstance(node, ast.Compare) and len(node.ops) == 1 and type(node.ops[0]) in _COMPARE:
        left, right = _eval(node.left, names, depth), _eval(node.comparators[0], names, depth)
        return float(_COMPARE[type(node.ops[0])](left, right))
    if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
            and node.func.id in _FUNCTIONS and not node.keywords):  # fmt: skip
        fn, (lo, hi) = _FUNCTIONS[node.func.id]
        if not lo <= len(node.args) <= hi:
            count = f"{lo}" if lo == hi else f"{lo} to {hi}"
            raise SettingsError(f"{node.func.id} takes {count} arguments, not {len(node.args)}")
        if any(isinstance(a, ast.Starred) for a in node.args):
            raise SettingsError("* arguments are not allowed")
        return _bounded(fn(*(_eval(a, names, depth) for a in node.args)))
    raise SettingsError(
        "only numbers, names, + - * / // % **, comparisons and the functions "
        f"{', '.join(_FUNCTIONS)} are allowed"
    )


# --- files -----------------------------------------------------------------------------
@lru_cache(maxsize=64)
def _read(path: Path, version: tuple[int, int]) -> dict[str, Any]:
    return read_toml(path, "scenario")


def read(name: str) -> dict[str, Any]:
    """The contents of a scenario file (shipped name or path), read once per version."""
    path = resolve(name)
    return _read(path, _version(path))


def _table(value: Any, where: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise SettingsError(f"{where} = {value!r} is not allowed: a table")
    return value


def _point(value: Any, names: dict[str, float], where: str) -> tuple[float, float]:
    if not isinstance(value, list) or len(value) != 2:
        raise SettingsError(f"{where} = {value!r} is not allowed: [x, y]")
    return evaluate(value[0], names, f"{where}[0]"), evaluate(value[1], names, f"{where}[1]")


def parameters(data: dict[str, Any], overrides: dict[str, float], where: str) -> dict[str, float]:
    """The scenario's parameters: its defaults, then ``overrides`` (from the settings)."""
    params = {}
    for key, value in _table(data.get("parameters", {}), f"{where}: [parameters]").items():
        params[key] = evaluate(value, {}, f"{where}: parameters.{key}")
    for key, value in overrides.items():
        if value is not None:
            params[key] = float(value)
    return params


@lru_cache(maxsize=256)
def _build(name: str, version: tuple[int, int], overrides: tuple[tuple[str, float], ...],
           diameter: float) -> tuple[World, tuple[tuple[str, float], ...]]:  # fmt: skip
    """The world (headings not yet set) and each robot's heading: ("fixed", degrees) or
    ("goal", the direction of its goal)."""
    return _build_data(read(name), name, overrides, diameter)


def _build_data(data: dict[str, Any], name: str, overrides: tuple[tuple[str, float], ...],
                diameter: float) -> tuple[World, tuple[tuple[str, float], ...]]:  # fmt: skip
    """:func:`_build` of a scenario file's contents ``data``."""
    where = f"scenario {name}"
    for key in data:
        if key not in TOP_KEYS:
            raise SettingsError(
                f"{where}: unknown section [{key}]: allowed are {', '.join(TOP_KEYS)}"
            )
    sc = _table(data.get("scenario", {}), f"{where}: [scenario]")
    for key in sc:
        if key not in SCENARIO_KEYS:
            raise SettingsError(
                f"{where}: unknown key scenario.{key}: allowed are {', '.join(SCENARIO_KEYS)}"
            )
    params = parameters(data, dict(overrides), where)
    names = {**params, "diameter": diameter, "radius": diameter / 2, "pi": math.pi}
    rules = sc.get("requires", [])
    if not isinstance(rules, list) or len(rules) > MAX_RULES:
        raise SettingsError(f"{where}: scenario.requires must be a list of at most {MAX_RULES} "
                            "conditions")  # fmt: skip
    for rule in rules:
        if not evaluate(rule, names, f"{where}: requires"):
            raise SettingsError(_refusal(rule, params, diameter, sc.get("name", name)))
    if "size" not in sc:
        raise SettingsError(f"{where}: scenario.size is missing: [width, height] of the bounds")
    w, h = _point(sc["size"], names, f"{where}: scenario.size")
    if not (w > 0 and h > 0):
        raise SettingsError(f"{where}: scenario.size = [{w:g}, {h:g}]: both must be > 0")
    segments: list[tuple[float, ...]] = []
    blocks: list[tuple[float, ...]] = []
    polygons: list[np.ndarray] = []
    walls = data.get("walls", [])
    if not isinstance(walls, list):
        raise SettingsError(f"{where}: walls must be a list of [[walls]] tables")
    corners = sum(len(w.get("polygon", [])) for w in walls if isinstance(w, dict)
                  and isinstance(w.get("polygon"), list))  # fmt: skip
    if len(walls) + corners > MAX_WALLS:
        raise SettingsError(f"{where}: {len(walls)} walls with {corners} polygon corners; at "
                            f"most {MAX_WALLS} walls and corners in all")  # fmt: skip
    for k, wall in enumerate(walls):
        _wall(_table(wall, f"{where}: walls[{k}]"), names, f"{where}: walls[{k}]", segments,
              blocks, polygons)  # fmt: skip
    boundary = sc.get("boundary", True)
    if not isinstance(boundary, bool):
        raise SettingsError(f"{where}: scenario.boundary = {clipped(repr(boundary))} is not "
                            "allowed: true (the bounds' edges are walls) or false")  # fmt: skip
    label = sc.get("name", name)
    if not isinstance(label, str) or not label.strip() or len(label) > 200:
        raise SettingsError(f"{where}: scenario.name = {clipped(repr(label))} is not allowed: a "
                            "text of 1 to 200 characters")  # fmt: skip
    if not isinstance(sc.get("description", ""), str):
        raise SettingsError(f"{where}: scenario.description must be a text")
    if boundary:
        segments += _rect_edges(0.0, 0.0, w, h)
    starts, goals, headings = _robots(data, names, where)
    world = World(
        name=str(sc.get("name", name)),
        size=(w, h),
        blocks=np.array(blocks, dtype=np.float64).reshape(-1, 4),
        segments=np.array(segments, dtype=np.float64).reshape(-1, 4),
        starts=np.array(starts, dtype=np.float64).reshape(-1, 2),
        goals=np.array(goals, dtype=np.float64).reshape(-1, 2),
        headings=np.zeros(len(starts)),
        polygons=tuple(polygons),
    )
    return world, tuple(headings)


def _refusal(rule: str, params: dict[str, float], diameter: float, name: str) -> str:
    """'world.width = 299 is not allowed: scenario straightway requires ...'."""
    used = _names(rule)
    mine = [f"{PARAMETER_SETTINGS.get(k, 'parameter ' + k)} = {params[k]:g}"
            for k in used if k in params]  # fmt: skip
    robot = [f"robot.diameter = {diameter:g}"] if {"diameter", "radius"} & set(used) else []
    what = ", ".join(mine) or f"scenario {name}"
    verb = "is not allowed" if len(mine) <= 1 else "are not allowed together"
    given = f" ({', '.join(robot)})" if robot else ""
    return f"{what} {verb}: scenario {name} requires {rule}{given}"


def _rect_edges(x0: float, y0: float, x1: float, y1: float) -> list[tuple[float, ...]]:
    """Bottom, right, top, left."""
    return [(x0, y0, x1, y0), (x1, y0, x1, y1), (x1, y1, x0, y1), (x0, y1, x0, y0)]


def _wall(wall: dict[str, Any], names: dict[str, float], where: str, segments: list,
          blocks: list, polygons: list) -> None:  # fmt: skip
    kinds = [k for k in WALL_KINDS if k in wall]
    unknown = set(wall) - {*WALL_KINDS, "faces"}
    if len(kinds) != 1 or unknown:
        raise SettingsError(
            f"{where} = {wall!r}: a wall is one of segment = [ax, ay, bx, by], rectangle = "
            "[x0, y0, x1, y1] (with faces = [...] optional) or polygon = [[x, y], ...]"
        )
    kind = kinds[0]
    value = wall[kind]
    if kind in ("segment", "rectangle"):
        if not isinstance(value, list) or len(value) != 4:
            raise SettingsError(f"{where}.{kind} = {value!r} is not allowed: four numbers")
        v = [evaluate(x, names, f"{where}.{kind}[{i}]") for i, x in enumerate(value)]
        if kind == "segment":
            segments.append(tuple(v))
            return
        x0, y0, x1, y1 = min(v[0], v[2]), min(v[1], v[3]), max(v[0], v[2]), max(v[1], v[3])
        if x1 <= x0 or y1 <= y0:
            return  # a rectangle of no area is no wall
        faces = wall.get("faces", list(FACES))
        if not isinstance(faces, list) or not set(faces) <= set(FACES):
            raise SettingsError(f"{where}.faces = {faces!r} is not allowed: a list of {FACES}")
        edges = dict(zip(FACES, _rect_edges(x0, y0, x1, y1), strict=True))
        segments += [edges[f] for f in faces]
        blocks.append((x0, y0, x1, y1))
        return
    if not isinstance(value, list) or len(value) < 3:
        raise SettingsError(f"{where}.polygon = {value!r} is not allowed: three or more [x, y]")
    pts = [_point(pt, names, f"{where}.polygon[{i}]") for i, pt in enumerate(value)]
    for a, b in zip(pts, pts[1:] + pts[:1], strict=True):
        segments.append((*a, *b))
    polygons.append(np.array(pts, dtype=np.float64))


def _robots(data: dict[str, Any], names: dict[str, float], where: str):
    listed, each = data.get("robots"), data.get("each_robot")
    if (listed is None) == (each is None):
        raise SettingsError(f"{where}: give the robots as [[robots]] tables or as [each_robot]")
    if listed is not None:
        if not isinstance(listed, list):
            raise SettingsError(f"{where}: robots must be a list of [[robots]] tables")
        if "robots" in names and int(names["robots"]) not in (0, len(listed)):
            raise SettingsError(
                f"world.robots = {int(names['robots'])} is not allowed here: {where} has "
                f"{len(listed)} robots (0 = the scenario's own number)"
            )
        rows = [(_table(r, f"{where}: robots[{k}]"), names, f"{where}: robots[{k}]")
                for k, r in enumerate(listed)]  # fmt: skip
    else:
        each = _table(each, f"{where}: [each_robot]")
        value = evaluate(each.get("count", 2), names, f"{where}: each_robot.count")
        if not float(value).is_integer():
            raise SettingsError(f"{where}: each_robot.count = {value:g} is not allowed: a whole "
                                "number of robots")  # fmt: skip
        count = int(value)
        wanted = int(names.get("robots", 0))
        if wanted > 0 and wanted != count:
            if not _names_robots(each.get("count", 2)):
                raise SettingsError(
                    f"world.robots = {wanted} is not allowed here: {where} has a fixed "
                    f"{count} robots (each_robot.count does not depend on `robots`; 0 = the "
                    "scenario's own number)"
                )
            count = wanted
        if not 2 <= count <= MAX_ROBOTS:
            raise SettingsError(f"world.robots = {count} is not allowed: 2 to {MAX_ROBOTS} robots")
        rows = [(each, {**names, "k": float(k), "count": float(count)},
                 f"{where}: each_robot (k = {k})") for k in range(count)]  # fmt: skip
    starts, goals, headings = [], [], []
    for row, env, here in rows:
        unknown = sorted(set(row) - {"start", "goal", "heading", "count"})
        missing = [key for key in ("start", "goal") if key not in row]
        if unknown or missing:
            said = (f"unknown key {', '.join(repr(k[:40]) for k in unknown)}" if unknown
                    else f"no {' and no '.join(missing)}")  # fmt: skip
            raise SettingsError(f"{here}: {said}; a robot has start = [x, y], goal = [x, y], "
                                "heading")  # fmt: skip
        start = _point(row["start"], env, f"{here}.start")
        goal = _point(row["goal"], env, f"{here}.goal")
        heading = row.get("heading", "goal")
        if heading == "goal":
            heading = math.degrees(math.atan2(goal[1] - start[1], goal[0] - start[0]))
            headings.append(("goal", heading))
        else:
            headings.append(("fixed", evaluate(heading, env, f"{here}.heading")))
        starts.append(start)
        goals.append(goal)
    return starts, goals, headings


def _names(expr: Any) -> list[str]:
    """The names an expression uses, in order (none for a number or an invalid one)."""
    if not isinstance(expr, str):
        return []
    try:
        tree = ast.parse(expr.strip(), mode="eval")
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        return []
    return list(dict.fromkeys(n.id for n in ast.walk(tree) if isinstance(n, ast.Name)))


#: Keys of a scenario file whose strings are not expressions.
_NOT_EXPRESSIONS = ("name", "description", "faces")


def _used(value: Any) -> set[str]:
    """The names the expressions of a scenario file's contents use."""
    if isinstance(value, str):
        return set(_names(value))
    if isinstance(value, list):
        return set().union(*(_used(v) for v in value)) if value else set()
    if isinstance(value, dict):
        return set().union(*(_used(v) for k, v in value.items()
                             if k not in _NOT_EXPRESSIONS)) if value else set()  # fmt: skip
    return set()


@lru_cache(maxsize=256)
def _used_in_text(text: str) -> frozenset[str] | None:
    import tomllib

    try:
        return frozenset(_used(tomllib.loads(text)))
    except (tomllib.TOMLDecodeError, ValueError, RecursionError, MemoryError):
        return None


@lru_cache(maxsize=256)
def _used_in_file(path: Path, version: tuple[int, int]) -> frozenset[str] | None:
    try:
        return frozenset(_used(_read(path, version)))
    except (SettingsError, OSError, RecursionError, MemoryError):
        return None


def parameters_used(name: str, text: str | None = None) -> frozenset[str] | None:
    """The names a scenario's expressions use (its parameters among them), from its text
    as a results database stores it, or else from its file; None where it cannot be read
    (then every parameter counts as used)."""
    if text is not None:
        return _used_in_text(text)
    try:
        path = resolve(name)
        return _used_in_file(path, _version(path))
    except (SettingsError, OSError):
        return None


def _names_robots(expr: Any) -> bool:
    """Does a count expression depend on the parameter ``robots``?"""
    return "robots" in _names(expr)


def robot_count(name: str) -> str:
    """How many robots scenario ``name`` has: "2 robots, fixed", or "any number of robots
    (world.robots, 2 to 16), default 6"."""
    data = read(name)
    each = data.get("each_robot")
    if isinstance(each, dict) and _names_robots(each.get("count", 2)):
        default = data.get("parameters", {}).get("robots", each.get("count"))
        return (f"any number of robots (world.robots, 2 to {MAX_ROBOTS}), default "
                f"{default if not isinstance(default, str) else 'from ' + default}")  # fmt: skip
    if isinstance(each, dict):
        count = each.get("count", 2)
        return f"{count} robots, fixed"
    listed = data.get("robots")
    return f"{len(listed) if isinstance(listed, list) else '?'} robots, fixed"


def build(name: str, overrides: dict[str, float], diameter: float, turn_step: float) -> World:
    """The world of scenario ``name`` (shipped name or path) with ``overrides`` of its
    parameters, checked for robots of ``diameter`` turning in steps of ``turn_step``.

    Headings given as "goal" become the multiple of the turn step nearest the direction
    of the goal (the smaller one when two are as near).
    """
    path = resolve(name)
    items = tuple(sorted((k, float(v)) for k, v in overrides.items() if v is not None))
    try:
        return _checked(name, _version(path), items, float(diameter), float(turn_step))
    except SettingsError as e:
        if str(e).startswith(("scenario ", "world ")) and FORMAT_HINT not in str(e):
            raise SettingsError(f"{e} {FORMAT_HINT}") from None
        raise


@lru_cache(maxsize=256)
def _checked(name: str, version: tuple[int, int], items: tuple[tuple[str, float], ...],
             diameter: float, turn_step: float) -> World:  # fmt: skip
    world, specs = _build(name, version, items, diameter)
    return _headed(world, specs, diameter, turn_step)


@lru_cache(maxsize=64)
def _from_text(text: str, items: tuple[tuple[str, float], ...], diameter: float,
               turn_step: float) -> World:  # fmt: skip
    import tomllib

    try:
        data = tomllib.loads(text)
    except (tomllib.TOMLDecodeError, ValueError, RecursionError) as e:
        raise SettingsError(f"a stored scenario is not valid TOML: {e}") from None
    world, specs = _build_data(data, "(stored)", items, diameter)
    return _headed(world, specs, diameter, turn_step)


def build_text(text: str, overrides: dict[str, float], diameter: float,
               turn_step: float) -> World:  # fmt: skip
    """The world of a scenario given by its text (as a results database stores it: no
    file is opened), with ``overrides`` of its parameters, as :func:`build` makes it."""
    items = tuple(sorted((k, float(v)) for k, v in overrides.items() if v is not None))
    return _from_text(text, items, float(diameter), float(turn_step))


def _headed(world: World, specs, diameter: float, turn_step: float) -> World:
    """The world with each robot's initial heading, checked for robots of ``diameter``."""
    headings = []
    for k, (kind, value) in enumerate(specs):
        if kind == "goal":
            value = turn_step * math.floor(value / turn_step + 0.5 - 1e-9)
        else:
            steps = value / turn_step
            if abs(steps - round(steps)) > 1e-9:
                raise SettingsError(
                    f"robot.turn_step = {turn_step:g} is not allowed here: robot {k} of scenario "
                    f"{world.name} starts at heading {value:g}, which must be a multiple of it"
                )
        headings.append(value % 360.0)
    return dataclasses.replace(world, headings=np.array(headings, dtype=np.float64)).check(
        diameter / 2
    )


def straightway(width: float = 1500.0, length: float = 3000.0, start_offset: float = 500.0,
                diameter: float = 300.0) -> World:  # fmt: skip
    """The paper's straightway (the shipped scenario) for robots of ``diameter``."""
    return build("straightway", {"width": width, "length": length, "offset": start_offset},
                 diameter, 45.0)  # fmt: skip


def crossroad(width: float = 1500.0, length: float = 3000.0, start_offset: float = 500.0,
              diameter: float = 300.0) -> World:  # fmt: skip
    """The paper's crossroad (the shipped scenario) for robots of ``diameter``."""
    return build("crossroad", {"width": width, "length": length, "offset": start_offset},
                 diameter, 45.0)  # fmt: skip

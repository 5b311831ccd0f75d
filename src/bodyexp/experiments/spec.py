"""A sweep: a grid of learning runs, as a sweep file gives it and as it is stored.

A sweep file (TOML) names the world, the widths, the cases, the runs per point, the trial
budget and any other setting, for every run or per axis value::

    [sweep]
    name = "sim1"
    world = "straightway"          # a scenario, or a list of them (an axis)
    widths = { start = 800, stop = 3000, step = 100 }   # or a list; optional
    robots = [2, 3, 4]             # optional: an axis over the number of robots
    cases = ["A", "B", "C"]
    runs = 4
    trials = 30000
    seed = 0                       # run r of every point uses seed + r

    [sweep.axes]                   # more axes, crossed with widths and cases
    "learning.temperature" = [0.1, 0.2]

    [settings]                     # for every run
    sensing.wall_range = 500.0

    [overrides."case.name=A"]      # for the runs of one axis value
    "adjustment.rule" = "greedy"

    [quick]                        # what --quick changes in [sweep]
    widths = [800, 1500, 3000]
    trials = 5000

Running it is :mod:`.sweep`'s.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..model.config import (
    CASES,
    LearningSettings,
    Settings,
    SettingsError,
    flatten,
    from_dict,
    read_toml,
)
from ..model.files import check_path_text, clipped
from ..model.loop.rng import MAX_SEED
from ..model.schemes.registry import PAPER_CASES
from ..model.shipped import folder

SWEEP_KEYS = ("name", "world", "widths", "robots", "cases", "runs", "trials", "seed", "axes")
TOP_KEYS = ("sweep", "settings", "overrides", "quick")
#: Most values of one axis, and most runs of one sweep.
MAX_POINTS = 10_000
MAX_RUNS = 1_000_000
#: Most runs (seeds) of one point, and the longest name of a sweep: what a results
#: database holds (:func:`bodyexp.experiments.storage.integrity.sweep_spec`).
MAX_RUNS_PER_POINT = 100_000
MAX_NAME = 1000


@dataclass(frozen=True)
class SweepSpec:
    """A grid of runs: every combination of the axes, ``runs`` seeds each."""

    name: str
    axes: dict[str, list[Any]]
    runs: int = 4
    seed: int = 0
    settings: dict[str, Any] = field(default_factory=dict)
    overrides: dict[str, dict[str, Any]] = field(default_factory=dict)
    #: What the sweep's settings mean for its runs: a setting that only some of them
    #: read (:func:`reading_notes`); not part of the stored spec.
    notes: tuple[str, ...] = field(default=(), compare=False)

    def points(self) -> list[Settings]:
        """The settings of every grid point, validated, in axis order (made once: a spec
        does not change)."""
        made = self.__dict__.get("_points")
        if made is None:
            made = self._points_now()
            object.__setattr__(self, "_points", made)
        return list(made)

    def _points_now(self) -> list[Settings]:
        base = from_dict(self.settings)
        keys = list(self.axes)
        out = []
        for values in itertools.product(*(self.axes[k] for k in keys)):
            changes = dict(zip(keys, values, strict=True))
            for key, value in zip(keys, values, strict=True):
                changes.update(self.overrides.get(f"{key}={value}", {}))
            out.append(from_dict(changes, base))
        return out

    def tasks(self) -> list[tuple[Settings, int]]:
        """Every run: the settings of its point (as asked: a setting its run does not read
        keeps the axis value; the run's key, ``settings.hash``, leaves it out, and it is
        run and stored with ``settings.normalised()``) and its seed."""
        return [(s, self.seed + r) for s in self.points() for r in range(self.runs)]

    def given(self) -> list[str]:
        """The settings the sweep gives (its axes, settings and overrides), but the axes
        of the world and the case, which every run reads."""
        keys = [*self.axes, *self.settings, *(k for o in self.overrides.values() for k in o)]
        return [
            k for k in dict.fromkeys(keys) if k not in ("world.name", "case.name", "world.robots")
        ]

    def extras(self) -> list[str]:
        """The extras the learners of its runs need (``bodyexp[orca]``, ``bodyexp[deep]``)."""
        from ..model.registered import extra_of

        # read from the axes, settings and overrides, without building every point
        key = "learning.learner"
        learners = {self.settings.get(key, LearningSettings().learner), *self.axes.get(key, []),
                    *(o[key] for o in self.overrides.values() if key in o)}  # fmt: skip
        need = {extra_of(c, str(n)) for c in self.axes.get("case.name", []) for n in learners}
        return sorted(e for e in need if e is not None)

    def to_dict(self) -> dict[str, Any]:
        return {
            "name": self.name, "axes": self.axes, "runs": self.runs, "seed": self.seed,
            "settings": self.settings, "overrides": self.overrides,
        }  # fmt: skip

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> SweepSpec:
        return cls(d["name"], d["axes"], d["runs"], d["seed"], d["settings"], d["overrides"])


def _widths(value: Any) -> list[float]:
    if isinstance(value, dict):
        unknown = set(value) - {"start", "stop", "step"}
        if unknown or not {"start", "stop", "step"} <= set(value):
            raise SettingsError(
                f"sweep.widths = {value!r} is not allowed: a list of widths or "
                "{ start = ..., stop = ..., step = ... } (stop included)"
            )
        nums = [value[k] for k in ("start", "stop", "step")]
        if not all(_finite(v) for v in nums):
            raise SettingsError(f"sweep.widths = {value!r} is not allowed: finite numbers")
        start, stop, step = (float(v) for v in nums)
        if step <= 0 or stop < start:
            raise SettingsError(f"sweep.widths = {value!r}: needs step > 0 and stop >= start")
        if (stop - start) / step >= MAX_POINTS:
            raise SettingsError(
                f"sweep.widths = {value!r} is not allowed: at most {MAX_POINTS} widths"
            )
        n = int(round((stop - start) / step)) + 1
        return [start + k * step for k in range(n) if start + k * step <= stop + 1e-9]
    if isinstance(value, list) and len(value) > MAX_POINTS:
        raise SettingsError(f"sweep.widths is a list of {len(value)} widths; at most "
                            f"{MAX_POINTS} are allowed")  # fmt: skip
    if isinstance(value, list) and value and all(_finite(v) for v in value):
        return [float(v) for v in value]
    raise SettingsError(f"sweep.widths = {shown(value)} is not allowed: a non-empty list of "
                        "numbers")  # fmt: skip


def shown(value: Any, limit: int = 80) -> str:
    """``repr(value)``, cut to ``limit`` characters (a list of thousands is not echoed)."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _table(value: Any, what: str, source: str) -> dict[str, Any]:
    if not isinstance(value, dict):
        raise SettingsError(f"{source}: {what} = {value!r} is not allowed: a table")
    return value


def check_keys(table: Any, allowed: tuple[str, ...], where: str, source: str) -> dict[str, Any]:
    """``table`` (a table of a TOML file) when every key is in ``allowed``; else a
    SettingsError naming the first unknown one. ``where`` is '' for the file's sections,
    else the table's dotted prefix ('study.')."""
    table = _table(table, where.rstrip(".") or "the file", source)
    for key in table:
        if key not in allowed:
            what = f"key {where}{key}" if where else f"section [{key}]"
            raise SettingsError(f"{source}: unknown {what}: allowed are {', '.join(allowed)}")
    return table


def _finite(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _int(key: str, value: Any, low: int, high: int | None = None) -> int:
    top = MAX_SEED - 1 if high is None else high
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= top:
        span = f"[{low}, 2**63)" if high is None else f"[{low}, {high}]"
        raise SettingsError(f"{key} = {clipped(repr(value))} is not allowed: an integer in {span}")
    return value


def _merged(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merged(out[key], value)
        else:
            out[key] = value
    return out


def study_variant(data: dict[str, Any], quick: bool, source: str) -> dict[str, Any]:
    """A study file's contents as run: with ``quick``, its ``[quick]`` table's keys replace
    those of ``[study]`` (tables such as ``[quick.worlds.straightway]`` are merged key by
    key; ``name`` becomes ``<name>-quick`` unless given); without, ``[quick]`` is dropped."""
    data = dict(data)
    variant = _table(data.pop("quick", {}), "[quick]", source)
    if not quick:
        return data
    if not variant:
        raise SettingsError(f"--quick: {source} has no [quick] table (what --quick changes)")
    study = _table(data.get("study", {}), "[study]", source)
    variant.setdefault("name", f"{study.get('name', 'study')}-quick")
    data["study"] = _merged(study, variant)
    return data


def parse_spec(data: dict[str, Any], *, quick: bool = False, runs: int | None = None,
               source: str = "sweep file") -> SweepSpec:  # fmt: skip
    """A sweep from the contents of a sweep file; every setting is validated here."""
    for key in data:
        if key not in TOP_KEYS:
            raise SettingsError(
                f"{source}: unknown section [{key}]: allowed are {', '.join(TOP_KEYS)}"
            )
    sw = dict(_table(data.get("sweep", {}), "[sweep]", source))
    variant = _table(data.get("quick", {}), "[quick]", source)
    for key in variant:  # checked whether it is run or not
        if key not in SWEEP_KEYS:
            raise SettingsError(
                f"{source}: unknown key quick.{key}: allowed are {', '.join(SWEEP_KEYS)}"
            )
    if quick:
        if not variant:
            raise SettingsError(f"--quick: {source} has no [quick] table (what --quick changes)")
        for key, value in variant.items():
            sw[key] = value
        if "name" not in variant and isinstance(sw.get("name"), str):
            sw["name"] = f"{sw['name']}-quick"  # apart from the full sweep's runs and record
    for key in sw:
        if key not in SWEEP_KEYS:
            raise SettingsError(
                f"{source}: unknown key sweep.{key}: allowed are {', '.join(SWEEP_KEYS)}"
            )
    if "name" not in sw:
        raise SettingsError(f"{source}: sweep.name is missing")
    worlds = sw.get("world", "straightway")
    worlds = worlds if isinstance(worlds, list) else [worlds]
    if not worlds or not all(isinstance(w, str) for w in worlds):
        raise SettingsError(
            f"sweep.world = {sw.get('world')!r} is not allowed: a scenario name or file, or a "
            "non-empty list of them"
        )
    axes: dict[str, list[Any]] = {"world.name": worlds}
    if "widths" in sw:
        axes["world.width"] = _widths(sw["widths"])
    if "robots" in sw:
        robots = sw["robots"] if isinstance(sw["robots"], list) else [sw["robots"]]
        if len(robots) > MAX_POINTS:
            raise SettingsError(f"sweep.robots is a list of {len(robots)} values; at most "
                                f"{MAX_POINTS} are allowed")  # fmt: skip
        axes["world.robots"] = [_int("sweep.robots", r, 2) for r in robots]
    cases = sw.get("cases", list(PAPER_CASES))
    if not isinstance(cases, list) or not cases:
        raise SettingsError(
            f"sweep.cases = {shown(cases)} is not allowed: a non-empty list of {', '.join(CASES)}"
        )
    if len(cases) > MAX_POINTS:
        raise SettingsError(f"sweep.cases is a list of {len(cases)} values; at most "
                            f"{MAX_POINTS} are allowed")  # fmt: skip
    axes["case.name"] = cases
    #: Where each axis comes from, to name both sides of a conflict.
    given = {"world.name": "sweep.world", "world.width": "sweep.widths",
             "world.robots": "sweep.robots", "case.name": "sweep.cases"}  # fmt: skip
    for key, values in _table(sw.get("axes", {}), "sweep.axes", source).items():
        if key in axes:
            raise SettingsError(f"{source}: {given[key]} and sweep.axes.{key!r} both give "
                                f"{key}: give one of them")  # fmt: skip
        if not isinstance(values, list) or not values:
            raise SettingsError(f"sweep.axes.{key} = {shown(values)} is not allowed: a "
                                "non-empty list")  # fmt: skip
        if len(values) > MAX_POINTS:
            raise SettingsError(f"sweep.axes.{key} is a list of {len(values)} values; at most "
                                f"{MAX_POINTS} are allowed")  # fmt: skip
        axes[key] = values
        given[key] = f"sweep.axes.{key!r}"
    for key, values in axes.items():
        seen: set[str] = set()
        for v in values:
            mark = repr(v)
            if mark in seen:
                raise SettingsError(f"{source}: {given[key]} lists {shown(v)} twice: each value "
                                    "of an axis once")  # fmt: skip
            seen.add(mark)
    settings = flatten(_table(data.get("settings", {}), "[settings]", source))
    for key in settings:
        if key in axes:
            raise SettingsError(f"{source}: [settings] {key!r} and {given[key]} both give "
                                f"{key}: give one of them")  # fmt: skip
    if "trials" in sw:
        if "run.trials" in settings:
            raise SettingsError(f"{source}: sweep.trials and [settings] 'run.trials' both give "
                                "run.trials: give one of them")  # fmt: skip
        settings["run.trials"] = _int("sweep.trials", sw["trials"], 1)
    overrides = {}
    for sel, changes in _table(data.get("overrides", {}), "[overrides]", source).items():
        key, sep, value = sel.partition("=")
        if not sep or key not in axes:
            raise SettingsError(
                f"{source}: overrides.{sel!r} must be AXIS=VALUE with AXIS one of {', '.join(axes)}"
            )
        if value not in {str(v) for v in axes[key]}:
            raise SettingsError(f"{source}: overrides.{sel!r}: {value!r} is not a value of "
                                f"{given[key]} ({', '.join(shown(str(v)) for v in axes[key][:8])}"
                                f"{', ...' if len(axes[key]) > 8 else ''})")  # fmt: skip
        changes = flatten(_table(changes, f"overrides.{sel!r}", source))
        for k in changes:
            if k in axes:
                raise SettingsError(f"{source}: overrides.{sel!r} sets {k}, which {given[k]} "
                                    "gives: give one of them")  # fmt: skip
        overrides[sel] = changes
    file_runs = _int("sweep.runs", sw.get("runs", 4), 1, MAX_RUNS_PER_POINT)
    n_runs = file_runs if runs is None else _int("--runs", runs, 1, MAX_RUNS_PER_POINT)
    name = sw["name"]
    if not isinstance(name, str) or not name.strip() or len(name) > MAX_NAME:
        raise SettingsError(f"sweep.name = {clipped(repr(name))} is not allowed: a non-empty "
                            f"text of at most {MAX_NAME} characters")  # fmt: skip
    if n_runs != file_runs:  # more (or fewer) seeds: a sweep of its own name, own outputs
        name = f"{name}-{n_runs}runs"
    seed = _int("sweep.seed", sw.get("seed", 0), 0)
    if seed + n_runs > MAX_SEED:
        raise SettingsError(
            f"sweep.seed = {seed} is not allowed: the runs use seeds sweep.seed .. sweep.seed "
            f"+ runs - 1, which must stay below 2**63"
        )
    spec = SweepSpec(name=name, axes=axes, runs=n_runs, seed=seed, settings=settings,
                     overrides=overrides)  # fmt: skip
    size = math.prod(len(v) for v in axes.values()) * n_runs
    if size > MAX_RUNS:
        raise SettingsError(f"{source}: the sweep has {size} runs; at most {MAX_RUNS} are allowed")
    from ..model.learners import learner_of
    from ..model.runs.memory import check_memory

    players = set()
    points = spec.points()  # validates every point's settings now, before anything runs
    for point in points:
        check_memory(point)
        players.add((point.case.name, point.learning.learner))
    for case, name in players:  # a learner's missing extra is named before any run
        learner_of(case, name)
    out = dataclasses.replace(spec, notes=reading_notes(spec, points, source))
    object.__setattr__(out, "_points", points)  # the same grid: not made again
    return out


def reading_notes(spec: SweepSpec, points: list[Settings], source: str) -> tuple[str, ...]:
    """Check that each setting the sweep gives is read by one of its runs at least
    (SettingsError naming it and what would read it: a sweep of no run that reads it is a
    mistake), and say of each setting that only some of its runs read which runs those
    are: the others are run once for all its values."""
    from ..model.readers import reading, reads, why_unread

    notes = []
    readings = [reading(p) for p in points]
    for key in spec.given():
        section, _, name = key.partition(".")
        default = getattr(type(getattr(points[0], section))(), name)
        given = [(p, r) for p, r in zip(points, readings, strict=True)
                 if getattr(getattr(p, section), name) != default]  # fmt: skip
        unread = [(p, r) for p, r in given if not reads(p, key, r)]
        if not given or not unread:
            continue
        if len(unread) == len(given):
            p, r = unread[0]
            raise SettingsError(f"{source}: no run of the sweep reads {key}: "
                                f"{why_unread(p, key, r)}")  # fmt: skip
        who = sorted({r.describe() for _, r in unread})
        notes.append(f"{key} is not read by the runs of {'; '.join(who)}: each of those is one "
                     "run for all its values")  # fmt: skip
    return tuple(notes)


def load_spec(path: str | Path, **kw: Any) -> SweepSpec:
    return parse_spec(read_toml(path, "sweep file"), source=str(path), **kw)


#: The two kinds of experiment file: the table each declares itself by, and the command
#: that runs it.
FILE_KINDS = {"sweep": "bodyexp sweep", "study": "bodyexp study"}


def file_kind(path: Path) -> str | None:
    """Whether an experiment file is a sweep or a study (by its [sweep] or [study] table;
    None where it is neither, or cannot be read)."""
    try:
        data = read_toml(path, "experiment file")
    except SettingsError:
        return None
    return next((k for k in FILE_KINDS if isinstance(data.get(k), dict)), None)


def shipped_files(kind: str | None = None) -> dict[str, Path]:
    """The shipped experiment files (of ``kind``: sweep or study), by name."""
    shipped = folder("bodyexp.experiments", "configs")
    files = {p.stem: p for p in sorted(shipped.glob("*.toml"), key=lambda p: p.stem)}
    return {n: p for n, p in files.items() if kind is None or file_kind(p) == kind}


def config_path(name: str, kind: str | None = None) -> Path:
    """A shipped experiment (sim1, sim2, sensitivity) by name, or a path to a file; with
    ``kind`` (sweep or study), a shipped one of another kind is refused naming the
    command that runs it, and a missing one names the shipped ones of that kind."""
    check_path_text(name, "the file")
    shipped = folder("bodyexp.experiments", "configs")
    here = shipped / f"{name}.toml"
    found = here if here.exists() else Path(name) if Path(name).exists() else None
    if found is not None:
        other = file_kind(found) if kind is not None else None
        if other is not None and other != kind:
            raise SettingsError(f"{clipped(name)} is a {other} file, not a {kind}: run it with "
                                f"`{FILE_KINDS[other]} {clipped(name)}`")  # fmt: skip
        return found
    names = ", ".join(shipped_files(kind))
    what = f"shipped {kind} files" if kind else "shipped files"
    raise SettingsError(
        f"{kind or 'experiment'} file {clipped(repr(name))} is not found: no file of that "
        f"name, and not one of the {what} ({names})"
    )

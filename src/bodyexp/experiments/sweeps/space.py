"""One open reading of a study file: a setting and the values it may take, for some
cases and worlds, with the paper's words it reads; parsed and checked in one place for
the readings study and the search."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from ...model.config import ANALYSIS_ONLY, Settings, SettingsError, from_dict
from ..spec import SweepSpec, check_keys, config_path, load_spec, parse_spec

ENTRY_KEYS = ("setting", "values", "cases", "worlds", "paper")
WORLD_KEYS = ("widths", "trials", "paper")


@dataclass(frozen=True)
class Entry:
    name: str
    setting: str
    values: tuple[Any, ...]
    cases: tuple[str, ...]
    worlds: tuple[str, ...]
    paper: str = ""


def _default(setting: str, worlds: tuple[str, ...]) -> Any:
    """Today's default of ``setting``, a known setting (for ``world.name``: the study's
    world itself, which must then be one)."""
    if setting == "world.name":
        if len(worlds) != 1:
            raise SettingsError(f"a reading of world.name names exactly one world (worlds = "
                                f"[...]), not {list(worlds)}")  # fmt: skip
        return worlds[0]
    section, _, key = setting.partition(".")
    return Settings().to_dict()[section][key]


def parse_entry(section: str, name: str, e: Any, cases: list[str],
                worlds: dict[str, dict[str, Any]], source: str,
                two: bool = False) -> Entry:  # fmt: skip
    """``[section.name]`` of a study file; ``two``: exactly two values (a two-level
    factor), else two or more. Every value must be a valid setting, refused naming it."""
    where = f"{section}.{name}"
    if not isinstance(e, dict):
        raise SettingsError(f"{where} = {e!r}: expected a table with setting, values")
    check_keys(e, ENTRY_KEYS, f"{where}.", source)
    setting, values = e.get("setting"), e.get("values")
    if not isinstance(setting, str):
        raise SettingsError(f"{where}.setting is missing: the setting it varies")
    if (not isinstance(values, list) or len(values) < 2 or (two and len(values) != 2)
            or len({repr(v) for v in values}) != len(values)):  # fmt: skip
        count = "two" if two else "two or more"
        raise SettingsError(f"{where}.values = {values!r} is not allowed: {count} different "
                            "values, today's default first")  # fmt: skip
    e_cases = tuple(e.get("cases", cases))
    e_worlds = tuple(e.get("worlds", list(worlds)))
    for w in e_worlds:
        if w not in worlds:
            raise SettingsError(f"{where}.worlds: {w!r} is not allowed: one of "
                                f"{', '.join(worlds)}")  # fmt: skip
    for v in values:
        try:
            if setting == "world.name":
                for w in e_worlds:
                    from_dict({"world.name": v, "world.width": max(worlds[w]["widths"])})
            else:
                from_dict({setting: v})
        except SettingsError as err:
            raise SettingsError(f"{where}: {err}") from None
    default = _default(setting, e_worlds)  # every value is a valid setting by now
    if values[0] != default or isinstance(values[0], bool) != isinstance(default, bool):
        raise SettingsError(f"{where}.values = {values!r} is not allowed: the first value "
                            f"must be today's default of {setting}, {default!r} (a reading "
                            "evaluated before the entry existed ran with it)")  # fmt: skip
    return Entry(name, setting, tuple(values), e_cases, e_worlds, str(e.get("paper", "")))


def flag(st: dict[str, Any], key: str, default: bool = False) -> bool:
    """A true/false key of ``[study]``."""
    value = st.get(key, default)
    if not isinstance(value, bool):
        raise SettingsError(f"study.{key} = {value!r} is not allowed: true or false")
    return value


def parse_worlds(st: dict[str, Any], source: str,
                 keys: tuple[str, ...] = WORLD_KEYS) -> dict[str, dict[str, Any]]:  # fmt: skip
    """``[study.worlds.*]`` of a study file: the screening widths and budget of each world
    and ``paper``, the shipped sweep (sim1, sim2) its held-out runs use (and any of
    ``keys`` more)."""
    worlds = st.get("worlds", {})
    if not isinstance(worlds, dict) or not worlds:
        raise SettingsError(f"{source}: study.worlds is missing (e.g. [study.worlds.straightway])")
    for world, w in worlds.items():
        check_keys(w, keys, f"study.worlds.{world}.", source)
        if "paper" not in w:
            raise SettingsError(f"{source}: study.worlds.{world}.paper is missing: the shipped "
                                "sweep of the held-out runs (sim1, sim2)")  # fmt: skip
        config_path(w["paper"])  # refused here when it is not a sweep
    return worlds


def simulations(worlds: dict[str, dict[str, Any]]) -> tuple[str | None, str | None]:
    """The worlds judged as Simulation 1 and 2: by their held-out sweep (sim1, sim2) or
    name (straightway, crossroad), else in the order of the file."""

    def find(paper: str, name: str) -> str | None:
        return next((w for w, d in worlds.items() if d["paper"] == paper or w == name), None)

    sim1, sim2 = find("sim1", "straightway"), find("sim2", "crossroad")
    rest = [w for w in worlds if w not in (sim1, sim2)]
    if sim1 is None and rest:
        sim1 = rest.pop(0)
    if sim2 is None and rest:
        sim2 = rest.pop(0)
    return sim1, sim2


def sweep_of(name: str, chosen: list[tuple[Any, Any]], world: str, cases: list[str],
             w: dict[str, Any], runs: int, seed: int, *, paper: bool = False,
             quick: bool = False, source: str = "study",
             widths: list[Any] | None = None) -> SweepSpec:  # fmt: skip
    """The sweep ``name`` of one reading in ``world``: ``chosen`` pairs each entry (with
    ``setting``, ``cases``, ``worlds``) with its value. A value for every case is a
    setting, one for some cases an override of those; ``world.name`` picks the scenario;
    the settings that only read stored runs (``run.steps_measure``) are added to the
    sweep's settings. The grid: the screening widths and budget of ``w``, or (``paper``)
    those of its paper sweep (its ``[quick]`` variant with ``quick``), or ``widths`` with
    the screening budget; ``runs`` seeds from ``seed``."""
    common: dict[str, Any] = {}
    per_case: dict[str, dict[str, Any]] = {}
    for entry, value in chosen:
        if world not in entry.worlds:
            continue
        if set(cases) <= set(entry.cases):
            common[entry.setting] = value
        else:
            for c in entry.cases:
                per_case.setdefault(c, {})[entry.setting] = value
    scenario = common.pop("world.name", world)
    for changes in per_case.values():
        changes.pop("world.name", None)
    sweep: dict[str, Any] = {"name": name, "world": scenario, "cases": cases, "runs": runs,
                             "seed": seed}  # fmt: skip
    if paper:
        spec = load_spec(config_path(w["paper"]), quick=quick)
        sweep["widths"] = spec.axes["world.width"]
        sweep["trials"] = spec.settings.get("run.trials", 30000)
    else:
        sweep["widths"] = w["widths"] if widths is None else widths
        if "trials" in w:
            sweep["trials"] = w["trials"]
    analysis = {k: v for k, v in common.items() if k in ANALYSIS_ONLY}
    simulated = {k: v for k, v in common.items() if k not in ANALYSIS_ONLY}
    overrides = {f"case.name={c}": d for c, d in per_case.items()}
    spec = parse_spec({"sweep": sweep, "settings": simulated, "overrides": overrides},
                      source=source)  # fmt: skip
    if analysis:  # read from the same runs
        spec = SweepSpec(spec.name, spec.axes, spec.runs, spec.seed,
                         {**spec.settings, **analysis}, spec.overrides)  # fmt: skip
    return spec

"""Sensitivity studies: one setting varied at a time, over worlds, widths and cases.

A study file (TOML)::

    [study]
    kind = "sensitivity"
    name = "sensitivity"
    runs = 4
    cases = ["A", "B", "C"]

    [study.worlds.straightway]
    widths = [800, 1000, 1500, 2200, 3000]
    trials = 30000

    [study.worlds.crossroad]
    widths = [600, 1000, 1400, 2200]
    trials = 100000

    [settings]                       # the base every variation starts from
    sensing.wall_range = 500.0

    [vary]                           # each key on its own; the others stay at the base
    "sensing.wall_range" = [300, 500, 800]
    "adjustment.rule" = { values = ["boltzmann", "greedy"], cases = ["A"] }

Every (setting, value, world) is a sweep of its own; runs they share run once.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..model.config import SettingsError, flatten, read_toml
from ..model.files import safe_name, write_csv, write_text
from ..model.schemes.registry import PAPER_CASES
from .spec import MAX_POINTS, SweepSpec, check_keys, parse_spec, shown, study_variant
from .storage.store import Store

STUDY_KEYS = ("kind", "name", "runs", "cases", "seed", "worlds")


@dataclass(frozen=True)
class Study:
    name: str
    specs: dict[tuple[str, Any, str], SweepSpec]  # (setting, value, world) -> sweep

    @property
    def keys(self) -> list[str]:
        return list(dict.fromkeys(k for k, _, _ in self.specs))


def parse_study(data: dict[str, Any], source: str = "study file", runs: int | None = None) -> Study:
    check_keys(data, ("study", "settings", "vary"), "", source)
    st = check_keys(data.get("study", {}), STUDY_KEYS, "study.", source)
    worlds = st.get("worlds", {})
    if not worlds:
        raise SettingsError(f"{source}: study.worlds is missing (e.g. [study.worlds.straightway])")
    base = flatten(data.get("settings", {}))
    vary = data.get("vary", {})
    if not vary:
        raise SettingsError(f"{source}: [vary] is empty: name at least one setting to vary")
    name = str(st.get("name", "study"))
    specs = {}
    count = 0
    for key, entry in vary.items():
        values, cases = entry, st.get("cases", list(PAPER_CASES))
        if isinstance(entry, dict):
            unknown = set(entry) - {"values", "cases"}
            if unknown or "values" not in entry:
                raise SettingsError(
                    f"vary.{key} = {entry!r}: expected a list or "
                    "{ values = [...], cases = [...] }"
                )
            values, cases = entry["values"], entry.get("cases", cases)
        if not isinstance(values, list) or not values:
            raise SettingsError(f"vary.{key} = {shown(values)} is not allowed: a non-empty "
                                "list")  # fmt: skip
        count += len(values) * len(worlds)
        if count > MAX_POINTS:
            raise SettingsError(f"{source}: [vary] makes more than {MAX_POINTS} sweeps (values "
                                "times worlds); at most that many are allowed")  # fmt: skip
        for world, w in worlds.items():
            for value in values:
                sweep = {"name": f"{name}/{key}={value}/{world}", "world": world,
                         "widths": w.get("widths"), "cases": cases,
                         "runs": st.get("runs", 4), "seed": st.get("seed", 0)}  # fmt: skip
                if "trials" in w:
                    sweep["trials"] = w["trials"]
                spec = parse_spec({"sweep": sweep, "settings": {**base, key: value}},
                                  source=source, runs=runs)  # fmt: skip
                specs[(key, value, world)] = spec
    return Study(name, specs)


def load_study(path: str | Path, runs: int | None = None, quick: bool = False) -> Study:
    """A sensitivity study file, or (``quick``) its ``[quick]`` variant."""
    data = study_variant(read_toml(path, "study file"), quick, str(path))
    return parse_study(data, str(path), runs)


def summarise(store: Store, study: Study) -> list[dict[str, Any]]:
    """A row per (setting, value, world, case): runs, convergence rate, means, over widths."""
    rows = []
    for (key, value, world), spec in study.specs.items():
        by_case: dict[str, list] = {}
        for s in spec.points():
            keys = {(s.hash, spec.seed + r) for r in range(spec.runs)}
            by_case.setdefault(s.case.name, []).extend(store.runs(keys, against_records=True))
        for case, runs in by_case.items():
            conv = [r for r in runs if r["converged"]]
            rows.append({
                "setting": key, "value": value, "world": world, "case": case,
                "runs": len(runs), "converged": len(conv),
                "rate": len(conv) / len(runs) if runs else float("nan"),
                "trials_to_convergence": float(np.mean([r["trials_to_convergence"] for r in conv]))
                if conv else None,
                "steps_at_convergence": float(np.mean([r["steps_at_convergence"] for r in conv]))
                if conv else None,
            })  # fmt: skip
    return rows


def write_tables(rows: list[dict[str, Any]], study: Study, out: Path) -> list[Path]:
    """<name>.csv and <name>.md: a row per (setting, value, world, case)."""
    out.mkdir(parents=True, exist_ok=True)
    name = safe_name(study.name)
    cols = list(rows[0])
    csv_path = write_csv(out / f"{name}.csv", cols, ([r[c] for c in cols] for r in rows))
    md = ["| setting | value | world | case | converged / runs | trials to convergence | steps |",
          "|---|---|---|---|---:|---:|---:|"]  # fmt: skip
    for r in rows:
        t = "–" if r["trials_to_convergence"] is None else f"{r['trials_to_convergence']:.0f}"
        s = "–" if r["steps_at_convergence"] is None else f"{r['steps_at_convergence']:.1f}"
        md.append(f"| {r['setting']} | {r['value']} | {r['world']} | {r['case']} | "
                  f"{r['converged']} / {r['runs']} | {t} | {s} |")  # fmt: skip
    md_path = write_text(out / f"{name}.md", "\n".join(md) + "\n")
    return [csv_path, md_path]

"""Scenes studies: cases and the ORCA baseline in scenes of any map and number of robots
(beyond the paper's two), each with 95% intervals.

A scenes file (TOML)::

    [study]
    kind = "scenes"
    name = "beyond"
    cases = ["A", "B", "C", "ORCA"]
    runs = 16                  # seeds seed .. seed + runs - 1 per scene and case
    seed = 0
    trials = 30000             # the learners' budget (ORCA plays one trial)

    [settings]                 # optional: for every run (e.g. another learner)
    "learning.learner" = "dqn"

    [[scenes]]
    label = "4-robot crossroad"
    world = "crossroad-4"      # a shipped scenario or a scenario file
    width = 1200               # optional: the scenario's width
    robots = 4                 # optional: for a scenario that makes any number
    settings = { "run.trials" = 60000 }   # optional: this scene's own settings

Each scene is a sweep of its own (resumable like every sweep); runs they share run once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..model.config import SettingsError, flatten, read_toml
from ..model.files import clipped, safe_name, write_csv, write_text
from ..model.registered import BASELINES
from ..model.schemes.registry import PAPER_CASES
from .analysis.points import _bootstrap
from .spec import SweepSpec, check_keys, parse_spec, study_variant
from .storage.store import Store
from .sweeps.baseline import straight_line_bound

STUDY_KEYS = ("kind", "name", "cases", "runs", "seed", "trials")
SCENE_KEYS = ("label", "world", "width", "robots", "settings")
#: Most scenes of a study, and the longest label of a scene or name of a study.
MAX_SCENES = 1000
MAX_LABEL = 200
#: z for a 95% interval.
Z95 = 1.959963984540054


@dataclass(frozen=True)
class Scene:
    label: str
    spec: SweepSpec


@dataclass(frozen=True)
class ScenesStudy:
    name: str
    cases: list[str]
    runs: int
    scenes: list[Scene]

    @property
    def specs(self) -> list[SweepSpec]:
        return [s.spec for s in self.scenes]


def parse_scenes(data: dict[str, Any], source: str = "scenes file") -> ScenesStudy:
    check_keys(data, ("study", "scenes", "settings"), "", source)
    settings = data.get("settings", {})
    if not isinstance(settings, dict):
        raise SettingsError(f"{source}: [settings] must be a table of settings")
    st = check_keys(data.get("study", {}), STUDY_KEYS, "study.", source)
    scenes = data.get("scenes", [])
    if not isinstance(scenes, list) or not scenes:
        raise SettingsError(f"{source}: no [[scenes]]: name at least one scene")
    if len(scenes) > MAX_SCENES:
        raise SettingsError(f"{source}: {len(scenes)} [[scenes]]; at most {MAX_SCENES}")
    name = st.get("name", "scenes")
    if not isinstance(name, str) or not name.strip() or len(name) > MAX_LABEL:
        raise SettingsError(f"{source}: study.name = {clipped(repr(name))} is not allowed: a "
                            f"text of 1 to {MAX_LABEL} characters")  # fmt: skip
    flat = flatten(settings)
    if "trials" in st and "run.trials" in flat:
        raise SettingsError(f"{source}: study.trials and [settings] 'run.trials' both give "
                            "run.trials: give one of them")  # fmt: skip
    cases = st.get("cases", [*PAPER_CASES, *BASELINES])
    out, labels = [], set()
    for k, sc in enumerate(scenes):
        check_keys(sc, SCENE_KEYS, f"scenes[{k}].", source)
        if "world" not in sc or "label" not in sc:
            raise SettingsError(f"{source}: scenes[{k}] needs a label and a world")
        label = sc["label"]
        if not isinstance(label, str) or not label.strip() or len(label) > MAX_LABEL:
            raise SettingsError(f"{source}: scenes[{k}].label = {clipped(repr(label))} is not "
                                f"allowed: a text of 1 to {MAX_LABEL} characters")  # fmt: skip
        if label in labels:
            raise SettingsError(f"{source}: scenes[{k}].label {label!r} is used twice")
        labels.add(label)
        sweep: dict[str, Any] = {"name": f"{name}/{label}", "world": sc["world"],
                                 "cases": cases, "runs": st.get("runs", 16),
                                 "seed": st.get("seed", 0),
                                 "trials": st.get("trials", 30000)}  # fmt: skip
        if "width" in sc:
            sweep["widths"] = [sc["width"]]
        if "robots" in sc:
            sweep["robots"] = sc["robots"]
        own = sc.get("settings", {})
        if not isinstance(own, dict):
            raise SettingsError(f"{source}: scenes[{k}].settings must be a table of settings")
        for key, setting in (("world", "world.name"), ("width", "world.width"),
                             ("robots", "world.robots")):  # fmt: skip
            if key in sc and (setting in flatten(own) or setting in flat):
                where = f"scenes[{k}].settings" if setting in flatten(own) else "[settings]"
                raise SettingsError(f"{source}: scenes[{k}].{key} and {where} {setting!r} "
                                    f"both give {setting}: give one of them")  # fmt: skip
        merged = {**settings, **own}
        if "run.trials" in own or "trials" in own.get("run", {}):
            del sweep["trials"]  # the scene's own budget
        spec = {"sweep": sweep, "settings": merged} if merged else {"sweep": sweep}
        out.append(Scene(label, parse_spec(spec, source=f"{source}: {label}")))
    return ScenesStudy(name, list(cases), out[0].spec.runs, out)


def load_scenes(path: str | Path, quick: bool = False) -> ScenesStudy:
    """A scenes file, or (``quick``) its ``[quick]`` variant."""
    data = study_variant(read_toml(path, "scenes file"), quick, str(path))
    return parse_scenes(data, str(path))


def wilson(k: int, n: int) -> tuple[float, float]:
    """95% Wilson interval of a share k / n."""
    if n == 0:
        return (math.nan, math.nan)
    p = k / n
    d = 1 + Z95**2 / n
    centre = (p + Z95**2 / (2 * n)) / d
    half = Z95 * math.sqrt(p * (1 - p) / n + Z95**2 / (4 * n * n)) / d
    return (max(0.0, centre - half), min(1.0, centre + half))


def summarise(store: Store, study: ScenesStudy) -> list[dict[str, Any]]:
    """A row per (scene, case): robots, runs, share converged (ORCA: reached every goal)
    with its 95% interval, trials to convergence and steps (means over the converged runs,
    95% bootstrap intervals); where runs were evaluated (``run.evaluation_trials``), the
    mean share of evaluation trials in which every robot reached its goal (95% bootstrap
    interval over the runs) and their mean length; the scene's straight-line bound
    (:func:`bodyexp.experiments.sweeps.baseline.straight_line_bound`)."""
    rows = []
    for k, scene in enumerate(study.scenes):
        for j, settings in enumerate(scene.spec.points()):
            keys = {(settings.hash, scene.spec.seed + r) for r in range(scene.spec.runs)}
            runs = store.runs(keys, against_records=True)
            conv = [r for r in runs if r["converged"]]
            trials = np.array([r["trials_to_convergence"] for r in conv], dtype=float)
            steps = np.array([r["steps_at_convergence"] for r in conv], dtype=float)
            ci_ok = len(conv) >= 2
            lo, hi = wilson(len(conv), len(runs))
            row = {"scene": scene.label, "world": settings.world.name,
                   "robots": settings.build_world().robots, "case": settings.case.name,
                   "runs": len(runs), "converged": len(conv),
                   "rate": len(conv) / len(runs) if runs else math.nan,
                   "rate_low": lo, "rate_high": hi}  # fmt: skip
            for key, values in (("trials", trials), ("steps", steps)):
                row[key] = float(values.mean()) if len(conv) else None
                ci = _bootstrap(values, 100 * k + j) if ci_ok else (None, None)
                row[f"{key}_low"], row[f"{key}_high"] = ci
            if settings.case.name in BASELINES:
                row["trials"] = row["trials_low"] = row["trials_high"] = None  # no learning
            evaluated = [r for r in runs if r["eval_trials"] is not None]
            rates = np.array([r["eval_goals"] / r["eval_trials"] for r in evaluated])
            row["greedy_runs"] = len(evaluated)
            row["greedy"] = float(rates.mean()) if len(evaluated) else None
            row["greedy_low"], row["greedy_high"] = (
                _bootstrap(rates, 100 * k + j + 50) if len(evaluated) >= 2 else (None, None)
            )
            lengths = [r["eval_steps"] for r in evaluated if r["eval_steps"] is not None]
            row["greedy_steps"] = float(np.mean(lengths)) if lengths else None
            row["bound"] = straight_line_bound(settings)
            rows.append(row)
    return rows


def write_tables(rows: list[dict[str, Any]], out: Path, name: str) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    name = safe_name(name)
    cols = list(rows[0])
    csv_path = write_csv(out / f"{name}.csv", cols, ([r[c] for c in cols] for r in rows))

    def ci(r, key, fmt):
        if r[key] is None:
            return "–"
        text = format(r[key], fmt)
        if r[f"{key}_low"] is not None:
            text += f" [{format(r[f'{key}_low'], fmt)}, {format(r[f'{key}_high'], fmt)}]"
        return text

    greedy = any(r["greedy_runs"] for r in rows)
    head = ("| scene | robots | case | converged / runs | share [95%] | trials to convergence "
            "[95%] | steps [95%] |")  # fmt: skip
    if greedy:
        head += " greedy success [95%] | greedy steps |"
    md = [head + " straight-line bound |", "|---|---:|---|" + "---:|" * (head.count("|") - 3)]
    for r in rows:
        line = (f"| {r['scene']} | {r['robots']} | {r['case']} | {r['converged']} / {r['runs']} "
                f"| {r['rate']:.2f} [{r['rate_low']:.2f}, {r['rate_high']:.2f}] | "
                f"{ci(r, 'trials', '.0f')} | {ci(r, 'steps', '.1f')} |")  # fmt: skip
        if greedy:
            steps = "–" if r["greedy_steps"] is None else f"{r['greedy_steps']:.1f}"
            line += f" {ci(r, 'greedy', '.2f')} | {steps} |"
        md.append(line + f" {r['bound']} |")
    md_path = write_text(out / f"{name}.md", "\n".join(md) + "\n")
    return [csv_path, md_path]

"""The channel study: designed speech acts against learned symbols, over a channel that
loses and delays messages. A ``learners`` study whose every scene is run at every loss
and delay of the file's ``[channel]`` table, with, for the first ``study.diagnose`` seeds
of every point, the diagnosis of the learned tables (:mod:`bodyexp.model.runs.diagnose`:
the plays with messages dropped and random, the entropy of what is said, the
information between what is heard and what is done), and a figure of success against
loss and delay per case (``study.loss`` and ``study.delay``: the values of
``channel.loss`` and ``channel.delay``). Example::

    [study]
    kind = "channel"
    name = "channel"
    cases = ["A", "B", "C", "F"]
    learners = ["q-table"]
    runs = 64
    trials = 10000
    baseline = false
    diagnose = 16          # seeds a point whose learned tables are diagnosed (0: none)
    loss = [0.0, 0.1, 0.3] # channel.loss of every scene
    delay = [0, 2, 5]      # channel.delay of every scene

    [settings]
    "run.evaluation_trials" = 100

    [[scenes]]
    label = "straightway 800"
    world = "straightway"
    width = 800

Each scene becomes one scene per loss and delay, labelled "<label>, loss L, delay D"
(the labels its hypotheses name). A case that sends nothing (C) does not read the
channel: its runs are computed once for every loss and delay.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..model.errors import SettingsError
from ..model.files import safe_name, write_csv, write_text
from . import learners
from .base import DONE, Outcome, Study, example_of

#: The keys of ``[study]`` that list values of the channel's setting of that name.
CHANNEL_KEYS = ("loss", "delay")
#: The diagnosis's columns, averaged over the diagnosed seeds of a point.
DIAGNOSIS = ("success", "success_dropped", "success_random", "speech_share", "speech_entropy",
             "information", "obeyed")  # fmt: skip
#: Most values of a channel setting, and most diagnosed seeds a point.
MAX_VALUES = 20
MAX_DIAGNOSE = 1000


def grid(data: dict[str, Any], source: str) -> dict[str, list]:
    """The file's ``study.loss`` and ``study.delay``, checked: each setting's values."""
    table = data.get("study", {})
    out = {}
    for key in CHANNEL_KEYS:
        values = table.get(key, [0])
        if not isinstance(values, list) or not values or len(values) > MAX_VALUES:
            raise SettingsError(f"{source}: study.{key} = {values!r} is not allowed: a list "
                                f"of 1 to {MAX_VALUES} values of channel.{key}")  # fmt: skip
        if len(set(map(repr, values))) != len(values):
            raise SettingsError(f"{source}: study.{key} names a value twice")
        out[key] = values
    return out


def _diagnosed(data: dict[str, Any], source: str) -> int:
    n = data.get("study", {}).get("diagnose", 0)
    if isinstance(n, bool) or not isinstance(n, int) or not 0 <= n <= MAX_DIAGNOSE:
        raise SettingsError(f"{source}: study.diagnose = {n!r} is not allowed: an integer in "
                            f"0..{MAX_DIAGNOSE}")  # fmt: skip
    return n


def label(scene: str, loss, delay) -> str:
    return f"{scene}, loss {loss:g}, delay {delay:g}"


def expand(data: dict[str, Any], source: str) -> dict[str, Any]:
    """The ``learners`` study this file is: every scene at every loss and delay."""
    g = grid(data, source)
    _diagnosed(data, source)
    scenes = data.get("scenes", [])
    if not isinstance(scenes, list) or not scenes:
        raise SettingsError(f"{source}: no [[scenes]]: name at least one scene")
    out = []
    for sc in scenes:
        if not isinstance(sc, dict) or not isinstance(sc.get("label"), str):
            raise SettingsError(f"{source}: every [[scenes]] needs a label")
        own = sc.get("settings", {})
        if not isinstance(own, dict):
            raise SettingsError(f"{source}: scene {sc['label']!r}: settings must be a table")
        for loss, delay in itertools.product(g["loss"], g["delay"]):
            settings = {**own, "channel.loss": loss, "channel.delay": delay}
            out.append({**sc, "label": label(sc["label"], loss, delay), "settings": settings})
    own = ("kind", "diagnose", *CHANNEL_KEYS)
    study = {k: v for k, v in data.get("study", {}).items() if k not in own}
    rest = {k: v for k, v in data.items() if k not in ("study", "scenes")}
    return {**rest, "study": study, "scenes": out}


def diagnoses(study: learners.LearnersStudy, seeds: int) -> list[dict[str, Any]]:
    """A row per scene and learning case of the tables: the diagnosis of the first
    ``seeds`` seeds' learned tables (each run learned again from its settings and
    seed), averaged."""
    from ..model.runs.diagnose import diagnose_run

    part = study.parts.get("q-table")
    if part is None or seeds == 0:
        return []
    rows = []
    for sc in part.scenes:
        for settings in sc.spec.points():
            if settings.case.name not in study.cases:
                continue
            s = settings.normalised()
            found = [diagnose_run(s, sc.spec.seed + k).to_dict()
                     for k in range(min(seeds, sc.spec.runs))]  # fmt: skip
            row = {"scene": sc.label, "case": s.case.name, "seeds": len(found)}
            for key in DIAGNOSIS:
                vals = [d[key] for d in found if d[key] is not None]
                row[key] = float(np.mean(vals)) if vals else None
            rows.append(row)
    return rows


def write_diagnoses(rows: list[dict[str, Any]], name: str, out: Path) -> list[Path]:
    if not rows:
        return []
    base = safe_name(name)
    cols = list(rows[0])
    files = [write_csv(out / f"{base}-diagnosis.csv", cols, ([r[c] for c in cols] for r in rows))]

    def f(v, spec=".2f"):
        return "–" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, spec)

    md = [f"# {name}: is the communication real?", "",
          "The learned tables of the first seeds of every point, each played without learning "
          "as learned, with every message dropped and with every message's content random "
          "(greedy success of each play); how much of the decisions is speech and the entropy "
          "of what is said (bits); the mutual information between the message a deciding "
          "robot hears and the action it takes (bits); for requests, the share obeyed. Means "
          "over the seeds diagnosed (exploration numbers).", "",
          "| scene | case | seeds | success | dropped | random | speech | entropy | "
          "information | obeyed |",
          "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]  # fmt: skip
    for r in rows:
        md.append(f"| {r['scene']} | {r['case']} | {r['seeds']} | {f(r['success'])} | "
                  f"{f(r['success_dropped'])} | {f(r['success_random'])} | "
                  f"{f(r['speech_share'])} | {f(r['speech_entropy'])} | "
                  f"{f(r['information'], '.3f')} | {f(r['obeyed'])} |")  # fmt: skip
    files.append(write_text(out / f"{base}-diagnosis.md", "\n".join(md) + "\n"))
    return files


def run(data, source, out, runner, options) -> Outcome:
    expanded = expand(data, source)
    outcome = learners.run(expanded, source, out, runner, options)
    if outcome.code != DONE:
        return outcome
    study = learners.parse_learners(expanded, source)
    with runner.store() as store:
        rows = learners.rows_of(store, study)
    g = grid(data, source)
    scenes = [sc["label"] for sc in data["scenes"]]
    by_label = {(r["scene"], r["case"]): r for r in rows if r["learner"] == "q-table"}
    points = {}
    for scene, loss, delay, case in itertools.product(scenes, g["loss"], g["delay"], study.cases):
        r = by_label.get((label(scene, loss, delay), case))
        if r is not None:
            points[scene, loss, delay, case] = (r["greedy"], r["greedy_low"], r["greedy_high"])
    from ..views.figures import plot_channel

    figs = plot_channel(points, scenes, g["loss"], g["delay"], study.cases, out, study.name)
    n = _diagnosed(data, source)
    if n:
        runner.say(f"{study.name}: diagnosing the learned tables of {n} seeds a point")
    diag = write_diagnoses(diagnoses(study, n), study.name, out)
    return Outcome(DONE, [*outcome.files, *figs, *diag], outcome.summary, outcome.notes)


def hypotheses(data, source):
    return learners.parse_hypotheses(expand(data, source), source)


def judge(data, source, store, hyps, complete: bool = False):
    return learners.judge(expand(data, source), source, store, hyps, complete)


STUDY = Study(
    kind="channel",
    title="designed speech acts against learned symbols over a channel that loses and delays",
    run=run,
    format=example_of(__doc__),
    hypotheses=hypotheses,
    judge=judge,
)

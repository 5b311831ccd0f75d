"""The contracts a learner and a communication scheme keep, for a user's own as for the
project's: run them on a new part before trusting its numbers (as PettingZoo ships its
API test for environments). The project's own tests call these on every registered part.

    from bodyexp.testing import check_learner, check_scheme

    check_learner("my-learner")   # a name of learning.learner, its extra installed
    check_scheme("F")             # a name of case.name

Each raises :class:`ContractError` naming the first broken promise, and returns what it
measured (to print or to keep)."""

from __future__ import annotations

import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from .model.config import Settings
from .model.errors import SettingsError
from .model.learners.results import RunResult
from .model.runs.run import run
from .model.schemes import scheme as scheme_of
from .model.words import OUTCOMES

#: Two robots in lanes far apart: their paths never meet, so any learner that learns
#: at all drives both to their goals.
LANES = """
# two robots in lanes far apart: their paths never meet
[scenario]
name = "lanes"
size = [3000, 3000]

[[robots]]
start = [500, 750]
goal = [2500, 750]

[[robots]]
start = [500, 2250]
goal = [2500, 2250]
"""


class ContractError(AssertionError):
    """A part broke one of its contract's promises (the message says which)."""


def _require(ok: bool, what: str) -> None:
    if not ok:
        raise ContractError(what)


def check_records(result: RunResult) -> None:
    """A run's records agree with themselves and with the run: one row per trial, known
    outcomes, no trial longer than ``run.max_steps``, per-robot counts that are counts, a
    convergence that is the end of a streak of goal trials."""
    r, s = result.records, result.settings
    n = len(r)
    _require(n == result.trials_run and n <= s.run.trials,
             f"{n} trials recorded of a budget of {s.run.trials}")  # fmt: skip
    for name, col in r.columns.items():
        _require(len(col) == n, f"records column {name} has {len(col)} rows, not {n}")
    out = r["outcome"]
    _require(bool(((out >= 0) & (out < len(OUTCOMES))).all()), "an outcome code is not known")
    _require(bool(((r["steps"] >= 1) & (r["steps"] <= s.run.max_steps)).all()),
             f"a trial's steps lie outside 1..run.max_steps = {s.run.max_steps}")  # fmt: skip
    for name, col in r.columns.items():
        if np.issubdtype(col.dtype, np.integer) and name != "outcome":
            _require(bool((col >= 0).all()), f"records column {name} holds a negative count")
    t = result.trials_to_convergence
    if t is not None:
        streak = s.run.convergence_streak
        _require(streak <= t <= n, f"convergence at trial {t} outside {streak}..{n}")
        _require(bool((out[t - streak : t] == OUTCOMES.index("goal")).all()),
                 f"convergence at trial {t} does not end {streak} goal trials")  # fmt: skip


def _same(a: RunResult, b: RunResult, what: str) -> None:
    for col in a.records.columns:
        _require(np.array_equal(a.records[col], b.records[col]),
                 f"{what}: records column {col} differ between two runs of one seed")  # fmt: skip
    _require(a.evaluation == b.evaluation, f"{what}: the evaluations differ for one seed")


def check_learner(name: str, *, trials: int = 3000, folder: str | Path | None = None) -> dict:
    """The learner ``name`` (a value of ``learning.learner``) keeps its contract:

    1. it learns: in two lanes that never meet, its greedy policy reaches both goals in
       at least 18 of 20 evaluation trials, in under 60 steps (the straight line at full
       speed is about 47) within ``trials`` trials;
    2. a run is a function of its settings and seed: one seed twice gives the same
       records and evaluation, another seed other records;
    3. its records agree with themselves (:func:`check_records`);
    4. it reads its own settings section, and a run of it refuses another learner's.

    Raises SettingsError when its extra is not installed, ContractError on a broken
    promise; returns the lanes run's evaluation."""
    from .model.learners import learner
    from .model.registered import DECLARED

    learner(name)  # SettingsError naming the extra when it is missing
    declared = DECLARED[name]
    with tempfile.TemporaryDirectory() if folder is None else _kept(folder) as tmp:
        lanes = Path(tmp) / "lanes.toml"
        lanes.write_text(LANES, encoding="utf-8")
        s = Settings().replace(**{"learning.learner": name, "world.name": str(lanes),
                                  "case.name": "C", "run.trials": trials,
                                  "run.evaluation_trials": 20})  # fmt: skip
        r = run(s, 0)
    ev = r.evaluation
    _require(ev is not None and ev.trials == 20, f"{name}: no evaluation of 20 trials")
    _require(ev.goals >= 18, f"{name}: reaches both goals of lanes that never meet in {ev.goals} "
             "of 20 greedy trials (needs 18)")  # fmt: skip
    _require(ev.steps is not None and ev.steps < 60,
             f"{name}: takes {ev.steps} steps where the straight line takes about 47")  # fmt: skip
    check_records(r)

    s = Settings().replace(**{"learning.learner": name, "case.name": "A", "world.width": 2400,
                              "run.trials": 150, "run.evaluation_trials": 10})  # fmt: skip
    a, b, c = run(s, 3), run(s, 3), run(s, 4)
    _same(a, b, name)
    _require(not np.array_equal(a.records["steps"], c.records["steps"]),
             f"{name}: seeds 3 and 4 give the same trials")  # fmt: skip
    for x in (a, c):
        check_records(x)

    others = [d for d in DECLARED.values() if d.section and d.name != name and d.learns]
    if others:
        other = others[0]
        key = _first_key(other.section)
        changed = _changed(s, key)
        try:
            s.replace(**{key: changed}).check_read()
        except SettingsError:
            pass
        else:
            raise ContractError(f"{name}: a run accepts {key}, which only {other.name} reads")
    if declared.section:
        key = _first_key(declared.section)
        _require(s.reads(key), f"{name}: its runs do not read its own setting {key}")
    return {"learner": name, "lanes": ev.to_dict(), "trials_run": a.trials_run}


def check_scheme(name: str) -> dict:
    """The communication scheme of case ``name`` keeps its contract:

    1. its declaration sizes the state and the actions it says (a speech scheme has
       more actions than moving alone; a scheme that sends nothing adds nothing to the
       state);
    2. a run of it is a function of its settings and seed, its records agree with
       themselves;
    3. it says what it declares: a scheme with speech actions sends requests in a run of
       300 trials, one without sends none;
    4. it reads what it declares: a scheme that sends nothing refuses a changed
       ``case.request_lifetime``.

    Returns the run's counts."""
    from .model.loop.spaces import n_actions, state_shape

    sch = scheme_of(name)
    s = Settings().replace(**{"case.name": name, "world.width": 1200, "run.trials": 300})
    silent = Settings().replace(**{"case.name": "C"})
    declared = sch.n_actions(s.case.symbols)
    _require(n_actions(s) == declared, f"case {name}: {n_actions(s)} actions in the "
             f"compiled loop, {declared} declared")  # fmt: skip
    if sch.message == "none":
        _require(state_shape(s) == state_shape(silent),
                 f"case {name} sends nothing yet its state differs from case C's")  # fmt: skip
    else:
        _require(np.prod(state_shape(s)) > np.prod(state_shape(silent)),
                 f"case {name} sends {sch.message} messages that no state holds")  # fmt: skip
    a, b = run(s, 5), run(s, 5)
    _same(a, b, f"case {name}")
    check_records(a)
    sent = a.records.total("requests_sent")
    if sch.speech:
        _require(sent > 0, f"case {name} has speech actions but sent no request in 300 trials")
    else:
        _require(sent == 0, f"case {name} has no speech actions but sent {sent} requests")
    if sch.message == "none":
        try:
            value = _changed(s, "case.request_lifetime")
            s.replace(**{"case.request_lifetime": value}).check_read()
        except SettingsError:
            pass
        else:
            raise ContractError(f"case {name} sends nothing, yet accepts case.request_lifetime")
    return {"case": name, "requests_sent": sent, "trials_run": a.trials_run}


def _first_key(section: str) -> str:
    from .model.config import describe

    return next(key for key, *_ in describe() if key.startswith(section + "."))


def _changed(s: Settings, key: str) -> Any:
    """A valid value of ``key`` other than its current one."""
    from .model import readers

    section, field = key.split(".", 1)
    value = getattr(getattr(s, section), field)
    meta = readers.declaration(s, key)
    if meta.get("choices"):
        return next(c for c in meta["choices"] if c != value)
    if isinstance(value, bool):
        return not value
    lo, hi = meta.get("lo"), meta.get("hi")
    if isinstance(value, int):
        return value + 1 if hi is None or value + 1 <= hi else value - 1
    step = (hi - lo) / 7 if lo is not None and hi is not None and hi < 1e12 else 0.5
    return value + step if hi is None or value + step <= hi else value - step


class _kept:
    """A folder of the caller's, as the temporary one is used (a context manager)."""

    def __init__(self, folder: str | Path):
        self.folder = Path(folder)

    def __enter__(self) -> str:
        self.folder.mkdir(parents=True, exist_ok=True)
        return str(self.folder)

    def __exit__(self, *exc) -> None:
        return None

"""What every value read from a results database must be.

A database may come from anyone: a colleague, a corrupted disk, a crafted file. Every
cell is checked when it is read (its type, its range, a known code, a finite number) and
against the other cells of its row (a converged run has a trial of convergence within its
trials; its outcomes add up to its trials); a records blob is checked against the run's
stored counts before it is decompressed. A bad value is a :class:`BadValue` that names the
table, the row and the column: never a traceback, never a wrong value shown as right.
"""

from __future__ import annotations

import functools
import io
import json
import math
import re
import zipfile
from datetime import UTC, datetime
from typing import Any

import numpy as np

from ...model.config import ADJUSTMENT_RULES, CASES, RunSettings, from_dict
from ...model.errors import SettingsError
from ...model.keys import KEY_VERSION, key, key_v1
from ...model.learners import BASELINES
from ...model.learners.results import Records
from ...model.records import rec_float, rec_int
from ...model.words import GOAL, MOVE_NAMES, OUTCOMES
from ...model.world.world import MAX_ROBOTS

#: Bounds of the counts a run may hold (a run's trials are at most run.trials' limit).
MAX_TRIALS = 10**9
MAX_COUNT = 2**62
MAX_TEXT = 10_000
MAX_SPEC_POINTS = 1_000_000
#: The trials a learning run played per call of its compiled loop in bodyexp 0.3.0 and
#: before (whose runs converging on a chunk's last trial ran on to the budget).
LEGACY_CHUNK = 1000


class BadValue(Exception):
    """A value of a database that is not what it must be; the message names where."""


def where(table: str, row: Any, column: str) -> str:
    return f"table {table}, row {row}, column {column}"


def _bad(table: str, row: Any, column: str, value: Any, expected: str) -> BadValue:
    shown = repr(value)
    if len(shown) > 60:
        shown = shown[:57] + "..."
    return BadValue(f"{where(table, row, column)}: {shown} is not {expected}")


def integer(table, row, column, value, lo: int = 0, hi: int = MAX_COUNT) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise _bad(table, row, column, value, f"an integer in [{lo}, {hi}]")
    return value


def number(table, row, column, value, lo: float = 0.0, hi: float = 1e15) -> float:
    if (isinstance(value, bool) or not isinstance(value, (int, float))
            or not math.isfinite(value) or not lo <= value <= hi):  # fmt: skip
        raise _bad(table, row, column, value, f"a finite number in [{lo:g}, {hi:g}]")
    return float(value)


def text(table, row, column, value, pattern: str | None = None, limit: int = MAX_TEXT) -> str:
    if not isinstance(value, str) or len(value) > limit:
        raise _bad(table, row, column, value, f"a text of at most {limit} characters")
    if pattern is not None and not re.fullmatch(pattern, value):
        raise _bad(table, row, column, value, f"a text of the form {pattern}")
    return value


def choice(table, row, column, value, allowed) -> str:
    if value not in allowed:
        raise _bad(table, row, column, value, f"one of {', '.join(map(str, allowed))}")
    return value


#: The years a stored time may fall in (bodyexp writes the UTC time of the machine).
FIRST_YEAR = 2020


def timestamp(table, row, column, value) -> datetime:
    """A stored time: ISO, with its UTC offset (as bodyexp writes it), in a year from
    :data:`FIRST_YEAR` to the next."""
    text(table, row, column, value, limit=64)
    try:
        t = datetime.fromisoformat(value)
    except ValueError:
        raise _bad(table, row, column, value, "an ISO date and time") from None
    if t.tzinfo is None or t.utcoffset() is None:
        raise _bad(table, row, column, value, "a time with its UTC offset (e.g. +00:00)")
    last = datetime.now(UTC).year + 1
    if not FIRST_YEAR <= t.year <= last:
        raise _bad(table, row, column, value, f"a time in the years {FIRST_YEAR} to {last}")
    return t


def json_value(table, row, column, value) -> Any:
    text(table, row, column, value, limit=10**7)
    try:
        return json.loads(value, parse_constant=_no_constant)
    except (ValueError, RecursionError):
        raise _bad(table, row, column, value, "valid JSON (without NaN or Infinity)") from None


def _no_constant(name: str):
    raise ValueError(name)


@functools.lru_cache(maxsize=4096)
def _settings_of(settings_text: str):
    """The settings a stored text holds, checked (SettingsError if not): the runs of a
    point share one text, which is checked once."""
    return from_dict(json.loads(settings_text), world=False)


def scenario_variants(scenario_text: str) -> tuple[str, ...]:
    """The texts a stored scenario may have had when its run's key of version 1 was
    taken: its own, and, for a run stored before the scenario's bytes were kept as they
    are, the same text with Windows line ends."""
    if "\n" in scenario_text and "\r\n" not in scenario_text:
        return scenario_text, scenario_text.replace("\n", "\r\n")
    return (scenario_text,)


@functools.lru_cache(maxsize=4096)
def keys_of(settings_text: str, scenario_text: str, version: int = KEY_VERSION) -> tuple[str, ...]:
    """The keys a run of these stored settings and scenario text may have (of
    ``version``: 2, the settings it reads, :func:`bodyexp.model.keys.key`; 1, those of
    bodyexp 0.3.0 and before, for each of :func:`scenario_variants`)."""
    s = _settings_of(settings_text)
    if version == KEY_VERSION:
        return (key(s, scenario_text),)
    return tuple(key_v1(s, text) for text in scenario_variants(scenario_text))


@functools.lru_cache(maxsize=4096)
def _normalised_text(settings_text: str) -> str:
    return json.dumps(_settings_of(settings_text).normalised().to_dict(), sort_keys=True)


def _normalised_dict(settings_text: str) -> dict[str, Any]:
    """A run's stored settings with every one it does not read at its default."""
    return json.loads(_normalised_text(settings_text))


@functools.lru_cache(maxsize=4096)
def key_now(settings_text: str, scenario_text: str, stored: str) -> str:
    """The key (of version 2) of a run stored with a key of version 1, ``stored``: in the
    scenario text its old key was taken of."""
    s = _settings_of(settings_text)
    for text in scenario_variants(scenario_text):
        if key_v1(s, text) == stored:
            return key(s, text)
    return key(s, scenario_text)


def run_row(row: dict[str, Any], settings_text: Any, scenario_text: Any = None,
            keys: int = KEY_VERSION) -> tuple[dict[str, Any], dict[str, Any]]:  # fmt: skip
    """A row of the runs table (columns by name) and its settings, checked, each cell on
    its own and against the others: the settings hash is the run's key of the stored
    settings and scenario (when ``scenario_text`` is given; of version ``keys``, and then
    given as the key of version 2), the world, width, case and rule are
    the settings', the counts are within the settings' budget and bounds, a convergence
    is one the convergence test can give, the run finished after it started. Returns
    the row with ``outcomes`` and ``request_types`` parsed, and the settings."""
    t = "runs"
    rid = row.get("id")
    integer(t, rid, "id", rid, 1)
    r = rid
    text(t, r, "settings_hash", row["settings_hash"], r"[0-9a-f]{16}")
    integer(t, r, "seed", row["seed"], 0, 2**63 - 1)
    text(t, r, "version", row["version"], r"[0-9A-Za-z.+_-]{1,40}")
    started = timestamp(t, r, "started", row["started"])
    if timestamp(t, r, "finished", row["finished"]) < started:
        raise _bad(t, r, "finished", row["finished"], f"a time after the run's start "
                   f"({row['started']} in column started)")  # fmt: skip
    choice(t, r, "status", row["status"], ("done",))
    text(t, r, "world", row["world"], limit=4096)
    number(t, r, "width", row["width"], 1e-9, 1e7)
    choice(t, r, "case_name", row["case_name"], CASES)
    choice(t, r, "rule", row["rule"], ADJUSTMENT_RULES)
    integer(t, r, "converged", row["converged"], 0, 1)
    trials = integer(t, r, "trials_run", row["trials_run"], 1, MAX_TRIALS)
    for c in ("env_steps", "decisions", "requests_sent", "requests_accepted"):
        integer(t, r, c, row[c])
    number(t, r, "seconds", row["seconds"], 0.0, 1e9)
    integer(t, r, "robots", row["robots"], 2, MAX_ROBOTS)
    settings = json_value(t, r, "settings", settings_text)
    try:
        s = _settings_of(settings_text)  # the text is valid JSON (checked above)
    except SettingsError as e:
        raise BadValue(f"{where(t, r, 'settings')}: {e}") from None
    for column, value in (("world", s.world.name), ("width", s.world.width),
                          ("case_name", s.case.name), ("rule", s.adjustment.rule)):  # fmt: skip
        if row[column] != value:
            raise _bad(t, r, column, row[column],
                       f"the run's setting ({value!r} in column settings)")  # fmt: skip
    if scenario_text is not None:
        text(t, r, "scenario", scenario_text, limit=10**7)
        hashes = keys_of(settings_text, scenario_text, keys)
        if row["settings_hash"] not in hashes:
            want = f"the key of the run's settings and scenario ({hashes[0]})"
            raise _bad(t, r, "settings_hash", row["settings_hash"], want)
        if keys != KEY_VERSION:
            row = {**row, "settings_hash": key_now(settings_text, scenario_text,
                                                   row["settings_hash"])}  # fmt: skip
    baseline = s.case.name in BASELINES
    if baseline and trials != 1:  # a baseline plays one trial, whatever run.trials says
        raise _bad(t, r, "trials_run", trials, f"1 (case {s.case.name} plays one trial)")
    if trials > s.run.trials:
        raise _bad(t, r, "trials_run", trials,
                   f"at most the run's budget ({s.run.trials} in column settings)")  # fmt: skip
    most = s.run.max_steps
    integer(t, r, "env_steps", row["env_steps"], trials, trials * most)
    for c in ("decisions", "requests_sent", "requests_accepted"):
        integer(t, r, c, row[c], 0, row["robots"] * row["env_steps"])
    ttc, sac = row["trials_to_convergence"], row["steps_at_convergence"]
    if row["converged"]:
        # a baseline, which does not learn, "converges" when its one trial reaches the goals
        streak = 1 if baseline else s.run.convergence_streak
        integer(t, r, "trials_to_convergence", ttc, 1, trials)
        if ttc < streak:
            raise _bad(t, r, "trials_to_convergence", ttc, f"at least the convergence streak "
                       f"({streak} in column settings)")  # fmt: skip
        number(t, r, "steps_at_convergence", sac, 1.0, float(most))
        # bodyexp 0.3.0 and earlier missed the stop when the convergence fell on the last
        # trial of a chunk of LEGACY_CHUNK trials, and ran the whole budget
        legacy = ttc % LEGACY_CHUNK == 0 and trials == s.run.trials
        if s.run.stop_at_convergence and trials != ttc and not legacy:
            raise _bad(t, r, "trials_run", trials, f"the trial of convergence ({ttc}): the run "
                       "stops there (run.stop_at_convergence in column settings)")  # fmt: skip
    else:
        if trials != s.run.trials and not baseline:
            raise _bad(t, r, "trials_run", trials, f"the run's budget ({s.run.trials} in column "
                       "settings): a run that did not converge runs all its trials")  # fmt: skip
        if ttc is not None:
            raise _bad(t, r, "trials_to_convergence", ttc, "empty (the run did not converge)")
        if sac is not None:
            raise _bad(t, r, "steps_at_convergence", sac, "empty (the run did not converge)")
    outcomes = json_value(t, r, "outcomes", row["outcomes"])
    if (not isinstance(outcomes, dict) or not set(outcomes) <= set(OUTCOMES)
            or not all(isinstance(v, int) and not isinstance(v, bool) and v >= 0
                       for v in outcomes.values())
            or sum(outcomes.values()) != trials):  # fmt: skip
        raise _bad(t, r, "outcomes", row["outcomes"], f"counts of {', '.join(OUTCOMES)} that add "
                   f"up to the run's {trials} trials")  # fmt: skip
    types = json_value(t, r, "request_types", row["request_types"])
    counts = ("sent", "seen", "accepted")
    if (not isinstance(types, dict) or not set(types) <= set(MOVE_NAMES)
            or not all(isinstance(v, dict) and set(v) == set(counts)
                       and all(isinstance(v[c], int) and not isinstance(v[c], bool)
                               and 0 <= v[c] <= MAX_COUNT for c in counts)
                       for v in types.values())):  # fmt: skip
        raise _bad(
            t,
            r,
            "request_types",
            row["request_types"],
            f"counts sent/seen/accepted per requested move ({', '.join(MOVE_NAMES)})",
        )
    if keys != KEY_VERSION:  # a run keyed the old way: its settings as it was run
        settings = _normalised_dict(settings_text)
    return {**row, "outcomes": outcomes, "request_types": types}, settings


#: The plays of a learned policy an evaluation row names: its most probable or
#: highest-valued action ("greedy", ``run.evaluation_temperature`` 0), Boltzmann at that
#: temperature ("boltzmann"), a policy learner's own draws ("sampled").
GREEDY, BOLTZMANN, SAMPLED = "greedy", "boltzmann", "sampled"


def primary_play(temperature: float) -> str:
    """The play of ``run.evaluation_temperature``."""
    return GREEDY if not temperature else BOLTZMANN


def evaluations(run_id: int, settings: dict[str, Any], case: str,
                plays: list[tuple]) -> dict[str, Any]:  # fmt: skip
    """A run's rows of the evaluations table ((rowid, play, trials, goals, steps); play
    None in a file of one play a run), checked against the run's settings: a run has the
    play of its ``run.evaluation_temperature`` iff its ``run.evaluation_trials`` is not 0
    and its learner evaluates (not the ORCA baseline), and a policy learner's run the
    "sampled" play too; no other row. Returned as the run's ``eval_*`` and
    ``eval_sampled_*`` columns."""
    from ...model.registered import DECLARED, playing

    run = settings.get("run", {})
    want = 0 if case in BASELINES else run.get("evaluation_trials", 0)
    primary = primary_play(run.get("evaluation_temperature", 0.0))
    learner = settings.get("learning", {}).get("learner", "q-table")
    declared = DECLARED.get(playing(case, learner))
    expected = [primary] + ([SAMPLED] if want and declared is not None and declared.samples
                            else [])  # fmt: skip
    by_play: dict[str, tuple] = {}
    for rowid, play, trials, goals, steps in plays:
        play = primary if play is None else play
        if play not in expected or play in by_play:
            raise _bad("evaluations", rowid, "play", play,
                       f"one of the run's plays ({', '.join(expected)}), once each"
                       if want else "a row of a run with an evaluation")  # fmt: skip
        by_play[play] = (trials, goals, steps)
    out = _evaluation(run_id, run, want, *by_play.get(primary, (None, None, None)))
    if SAMPLED in expected:
        if SAMPLED not in by_play and by_play:
            raise BadValue(f"table evaluations has no {SAMPLED} row for run {run_id}, a "
                           "policy learner's")  # fmt: skip
        got = _evaluation(run_id, run, want, *by_play.get(SAMPLED, (None, None, None)))
        out.update({f"eval_sampled_{k[5:]}": v for k, v in got.items()})
    else:
        out.update({"eval_sampled_trials": None, "eval_sampled_goals": None,
                    "eval_sampled_steps": None})  # fmt: skip
    return out


def _evaluation(run_id: int, run: dict[str, Any], want: int, trials: Any, goals: Any,
                steps: Any) -> dict[str, Any]:  # fmt: skip
    """One play's row, checked against the run's ``run.evaluation_trials`` (``want``)."""
    t = "evaluations"
    if trials is None and goals is None and steps is None:
        if want:
            raise BadValue(f"table {t} has no row for run {run_id}, whose run.evaluation_trials is "
                           f"{want}")  # fmt: skip
        return {"eval_trials": None, "eval_goals": None, "eval_steps": None}
    if isinstance(trials, bool) or trials != want or not want:
        raise _bad(t, run_id, "trials", trials,
                   f"the run's run.evaluation_trials ({want})" if want
                   else "empty (the run has no evaluation)")  # fmt: skip
    integer(t, run_id, "goals", goals, 0, trials)
    if goals == 0:
        if steps is not None:
            raise _bad(t, run_id, "steps", steps, "empty (no trial reached every goal)")
    else:
        number(t, run_id, "steps", steps, 1.0, float(run.get("max_steps", RunSettings().max_steps)))
    return {"eval_trials": trials, "eval_goals": goals,
            "eval_steps": None if steps is None else float(steps)}  # fmt: skip


def records(blob: Any, run_id: int, trials: int, robots: int,
            memory: int | None = None, run: Any = None) -> dict[str, np.ndarray]:  # fmt: skip
    """A run's per-trial records from its blob, checked against the run's counts before
    anything is decompressed: the columns of ``robots`` robots, ``trials`` rows each, no
    member larger than that, known outcome codes, finite returns; ``memory`` bytes (when
    given) must hold the decompressed columns. Given the run's checked row (``run``, a
    :class:`~bodyexp.experiments.storage.store.StoredRun`), the records must also agree with it
    (:func:`records_agree`)."""
    t, c = "trials", "records"
    if not isinstance(blob, bytes):
        raise _bad(t, run_id, c, type(blob).__name__, "a blob (bytes)")
    ints, floats = rec_int(robots), rec_float(robots)
    need = trials * 8 * (len(ints) + len(floats))
    if memory is not None and need > memory:
        raise BadValue(f"{where(t, run_id, c)}: {trials} trials need {need / 2**30:.3g} GiB, "
                       f"more than the {memory / 2**30:.3g} GiB of memory available")  # fmt: skip
    try:
        z = zipfile.ZipFile(io.BytesIO(blob))
        infos = z.infolist()
    except (zipfile.BadZipFile, ValueError, OSError, EOFError):
        raise BadValue(f"{where(t, run_id, c)}: not a records archive (a damaged blob)") from None
    names = [i.filename for i in infos]
    want = [f"{n}.npy" for n in (*ints, *floats)]
    if sorted(names) != sorted(want):
        theirs = sum(1 for n in names if re.fullmatch(r"decisions_\d+\.npy", n))
        if theirs != robots and sorted(names) == sorted(
            f"{n}.npy" for n in (*rec_int(theirs), *rec_float(theirs))
        ):
            raise BadValue(f"{where('runs', run_id, 'robots')}: {robots} is not the number of "
                           f"robots of the run's records ({theirs})")  # fmt: skip
        raise BadValue(f"{where(t, run_id, c)}: its columns are not those of a run of {robots} "
                       "robots")  # fmt: skip
    limit = trials * 8 + 4096  # the widest column, and its header
    for info in infos:
        if info.file_size > limit or info.compress_size > limit * 1.01 + 1024:
            raise BadValue(f"{where(t, run_id, c)}: column {info.filename[:-4]} holds more than "
                           f"the run's {trials} trials")  # fmt: skip
    out: dict[str, np.ndarray] = {}
    try:
        with np.load(io.BytesIO(blob), allow_pickle=False) as npz:
            for name in (*ints, *floats):
                a = npz[name]
                kind = "iu" if name in ints else "f"
                if a.ndim != 1 or len(a) != trials or a.dtype.kind not in kind:
                    raise BadValue(f"{where(t, run_id, c)}: column {name} is not {trials} "
                                   f"{'integers' if name in ints else 'numbers'}")  # fmt: skip
                out[name] = a.astype(np.int64 if name in ints else np.float64)
    except BadValue:
        raise
    except Exception:  # a damaged member: zlib, npy header, CRC
        raise BadValue(f"{where(t, run_id, c)}: a damaged records blob") from None
    if len(out["outcome"]) and (out["outcome"].min() < 0 or out["outcome"].max() >= len(OUTCOMES)):
        raise BadValue(f"{where(t, run_id, c)}: column outcome holds a code that is not one of "
                       f"0..{len(OUTCOMES) - 1} ({', '.join(OUTCOMES)})")  # fmt: skip
    for name in ints:
        if len(out[name]) and out[name].min() < 0 and name != "outcome":
            raise BadValue(f"{where(t, run_id, c)}: column {name} holds a negative count")
    for name in floats:
        if not np.isfinite(out[name]).all():
            raise BadValue(f"{where(t, run_id, c)}: column {name} holds a value that is not "
                           "finite")  # fmt: skip
    if run is not None:
        records_agree(out, run)
    return out


def records_agree(cols: dict[str, np.ndarray], run: Any) -> None:
    """A run's records against its row: each trial's length within the run's
    ``run.max_steps``, the row's totals (environment steps, decisions, requests,
    outcomes) the records' sums, and a convergence where the records hold the streak of
    goal trials that ends at it (the first such streak, for a learner whose trials run
    one after another). BadValue naming the column otherwise."""
    rid = run["id"]
    s = run.settings.get("run", {})
    most = s.get("max_steps", RunSettings().max_steps)
    t, c = "trials", "records"
    steps = cols["steps"]
    if len(steps) and (steps.min() < 1 or steps.max() > most):
        raise BadValue(f"{where(t, rid, c)}: column steps holds a trial of "
                       f"{int(steps.max()) if steps.max() > most else int(steps.min())} steps, "
                       f"outside 1..{most} (run.max_steps of the run)")  # fmt: skip
    rec = Records(cols)  # the columns of ``robots`` robots (checked by :func:`records`)
    sums = {"env_steps": int(steps.sum()), "decisions": rec.total("decisions"),
            "requests_sent": rec.total("requests_sent"),
            "requests_accepted": rec.total("requests_accepted")}  # fmt: skip
    for column, value in sums.items():
        if run[column] != value:
            raise _bad("runs", rid, column, run[column], f"the sum of the run's records "
                       f"({value} in table trials)")  # fmt: skip
    counts = rec.outcome_counts()
    stored = run["outcomes"]
    if any(int(stored.get(name, 0)) != n for name, n in counts.items()):
        shown = ", ".join(f"{name} {n}" for name, n in counts.items())
        raise _bad("runs", rid, "outcomes", json.dumps(stored),
                   f"the counts of the run's records ({shown} in table trials)")  # fmt: skip
    ttc = run["trials_to_convergence"]
    streak = (1 if run["case_name"] in BASELINES
              else s.get("convergence_streak", RunSettings().convergence_streak))  # fmt: skip
    goal = np.cumsum(cols["outcome"] == GOAL)
    window = goal[streak - 1 :] - np.concatenate(([0], goal[:-streak]))
    full = np.flatnonzero(window == streak)
    if ttc is None:
        if len(full):  # the records converged where the row says the run did not
            raise _bad("runs", rid, "converged", run["converged"], f"1: the run's records hold "
                       f"{streak} goal trials in a row, the first ending at trial "
                       f"{full[0] + streak} (table trials)")  # fmt: skip
        return
    if not len(full) or full[0] + streak != ttc:
        found = f"trial {full[0] + streak}" if len(full) else "there are none"
        want = f"the end of the first {streak} goal trials in a row in the run's records ({found})"
        raise _bad("runs", rid, "trials_to_convergence", ttc, want)


def sweep_spec(name: Any, spec_text: Any, created: Any) -> dict[str, Any]:
    """A row of the sweeps table, checked; returns the spec."""
    t = "sweeps"
    text(t, repr(name)[:40], "name", name, limit=1000)
    r = repr(name) if len(repr(name)) <= 40 else repr(name)[:37] + "..."
    timestamp(t, r, "created", created)
    spec = json_value(t, r, "spec", spec_text)
    if not isinstance(spec, dict) or set(spec) != {"name", "axes", "runs", "seed", "settings",
                                                   "overrides"}:  # fmt: skip
        raise _bad(t, r, "spec", spec_text, "a sweep (name, axes, runs, seed, settings, "
                   "overrides)")  # fmt: skip
    if spec["name"] != name:
        raise _bad(t, r, "spec", spec_text, "the spec of the sweep of this name")
    integer(t, r, "spec (runs)", spec["runs"], 1, 100_000)
    integer(t, r, "spec (seed)", spec["seed"], 0, 2**63 - 1)
    axes = spec["axes"]
    if (not isinstance(axes, dict) or not axes
            or not all(isinstance(k, str) and isinstance(v, list) and v for k, v in axes.items())
            or "case.name" not in axes or "world.name" not in axes):  # fmt: skip
        raise _bad(t, r, "spec (axes)", axes, "non-empty lists of setting values, with "
                   "world.name and case.name")  # fmt: skip
    size = math.prod(len(v) for v in axes.values())
    if size > MAX_SPEC_POINTS:
        raise _bad(t, r, "spec (axes)", f"{size} points", f"at most {MAX_SPEC_POINTS} points")
    if not isinstance(spec["settings"], dict) or not isinstance(spec["overrides"], dict):
        raise _bad(t, r, "spec (settings)", spec["settings"], "a table of settings")
    try:
        from_dict({**spec["settings"], **{k: v[0] for k, v in axes.items()}}, world=False)
    except SettingsError as e:
        raise BadValue(f"{where(t, r, 'spec')}: {e}") from None
    return spec


def sweep_member(rowid: int, settings_hash: Any, seed: Any) -> tuple[str, int]:
    """A row of the sweep_runs table (its run's key), checked."""
    t, r = "sweep_runs", rowid
    text(t, r, "settings_hash", settings_hash, r"[0-9a-f]{16}")
    integer(t, r, "seed", seed, 0, 2**63 - 1)
    return settings_hash, seed

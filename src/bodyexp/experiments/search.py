"""A model-based search over the paper's open readings, judged as its 4-run experiment.

A search file names the space (each reading a setting with all the values that make
sense, for some cases or worlds), the screening (seeds and a subset of widths) and the
held-out stage::

    [study]
    kind = "search"
    name = "search"
    cases = ["A", "B", "C"]
    runs = 8                 # screening seeds: seed .. seed + runs - 1
    seed = 0
    trials = 40              # at most this many readings (Optuna trials)
    minutes = 60             # the screening's time budget (the reading running is stopped)
    sampler_seed = 0
    need = 3                 # a point is drawn at `need` of 4 converged runs
    best = 5                 # readings carried to the held-out stage, besides the defaults
    heldout_seeds = [16, 32] # each a set of heldout_runs seeds, on the full paper sweeps
    heldout_runs = 16
    heldout_minutes = 45     # the held-out stage's time budget (0: no limit)

    rungs = [4, 8]           # optional: successive halving, runs per point of the rungs
    eta = 3                  # before the last (``runs``); a third goes up each rung

    [study.worlds.straightway]
    widths = [800, 900, 1000, 1500, 2400]   # screening widths (of the last rung)
    screen = [800, 900, 1000]               # optional: the widths of the rungs before it
                                            # (or one list per rung; [] = not screened)
    trials = 30000
    paper = "sim1"                          # the held-out sweep (its widths and budget)

    [space.lifetime_a]
    setting = "case.request_lifetime"
    values = [0, 1, 2, 3, 5]   # the first is today's default
    cases = ["A"]
    paper = "(not stated)"

Each reading evaluated is a sweep of the screening grid, stored in the results database
like any sweep (resumable); its score is the mean replication probability of the
paper's statements (:mod:`bodyexp.experiments.analysis.replication`, docs/readings.md). The search
is Optuna's TPE sampler, its study stored in SQLite beside the results database
(``<db>.search.sqlite``), so a search stopped at any point resumes where it stopped;
each suggestion is a function of the readings evaluated before it (the sampler is seeded
with the number of readings done), so an interrupted search suggests what an
uninterrupted one would have. The held-out stage runs today's defaults and then the best
readings on the full paper sweeps with every held-out seed set, within its own time
budget (:func:`heldout`); a statement counts for a reading only where every set agrees.

With ``rungs`` the screening is successive halving over seeds and widths: every reading
the sampler proposes is first screened on ``rungs[0]`` runs per point at the ``screen``
widths (those that decide most statements; one list per rung, where a world may be left
out of a rung, ``[]``, the costly worlds kept for the later rungs); the best ``1/eta`` of
the readings of a rung
(by its score; ties: the earlier reading) go up to the next, with more runs per point
(the seeds of a rung are the first seeds of the next, so a reading going up runs only
its new runs), the last rung being ``runs`` at every screening width. The sampler learns
from the first rung's scores; readings are compared at the highest rung they reached.
The budget ``minutes`` is shared: rung k begins no reading once the screening has taken
(k + 1) / (number of rungs) of it, so that every rung gets its turn, and time a rung
leaves goes to the next. The promotions are a function of the stored scores, so a
stopped search resumes them where it stopped.

The first value of every entry is today's default (a file that says otherwise is
refused), so the space of a search can grow between sessions: a reading evaluated before
an entry was added ran with that entry's first value, and is read so; the sampler then
proposes the new entry's values for the readings to come. (Its value indices must stay
those of its values: add a value at the end of a list, never before.)
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..model.config import SettingsError
from ..model.schemes.registry import PAPER_CASES
from .analysis.replication import STATEMENTS, point_runs, replication
from .spec import SweepSpec, check_keys
from .storage.store import Store
from .sweeps.space import WORLD_KEYS, Entry, flag, parse_entry, parse_worlds, simulations, sweep_of

STUDY_KEYS = ("kind", "name", "cases", "runs", "seed", "trials", "minutes", "sampler_seed",
              "need", "best", "heldout_seeds", "heldout_runs", "worlds", "heldout_quick",
              "heldout_minutes", "rungs", "eta")  # fmt: skip
#: Readings drawn at random before the sampler's model proposes them.
STARTUP = 6
#: A statement is seen in a held-out set when its replication probability is above this.
SEEN = 0.5


@dataclass
class SearchStudy:
    name: str
    cases: list[str]
    worlds: dict[str, dict[str, Any]]
    space: list[Entry]
    runs: int
    seed: int
    trials: int
    sampler_seed: int
    need: int
    best: int
    heldout_seeds: list[int]
    heldout_runs: int
    minutes: int = 0
    heldout_quick: bool = False
    heldout_minutes: int = 0
    seconds: float = 0.0  # the screening's wall time, once searched
    stopped: dict[str, Any] | None = None  # the held-out reading its budget stopped
    rungs: list[int] = field(default_factory=list)  # runs per point of the rungs before the last
    eta: int = 3  # one reading in eta goes up a rung

    @property
    def levels(self) -> int:
        """Rungs of the screening (1: every reading on ``runs`` at every width)."""
        return len(self.rungs) + 1

    def label(self, reading: dict[str, Any]) -> str:
        changed = [f"{d.name}={reading[d.name]}" for d in self.space
                   if reading[d.name] != d.values[0]]  # fmt: skip
        return ", ".join(changed) or "today's defaults"

    def spec(self, reading: dict[str, Any], world: str, seed: int | None = None,
             rung: int | None = None) -> SweepSpec:  # fmt: skip
        """The sweep of ``reading`` in ``world``: the screening grid (of ``rung``; None:
        the last), or (``seed``) the full paper sweep of that world with the held-out
        seeds from ``seed``."""
        w = self.worlds[world]
        chosen = [(d, reading[d.name]) for d in self.space]
        tag = self.tag(reading)
        if seed is None and rung is not None and rung < len(self.rungs):
            return sweep_of(f"{self.name}/{tag}/{world}/rung{rung}", chosen, world, self.cases,
                            w, self.rungs[rung], self.seed, source=f"search {self.name}",
                            widths=self.widths(world, rung))  # fmt: skip
        if seed is None:
            return sweep_of(f"{self.name}/{tag}/{world}", chosen, world, self.cases, w,
                            self.runs, self.seed, source=f"search {self.name}")  # fmt: skip
        return sweep_of(f"{self.name}/heldout-{seed}/{tag}/{world}", chosen, world, self.cases,
                        w, self.heldout_runs, seed, paper=True, quick=self.heldout_quick,
                        source=f"search {self.name}")  # fmt: skip

    def widths(self, world: str, rung: int | None = None) -> list[Any]:
        """The screening widths of ``world`` at ``rung`` (None: the last); [] where the
        world is not screened at that rung."""
        w = self.worlds[world]
        if rung is None or rung >= len(self.rungs):
            return list(w["widths"])
        return list(_widths_at(w, rung))

    def screened(self, rung: int | None = None) -> list[str]:
        """The worlds screened at ``rung`` (None: the last)."""
        return [w for w in self.worlds if self.widths(w, rung)]

    def tag(self, reading: dict[str, Any]) -> str:
        """A short, stable name of a reading's simulated values (its sweeps' names)."""
        parts = [str(d.values.index(reading[d.name])) for d in self.space]
        return "r" + "".join(parts) if max(len(d.values) for d in self.space) <= 10 else (
            "r" + "-".join(parts))  # fmt: skip

    @property
    def default(self) -> dict[str, Any]:
        return {d.name: d.values[0] for d in self.space}

    def sims(self) -> tuple[str | None, str | None]:
        """The worlds judged as Simulation 1 and 2."""
        return simulations(self.worlds)


def parse_search(data: dict[str, Any], source: str = "search file") -> SearchStudy:
    check_keys(data, ("study", "space"), "", source)
    st = check_keys(data.get("study", {}), STUDY_KEYS, "study.", source)
    worlds = parse_worlds(st, source, (*WORLD_KEYS, "screen"))
    ints = {}
    for key, default, lo, hi in (("runs", 8, 4, 10_000), ("seed", 0, 0, 2**62),
                                 ("trials", 40, 1, 10_000), ("minutes", 0, 0, 10**6),
                                 ("sampler_seed", 0, 0, 2**31),
                                 ("need", 3, 1, 4), ("best", 5, 0, 100),
                                 ("heldout_runs", 16, 4, 10_000),
                                 ("heldout_minutes", 0, 0, 10**6)):  # fmt: skip
        v = st.get(key, default)
        if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
            raise SettingsError(f"study.{key} = {v!r} is not allowed: an integer in [{lo}, {hi}]")
        ints[key] = v
    seeds = st.get("heldout_seeds", [16, 32])
    if (
        not isinstance(seeds, list)
        or not seeds
        or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds)
    ):
        raise SettingsError(f"study.heldout_seeds = {seeds!r} is not allowed: a list of seeds")
    spans = sorted([(ints["seed"], ints["seed"] + ints["runs"])]
                   + [(s, s + ints["heldout_runs"]) for s in seeds])  # fmt: skip
    if any(a[1] > b[0] for a, b in itertools.pairwise(spans)):
        raise SettingsError(f"study.heldout_seeds = {seeds!r} is not allowed: the screening "
                            "and held-out seed sets must not overlap")  # fmt: skip
    quick = flag(st, "heldout_quick")
    rungs = st.get("rungs", [])
    if (not isinstance(rungs, list)
            or not all(isinstance(r, int) and not isinstance(r, bool) for r in rungs)
            or any(a >= b for a, b in itertools.pairwise([*rungs, ints["runs"]]))
            or any(r < 4 for r in rungs)):  # fmt: skip
        raise SettingsError(f"study.rungs = {rungs!r} is not allowed: runs per point of the "
                            f"rungs before the last, rising, each at least 4 and below "
                            f"study.runs ({ints['runs']})")  # fmt: skip
    eta = st.get("eta", 3)
    if isinstance(eta, bool) or not isinstance(eta, int) or not 2 <= eta <= 10:
        raise SettingsError(f"study.eta = {eta!r} is not allowed: an integer in [2, 10]")
    for world, w in worlds.items():
        screen = w.get("screen")
        if screen is not None and not rungs:
            raise SettingsError(f"study.worlds.{world}.screen is given without study.rungs: "
                                "the widths of the rungs before the last need rungs")  # fmt: skip
        nested = isinstance(screen, list) and bool(screen) and all(
            isinstance(x, list) for x in screen)  # fmt: skip
        flat = isinstance(screen, list) and bool(screen) and not any(
            isinstance(x, list) for x in screen)  # fmt: skip
        lists = screen if nested else [screen]
        widths = w.get("widths", [])
        if screen is not None and not (
            ((nested and len(screen) == len(rungs)) or flat)
            and all(all(isinstance(v, (int, float)) and v in widths for v in x) for x in lists)
        ):
            raise SettingsError(
                f"study.worlds.{world}.screen = {screen!r} is not allowed: a list of some of "
                f"its widths (every rung before the last), or one such list per rung "
                f"({len(rungs)}; [] = not screened at that rung)"
            )
    cases = st.get("cases", list(PAPER_CASES))
    for k in range(len(rungs)):
        if not any(_widths_at(w, k) for w in worlds.values()):
            raise SettingsError(f"{source}: rung {k + 1} screens no world: give some world "
                                "widths there (study.worlds.*.screen)")  # fmt: skip
    entries = data.get("space", {})
    if not isinstance(entries, dict) or not entries:
        raise SettingsError(f"{source}: [space] is empty: name at least one reading")
    space = []
    for name, e in entries.items():
        space.append(parse_entry("space", name, e, cases, worlds, source))
    study = SearchStudy(str(st.get("name", "search")), list(cases), worlds, space, **ints,
                        heldout_seeds=list(seeds), heldout_quick=quick, rungs=list(rungs),
                        eta=eta)  # fmt: skip
    for world in worlds:  # the defaults' sweeps are valid before anything runs
        study.spec(study.default, world).points()
    return study


def _widths_at(w: dict[str, Any], rung: int) -> list[Any]:
    """The widths of a world's table at lower rung ``rung`` (its screen, else its widths)."""
    screen = w.get("screen", w.get("widths", []))
    return screen[rung] if screen and isinstance(screen[0], list) else screen


def score(store: Store, study: SearchStudy, reading: dict[str, Any],
          seed: int | None = None, rung: int | None = None) -> dict[str, float | None]:  # fmt: skip
    """The replication probabilities of ``reading`` from its stored runs (screening, at
    ``rung`` (None: the last), or the held-out set from ``seed``)."""
    sim1, sim2 = study.sims()
    here = study.worlds if seed is not None else study.screened(rung)
    r1 = point_runs(store, study.spec(reading, sim1, seed, rung)) if sim1 in here else None
    r2 = point_runs(store, study.spec(reading, sim2, seed, rung)) if sim2 in here else None
    return replication(r1, r2, need=study.need, seed=0)


def _optuna():
    try:
        import optuna
    except ImportError:
        raise SettingsError("a search needs Optuna: pip install 'bodyexp[search]'") from None
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    return optuna


def spent(trials, opt=None) -> float:
    """Seconds of wall time the screening has taken: every reading evaluated or stopped,
    over every session of the search (with ``opt``, its study, the readings' later rungs
    too)."""
    total = 0.0
    for t in trials:
        if "seconds" in t.user_attrs:
            total += float(t.user_attrs["seconds"])
        elif t.datetime_start is not None and t.datetime_complete is not None:
            total += (t.datetime_complete - t.datetime_start).total_seconds()
    if opt is not None:
        total += sum(float(v["seconds"]) for n, v in opt.user_attrs.items()
                     if n.startswith("rung"))  # fmt: skip
    return total


def _state(study: SearchStudy, store_path: str | Path, seed: int):
    """The search's Optuna study (``<db>.search.sqlite``), its sampler seeded with ``seed``."""
    optuna = _optuna()
    state = Path(f"{store_path}.search.sqlite").resolve()
    try:
        state.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise SettingsError(f"the search's state {state} cannot be made: {e.strerror}") from None
    sampler = optuna.samplers.TPESampler(seed=seed, n_startup_trials=min(STARTUP, study.trials))
    try:
        return optuna.create_study(study_name=study.name, storage=f"sqlite:///{state}",
                                   sampler=sampler, direction="maximize",
                                   load_if_exists=True)  # fmt: skip
    except Exception as e:  # a damaged or foreign state file: SQLAlchemy's, Optuna's errors
        raise SettingsError(f"the search's state {state} cannot be used ({type(e).__name__}"
                            "): remove it to start the search afresh, or give another "
                            "--db") from None  # fmt: skip


def _reading(study: SearchStudy, trial) -> dict[str, Any]:
    """The reading of a stored trial; an entry the space did not have when it ran: its
    first value, today's default, which the reading ran with."""
    return {d.name: d.values[int(trial.params.get(d.name, 0))] for d in study.space}


def search(study: SearchStudy, store_path: str | Path, run, progress=None,
           timed_out: int | None = None) -> tuple[int, list[dict]]:  # fmt: skip
    """Evaluate readings until the study has ``study.trials`` of them or the screening has
    taken ``study.minutes`` (0: no limit), then (``study.rungs``) send the best of each
    rung up to the next. ``run(specs, seconds)`` runs (or resumes) sweeps into the results
    database within ``seconds`` (None: no limit) and returns 0, or ``timed_out`` when the
    budget stopped it (the reading is not counted; its finished runs are stored, and a
    longer budget resumes it), or another exit code to stop with. Returns (0 or that
    code, every reading evaluated: its values, tag, the highest rung it reached and its
    scores there)."""
    import time

    optuna = _optuna()
    names = {d.name: d for d in study.space}
    budget = 60 * study.minutes

    def load(seed: int):
        return _state(study, store_path, seed)

    def share(rung: int) -> float:
        """The screening time after which ``rung`` begins no reading."""
        return budget * (rung + 1) / study.levels

    opt = load(study.sampler_seed)
    if not any(t.state == optuna.trial.TrialState.COMPLETE for t in opt.trials):
        opt.enqueue_trial({n: 0 for n in names}, skip_if_exists=True)  # the defaults first
    stopped = False
    while True:
        done = [t for t in opt.trials if t.state == optuna.trial.TrialState.COMPLETE]
        if len(done) >= study.trials:
            break
        if budget and spent(opt.trials, opt) >= share(0):
            break
        opt = load(study.sampler_seed + len(done))  # the suggestion depends on the history
        trial = opt.ask()
        reading = {n: d.values[trial.suggest_categorical(n, list(range(len(d.values))))]
                   for n, d in names.items()}  # fmt: skip
        left = budget - spent(opt.trials, opt) if budget else None
        t0 = time.perf_counter()
        code = run([study.spec(reading, w, rung=0) for w in study.screened(0)], left)
        if code != 0:
            trial.set_user_attr("seconds", time.perf_counter() - t0)
            opt.tell(trial, state=optuna.trial.TrialState.FAIL)
            if code == timed_out:
                stopped = True
                break
            return code, []
        with Store(store_path, readonly=True) as st:
            probs = score(st, study, reading, rung=0)
        # the budget counts a reading's runs and its scoring
        trial.set_user_attr("seconds", time.perf_counter() - t0)
        trial.set_user_attr("scores", probs)
        opt.tell(trial, probs["score"])
        if progress is not None:
            progress(len(done) + 1, study.trials, study.label(reading), probs["score"])
    for rung in range(1, study.levels):
        if stopped:
            break
        code, stopped = _rung(study, opt, store_path, rung, run, budget, share(rung),
                              progress, timed_out)  # fmt: skip
        if code != 0:
            return code, []
    study.seconds = spent(opt.trials, opt)
    return 0, _rows(study, opt)


def _scores_at(study: SearchStudy, opt, trial, rung: int) -> dict | None:
    """A reading's scores at ``rung`` (None: not evaluated there)."""
    if rung == 0:
        return trial.user_attrs.get("scores")
    record = opt.user_attrs.get(f"rung{rung}:{study.tag(_reading(study, trial))}")
    return record["scores"] if record and record.get("complete") else None


def promoted(study: SearchStudy, opt, rung: int) -> list:
    """The readings (trials) that go up to ``rung``: the best ``1/eta`` (rounded up) of
    those evaluated at the rung below, by score there (ties: the earlier reading)."""
    import optuna

    below = []
    seen = set()
    for t in sorted(opt.trials, key=lambda t: t.number):
        if t.state != optuna.trial.TrialState.COMPLETE:
            continue
        tag = study.tag(_reading(study, t))
        scores = _scores_at(study, opt, t, rung - 1)
        if scores is None or tag in seen:
            continue
        seen.add(tag)
        below.append((t, scores["score"]))
    below.sort(key=lambda ts: (-(ts[1] if ts[1] is not None else -math.inf), ts[0].number))
    return [t for t, _ in below[: math.ceil(len(below) / study.eta)]]


def _rung(study: SearchStudy, opt, store_path, rung: int, run, budget: float, until: float,
          progress, timed_out) -> tuple[int, bool]:  # fmt: skip
    """Evaluate the readings promoted to ``rung`` that it lacks, while the screening has
    taken less than ``until`` seconds. Returns (0 or ``run``'s code, whether the budget
    stopped a reading)."""
    import time

    up = promoted(study, opt, rung)
    for k, trial in enumerate(up):
        reading = _reading(study, trial)
        key = f"rung{rung}:{study.tag(reading)}"
        record = opt.user_attrs.get(key, {"seconds": 0.0, "complete": False})
        if record["complete"]:
            continue
        if budget and spent(opt.trials, opt) >= until:
            return 0, False
        left = budget - spent(opt.trials, opt) if budget else None
        t0 = time.perf_counter()
        code = run([study.spec(reading, w, rung=rung) for w in study.screened(rung)], left)
        scores = None
        if code == 0:
            with Store(store_path, readonly=True) as st:
                scores = score(st, study, reading, rung=rung)
        record = {"seconds": float(record["seconds"]) + time.perf_counter() - t0,
                  "complete": code == 0, "scores": scores}  # fmt: skip
        opt.set_user_attr(key, record)
        if code == timed_out:
            return 0, True
        if code != 0:
            return code, False
        if progress is not None:
            progress(k + 1, len(up), f"rung {rung + 1} of {study.levels}: "
                     f"{study.label(reading)}", record["scores"]["score"])  # fmt: skip
    return 0, False


def _rows(study: SearchStudy, opt) -> list[dict]:
    """Every reading evaluated, once: the highest rung it reached and its scores there."""
    import optuna

    rows, seen = [], set()
    for t in sorted(opt.trials, key=lambda t: t.number):
        if t.state != optuna.trial.TrialState.COMPLETE:
            continue
        reading = _reading(study, t)
        tag = study.tag(reading)
        if tag in seen:
            continue
        seen.add(tag)
        rung = max(k for k in range(study.levels) if k == 0
                   or _scores_at(study, opt, t, k) is not None)  # fmt: skip
        rows.append({"number": t.number, "tag": tag, "reading": reading, "rung": rung,
                     "runs": study.rungs[rung] if rung < len(study.rungs) else study.runs,
                     "label": study.label(reading), **_scores_at(study, opt, t, rung)})  # fmt: skip
    return rows


def best(study: SearchStudy, rows: list[dict]) -> list[dict[str, Any]]:
    """The held-out readings: the ``best`` distinct readings by score other than today's
    defaults, and the defaults (held out whatever their score)."""
    seen, out = {study.tag(study.default)}, []
    # compared at the highest rung they reached: the readings of the last rung first
    for r in sorted(rows, key=lambda r: (-r.get("rung", 0), -r["score"], r["number"])):
        if r["tag"] not in seen and len(out) < study.best:
            seen.add(r["tag"])
            out.append(r["reading"])
    return [*out, study.default]


def heldout(study: SearchStudy, store_path: str | Path, picked: list[dict[str, Any]], run,
            progress=None, timed_out: int | None = None,
            ) -> tuple[int, list[dict[str, Any]]]:  # fmt: skip
    """The held-out stage: ``picked`` (:func:`best`) one reading at a time, today's defaults
    first (the reference of every comparison), then by screening score, within
    ``study.heldout_minutes`` (0: no limit), counted over every session in the search's
    state, so a resumed stage keeps its budget. The reading running when the budget is
    spent is stopped (``study.stopped``; its finished runs are stored, and a longer budget
    resumes it) and none is begun after it. ``run(specs, seconds)`` and ``timed_out`` are
    as for :func:`search`. Returns (0 or ``run``'s code, the readings held out in full, in
    that order)."""
    import time

    opt = _state(study, store_path, study.sampler_seed)
    order = [picked[-1], *picked[:-1]]
    held = []
    study.stopped = None
    for k, reading in enumerate(order):
        key = f"heldout:{study.tag(reading)}"
        record = opt.user_attrs.get(key, {"seconds": 0.0, "complete": False})
        left = None
        if not record["complete"] and study.heldout_minutes:
            left = 60 * study.heldout_minutes - _heldout_spent(opt)
            if left <= 0:
                break
        if progress is not None:
            progress(k + 1, len(order), study.label(reading))
        t0 = time.perf_counter()
        code = run(heldout_specs(study, [reading]), left)
        record = {"seconds": float(record["seconds"]) + time.perf_counter() - t0,
                  "complete": record["complete"] or code == 0}  # fmt: skip
        opt.set_user_attr(key, record)
        if code == timed_out:
            study.stopped = reading
            break
        if code != 0:
            return code, held
        held.append(reading)
    return 0, held


def _heldout_spent(opt) -> float:
    """Seconds of the held-out readings recorded in the search's state."""
    return sum(float(v["seconds"]) for n, v in opt.user_attrs.items() if n.startswith("heldout:"))


def heldout_seconds(study: SearchStudy, store_path: str | Path) -> float:
    """Wall time the held-out stage has taken, over every session."""
    return _heldout_spent(_state(study, store_path, study.sampler_seed))


def heldout_specs(study: SearchStudy, readings: list[dict[str, Any]]) -> list[SweepSpec]:
    out = {}
    for r in readings:
        for seed in study.heldout_seeds:
            for world in study.worlds:
                spec = study.spec(r, world, seed)
                out.setdefault(spec.name, spec)
    return list(out.values())


def heldout_rows(store: Store, study: SearchStudy, readings: list[dict[str, Any]]) -> list[dict]:
    """Per reading: the replication probabilities in every held-out set, and the
    statements seen (above :data:`SEEN`) in every set."""
    rows = []
    for r in readings:
        sets = {seed: score(store, study, r, seed) for seed in study.heldout_seeds}
        agreed = [n for n in STATEMENTS
                  if all(v[n] is not None and v[n] > SEEN for v in sets.values())]  # fmt: skip
        rows.append({"tag": study.tag(r), "label": study.label(r), "reading": r,
                     "sets": sets, "agreed": agreed,
                     "score": min(v["score"] for v in sets.values())})  # fmt: skip
    return sorted(rows, key=lambda r: -r["score"])


def write_tables(study: SearchStudy, rows: list[dict], held: list[dict], out: Path,
                 left: list[dict[str, Any]] | None = None) -> list[Path]:  # fmt: skip
    """search.csv (every reading evaluated), heldout.csv and search.md; ``left``: the
    readings picked that the held-out budget left out."""
    from ..model.files import write_csv, write_text

    names = list(STATEMENTS)
    dims = [d.name for d in study.space]
    files = [
        write_csv(
            out / "search.csv",
            ["number", "tag", "rung", "runs", *dims, *names, "all", "score"],
            (
                [
                    r["number"],
                    r["tag"],
                    r.get("rung", 0) + 1,
                    r.get("runs", study.runs),
                    *[r["reading"][d] for d in dims],
                    *[r[n] for n in names],
                    r["all"],
                    r["score"],
                ]
                for r in rows
            ),
        )
    ]
    files.append(write_csv(
        out / "heldout.csv", ["tag", *dims, "seeds", *names, "all", "score"],
        ([h["tag"], *[h["reading"][d] for d in dims], s, *[v[n] for n in names], v["all"],
          v["score"]] for h in held for s, v in h["sets"].items())))  # fmt: skip

    def f(v):
        return "–" if v is None else f"{v:.2f}"

    md = ["# The search's readings, screened and held out", "",
          f"Search: {len(rows)} readings of {math.prod(len(d.values) for d in study.space)} "
          f"in the space, screening seeds {study.seed}..{study.seed + study.runs - 1}, a point "
          f"drawn at {study.need} of 4; screening wall time {study.seconds / 60:.0f} min"
          + (f" (budget {study.minutes} min)." if study.minutes else ".")]  # fmt: skip
    if study.rungs:
        per = [sum(1 for r in rows if r.get("rung", 0) >= k) for k in range(study.levels)]
        runs = [*study.rungs, study.runs]
        md += ["", "Successive halving (one reading in " f"{study.eta} goes up): "
               + "; ".join(f"rung {k + 1}, {runs[k]} runs per point"
                           f"{' at the screen widths' if k < len(study.rungs) else ''}: "
                           f"{per[k]} readings" for k in range(study.levels))
               + ". Readings are ranked at the highest rung they reached."]  # fmt: skip
    md += ["", "| rank | reading | rung | score | " + " | ".join(names) + " |",
           "|---:|---|---:|---:|" + "---:|" * len(names)]  # fmt: skip
    ranked = sorted(rows, key=lambda r: (-r.get("rung", 0), -r["score"], r["number"]))
    for k, r in enumerate(ranked[:15], 1):
        md.append(f"| {k} | {r['label']} | {r.get('rung', 0) + 1} | {f(r['score'])} | "
                  + " | ".join(f(r[n]) for n in names) + " |")  # fmt: skip
    sets = ", ".join(f"{s}..{s + study.heldout_runs - 1}" for s in study.heldout_seeds)
    where = "the paper sweeps' quick variants" if study.heldout_quick else "the full paper sweeps"
    md += ["", f"Held out: seeds {sets} on {where}; score = the lowest over the "
           f"sets; seen = above {SEEN:g} in every set.", "",
           "| reading | score | statements seen in every set |", "|---|---:|---|"]  # fmt: skip
    for h in held:
        md.append(f"| {h['label']} | {f(h['score'])} | {', '.join(h['agreed']) or 'none'} |")
    if left:
        md += ["", f"Not held out: {len(left)} of the readings picked, the held-out stage "
               f"having taken its {study.heldout_minutes} min (`study.heldout_minutes`): "
               + "; ".join(study.label(r) + (" (stopped at the budget, its finished runs "
                                             "stored: a longer budget resumes it)"
                                             if r == study.stopped else "")
                           for r in left) + "."]  # fmt: skip
    files.append(write_text(out / "search.md", "\n".join(md) + "\n"))
    return files

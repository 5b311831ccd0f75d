"""Grids of learning runs, run on a local process pool or a Dask cluster, resumable.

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

A run's seed depends only on the sweep's seed and the run's number within its point, so
its numbers do not depend on which worker ran it, or when; ``bodyexp run --seed S``
with the same settings gives the same run.
"""

from __future__ import annotations

import concurrent.futures as cf
import itertools
import json
import math
import multiprocessing
import os
import time
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from ...model.config import (
    CASES,
    LearningSettings,
    Settings,
    SettingsError,
    flatten,
    from_dict,
    read_toml,
)
from ...model.loop.rng import MAX_SEED
from ...model.schemes.registry import PAPER_CASES
from ...model.shipped import folder
from ...version import __version__
from ..storage.store import Store, pack_records

SWEEP_KEYS = ("name", "world", "widths", "robots", "cases", "runs", "trials", "seed", "axes")
TOP_KEYS = ("sweep", "settings", "overrides", "quick")
SCHEDULER_ENV = "BODYEXP_SCHEDULER"
#: Seconds to wait for a Dask scheduler to answer.
SCHEDULER_TIMEOUT = 20
#: Times a broken local pool is replaced before the sweep gives up.
MAX_RESTARTS = 5
#: Seconds between a worker's checks that the sweep's process is still alive.
WATCH_SECONDS = 0.5
#: Most values of one axis, and most runs of one sweep.
MAX_POINTS = 10_000
MAX_RUNS = 1_000_000


@dataclass(frozen=True)
class SweepSpec:
    """A grid of runs: every combination of the axes, ``runs`` seeds each."""

    name: str
    axes: dict[str, list[Any]]
    runs: int = 4
    seed: int = 0
    settings: dict[str, Any] = field(default_factory=dict)
    overrides: dict[str, dict[str, Any]] = field(default_factory=dict)

    def points(self) -> list[Settings]:
        """The settings of every grid point, validated, in axis order."""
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
        return [(s, self.seed + r) for s in self.points() for r in range(self.runs)]

    def extras(self) -> list[str]:
        """The extras the learners of its runs need (``bodyexp[orca]``, ``bodyexp[deep]``)."""
        from ...model.registered import extra_of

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


def _int(key: str, value: Any, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value < MAX_SEED:
        raise SettingsError(f"{key} = {value!r} is not allowed: an integer in [{low}, 2**63)")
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
    if quick:
        for key, value in _table(data.get("quick", {}), "[quick]", source).items():
            sw[key] = value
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
        axes["world.robots"] = [_int("sweep.robots", r, 2) for r in robots]
    cases = sw.get("cases", list(PAPER_CASES))
    if not isinstance(cases, list) or not cases:
        raise SettingsError(
            f"sweep.cases = {shown(cases)} is not allowed: a non-empty list of {', '.join(CASES)}"
        )
    axes["case.name"] = cases
    for key, values in _table(sw.get("axes", {}), "sweep.axes", source).items():
        if not isinstance(values, list) or not values:
            raise SettingsError(f"sweep.axes.{key} = {shown(values)} is not allowed: a "
                                "non-empty list")  # fmt: skip
        if len(values) > MAX_POINTS:
            raise SettingsError(f"sweep.axes.{key} is a list of {len(values)} values; at most "
                                f"{MAX_POINTS} are allowed")  # fmt: skip
        axes[key] = values
    settings = flatten(_table(data.get("settings", {}), "[settings]", source))
    if "trials" in sw:
        settings["run.trials"] = _int("sweep.trials", sw["trials"], 1)
    overrides = {}
    for sel, changes in _table(data.get("overrides", {}), "[overrides]", source).items():
        key, sep, _ = sel.partition("=")
        if not sep or key not in axes:
            raise SettingsError(
                f"{source}: overrides.{sel!r} must be AXIS=VALUE with AXIS one of {', '.join(axes)}"
            )
        overrides[sel] = flatten(_table(changes, f"overrides.{sel!r}", source))
    file_runs = _int("sweep.runs", sw.get("runs", 4), 1)
    n_runs = file_runs if runs is None else _int("--runs", runs, 1)
    name = sw["name"]
    if not isinstance(name, str) or not name.strip():
        raise SettingsError(f"sweep.name = {name!r} is not allowed: a non-empty string")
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
    from ...model.learners import learner_of
    from ...model.runs.memory import check_memory

    players = set()
    for point in spec.points():  # validates every point's settings now, before anything runs
        check_memory(point)
        players.add((point.case.name, point.learning.learner))
    for case, name in players:  # a learner's missing extra is named before any run
        learner_of(case, name)
    return spec


def load_spec(path: str | Path, **kw: Any) -> SweepSpec:
    return parse_spec(read_toml(path, "sweep file"), source=str(path), **kw)


def config_path(name: str) -> Path:
    """A shipped experiment (sim1, sim2, sensitivity) by name, or a path to a file."""
    shipped = folder("bodyexp.experiments", "configs")
    here = shipped / f"{name}.toml"
    if here.exists():
        return here
    if Path(name).exists():
        return Path(name)
    names = ", ".join(sorted(p.stem for p in shipped.glob("*.toml")))
    raise SettingsError(f"experiment {name!r} is not allowed: one of {names}, or a file")


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="milliseconds")


def execute(settings_json: str, seed: int, settings_hash: str | None = None) -> dict[str, Any]:
    """One run of a sweep, in a worker: everything the database stores about it.

    A scenario file must be the same on the worker as where the sweep was made (on a
    cluster: at the same path on every machine); ``settings_hash`` checks it.
    """
    from ...model.runs.run import run
    from ...model.world.scenario import resolve

    settings = from_dict(json.loads(settings_json))
    if settings_hash is not None and settings.hash != settings_hash:
        raise SettingsError(
            f"scenario {settings.world.name!r} differs on this worker from the sweep's "
            "(give every worker the same file at the same path)"
        )
    started = _now()
    result = run(settings, seed)
    return {
        "summary": result.summary(),
        "settings": settings.to_dict(),
        "records": pack_records(result.records.columns),
        # the file's bytes as they are (no newline translation): the text the hash took
        "scenario": resolve(settings.world.name).read_bytes().decode("utf-8"),
        "started": started,
        "finished": _now(),
    }


def _worker_init() -> None:
    """Set up a local worker: Ctrl-C is the driver's to handle; exit when the driver
    dies (even by kill -9); load the compiled kernel once, before the first run."""
    import signal
    import threading

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = os.getppid()

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(WATCH_SECONDS)
        os._exit(1)

    threading.Thread(target=watch, name="bodyexp-watch-parent", daemon=True).start()
    from ...model.runs.run import run

    run(Settings().replace(**{"run.trials": 1}), 0)


@dataclass
class SweepReport:
    """What a call of :func:`run_sweep` did."""

    total: int
    already: int
    ran: int = 0
    converged: int = 0
    seconds: float = 0.0
    interrupted: bool = False
    timed_out: bool = False  # stopped at its deadline, the runs in flight abandoned


class Executors:
    """Where the runs of a sweep run: a local process pool, or a Dask cluster.

    Made before the database is opened, so that a bad option (``--workers 0``, a Dask
    scheduler that does not answer, Dask not installed) is refused before anything is
    written.
    """

    def __init__(self, workers: int | None = None, scheduler: str | None = None):
        if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                    or not 1 <= workers <= 1024):  # fmt: skip
            raise SettingsError(f"--workers {workers} is not allowed: an integer in [1, 1024]")
        self.workers = workers or os.cpu_count() or 1
        self.scheduler = scheduler or os.environ.get(SCHEDULER_ENV) or None
        self.client = None
        if self.scheduler:
            try:
                from dask.distributed import Client
            except ImportError:
                raise SettingsError("--scheduler needs Dask: pip install 'bodyexp[dask]'") from None
            try:
                self.client = Client(self.scheduler, timeout=SCHEDULER_TIMEOUT)
            except (OSError, TimeoutError, ValueError) as e:
                raise SettingsError(
                    f"--scheduler {self.scheduler!r}: cannot connect ({e}); give the "
                    "address a Dask scheduler prints, e.g. tcp://127.0.0.1:8786"
                ) from None

    def make(self) -> cf.Executor:
        if self.client is not None:
            return self.client.get_executor(pure=False)
        ctx = multiprocessing.get_context("spawn")
        return cf.ProcessPoolExecutor(self.workers, mp_context=ctx, initializer=_worker_init)

    @staticmethod
    def stop(ex: cf.Executor, kill: bool) -> None:
        """Shut ``ex`` down; with ``kill`` the runs in flight are abandoned at once."""
        if isinstance(ex, cf.ProcessPoolExecutor):
            if kill:
                # no public way to stop a running task before Python 3.14's
                # terminate_workers(): end the worker processes themselves
                for proc in list((getattr(ex, "_processes", None) or {}).values()):
                    proc.terminate()
            ex.shutdown(wait=kill, cancel_futures=True)
        else:  # Dask's executor cancels what is pending when shut down
            ex.shutdown(wait=False)

    def close(self) -> None:
        if self.client is not None:
            self.client.close(timeout=2)
            self.client = None


class _Deadline(Exception):
    """A sweep's time budget is spent."""


class _FirstInterrupt:
    """A SIGINT handler: the first Ctrl-C interrupts; later ones, which would arrive
    while the sweep stops its workers, are ignored so that stopping always completes."""

    def __init__(self) -> None:
        self.hit = False

    def __call__(self, signum, frame) -> None:
        if not self.hit:
            self.hit = True
            raise KeyboardInterrupt


def run_sweep(spec: SweepSpec | list[SweepSpec], store: Store, *, workers: int | None = None,
              scheduler: str | None = None, executors: Executors | None = None,
              progress: bool = True, seconds: float | None = None) -> SweepReport:  # fmt: skip
    """Run what of ``spec`` (one sweep or several) is not in ``store`` yet, storing each
    run as it finishes; a run shared by several sweeps runs once.

    ``seconds``: a time budget; once the sweep has taken it, it stops as after Ctrl-C
    (``report.timed_out``: the runs in flight are abandoned, every finished run is kept,
    the same call resumes).

    Ctrl-C stops at once (the runs in flight are abandoned) and keeps every finished
    run; so does a crashed worker, whose pool is restarted and the missing runs
    resubmitted. While it runs the sweep holds the database: a second sweep into it is
    refused (:class:`bodyexp.store.StoreBusy`), naming this one.
    """
    import signal
    import threading

    from tqdm.auto import tqdm

    own = executors is None
    executors = executors or Executors(workers, scheduler)
    specs = spec if isinstance(spec, list) else [spec]
    names = ", ".join(sp.name for sp in specs)
    main_thread = threading.current_thread() is threading.main_thread()
    handler = _FirstInterrupt()
    previous = signal.signal(signal.SIGINT, handler) if main_thread else None
    claimed = False
    report = SweepReport(total=0, already=0)
    t0 = time.perf_counter()
    bar = None
    try:
        if seconds is not None and seconds <= 0:
            raise _Deadline
        store.claim(f"bodyexp sweep {names}")
        claimed = True
        tasks = list({(s.hash, seed): (s, seed) for sp in specs for s, seed in sp.tasks()}.values())
        done = store.done_keys()
        todo = {(s.hash, seed): (s, seed) for s, seed in tasks if (s.hash, seed) not in done}
        keys = {(s.hash, sd) for s, sd in tasks}
        other = {r["version"] for r in store.runs(set(done) & keys)}
        other.discard(__version__)
        if other:
            raise SettingsError(
                f"{store.path} holds runs of this sweep made by bodyexp "
                f"{', '.join(sorted(other))}; this is {__version__}, whose runs may differ: "
                "give a new --db"
            )
        report = SweepReport(total=len(tasks), already=len(tasks) - len(todo))
        for sp in specs:
            store.add_sweep(sp.name, sp.to_dict(), _now(), [(s.hash, sd) for s, sd in sp.tasks()])
        converged_before = sum(r["converged"] for r in store.runs(keys))
        desc = specs[0].name if len(specs) == 1 else f"{len(specs)} sweeps"
        bar = tqdm(total=len(tasks), initial=report.already, desc=desc, unit="run",
                   disable=None if progress else True, dynamic_ncols=True)  # fmt: skip
        bar.set_postfix(converged=converged_before)
        restarts = 0
        while todo:
            ex = executors.make()
            try:
                futures = {ex.submit(execute, s.to_json(), seed, key[0]): key
                           for key, (s, seed) in todo.items()}  # fmt: skip
                left = None if seconds is None else seconds - (time.perf_counter() - t0)
                for fut in cf.as_completed(futures, timeout=left):
                    payload = fut.result()
                    if store.add_run(payload):
                        report.ran += 1
                        report.converged += int(payload["summary"]["converged"])
                    todo.pop(futures[fut], None)
                    bar.update(1)
                    bar.set_postfix(converged=converged_before + report.converged)
            except cf.process.BrokenProcessPool:
                # a worker died: a new pool takes what is not stored yet
                executors.stop(ex, kill=True)
                restarts += 1
                if restarts > MAX_RESTARTS:
                    raise
                continue
            except cf.TimeoutError:
                executors.stop(ex, kill=True)
                raise _Deadline from None
            except BaseException:
                executors.stop(ex, kill=True)
                raise
            executors.stop(ex, kill=False)
    except KeyboardInterrupt:
        report.interrupted = True
    except _Deadline:
        report.timed_out = True
    finally:
        handler.hit = True  # from here on, Ctrl-C is ignored until the handler is restored
        if bar is not None:
            bar.close()
        if own:
            executors.close()
        if claimed:
            store.release()
        if main_thread:
            signal.signal(signal.SIGINT, previous)
        report.seconds = time.perf_counter() - t0
    return report

"""Running a sweep (:mod:`.spec`): on a local process pool or a Dask cluster, each run
stored in the results database when it finishes; resumable after Ctrl-C, a crash or
``kill -9``.

A run's seed depends only on the sweep's seed and the run's number within its point, so
its numbers do not depend on which worker ran it, or when; ``bodyexp run --seed S``
with the same settings gives the same run.
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import multiprocessing
import os
import time
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any

from ...model.config import Settings, SettingsError, from_dict
from ...model.files import one_line
from ...version import __version__
from ..spec import SweepSpec
from ..storage.store import Store, pack_records

SCHEDULER_ENV = "BODYEXP_SCHEDULER"
#: Seconds to wait for a Dask scheduler to answer.
SCHEDULER_TIMEOUT = 20
#: Times a broken local pool is replaced before the sweep gives up.
MAX_RESTARTS = 5
#: Seconds between a worker's checks that the sweep's process is still alive.
WATCH_SECONDS = 0.5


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
        # after a kill -9 of this process the system frees the pool's semaphores; the
        # resource tracker's warning that it found them "leaked" is not said
        quiet = "ignore:resource_tracker:UserWarning"
        given = os.environ.get("PYTHONWARNINGS", "")
        if quiet not in given:
            os.environ["PYTHONWARNINGS"] = f"{given},{quiet}" if given else quiet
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
    refused (:class:`bodyexp.experiments.storage.store.StoreBusy`), naming this one.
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
        # every run taken as done is checked whole (its row against its records), and a
        # run of another bodyexp counts only where this one replayed it (verify --record)
        marks = store.verified()
        other = {r["version"] for r in store.runs(set(done) & keys, against_records=True)
                 if marks.get(r["id"], {}).get("version") != __version__}  # fmt: skip
        other.discard(__version__)
        if other:
            raise SettingsError(
                f"{store.path} holds runs of this sweep made by bodyexp "
                f"{', '.join(sorted(other))}; this is {__version__}, whose runs may differ: "
                f"replay them with this one (`bodyexp verify {store.path} --record`) or give a "
                "new --db"
            )
        report = SweepReport(total=len(tasks), already=len(tasks) - len(todo))
        for sp in specs:
            store.add_sweep(sp.name, sp.to_dict(), _now(), [(s.hash, sd) for s, sd in sp.tasks()])
        converged_before = sum(r["converged"] for r in store.runs(keys))
        desc = specs[0].name if len(specs) == 1 else f"{len(specs)} sweeps"
        bar = tqdm(total=len(tasks), initial=report.already, desc=one_line(desc), unit="run",
                   disable=None if progress else True, dynamic_ncols=True)  # fmt: skip
        bar.set_postfix(converged=converged_before)
        restarts = 0
        while todo:
            ex = executors.make()
            try:
                # each run as it is: every setting it does not read at its default
                futures = {ex.submit(execute, s.normalised().to_json(), seed, key[0]): key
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

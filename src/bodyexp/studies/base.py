"""What a study declares, and what it is run with.

A study is a file of a declared kind (``kind = "..."`` in its ``[study]`` table) and a
module of this package that runs it: its stages (sweeps into the results database, each
resumable), the tables and figures it writes into its folder, and its summary (the table
the command line prints). The caller gives it a :class:`Runner`, which runs sweeps and
opens the database: the command line's prints progress and names its options; from
Python, :class:`LocalRunner` runs the sweeps on a local pool or a Dask cluster.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

#: Exit codes of a stage: done, stopped by Ctrl-C, stopped at its time budget.
DONE, INTERRUPTED, TIMED_OUT = 0, 130, 124


class Runner(Protocol):
    """Runs a study's sweeps and opens the database they fill."""

    def sweep(self, specs, name: str, seconds: float | None = None) -> int:
        """Run (or resume) ``specs`` (a sweep or a list of sweeps): DONE, INTERRUPTED or
        TIMED_OUT (``seconds``, a time budget, ran out first)."""

    def store(self) -> contextlib.AbstractContextManager:
        """The database, read only, for the length of a ``with`` block."""

    @property
    def db(self) -> Path:
        """The database's path (for a study that keeps state beside it)."""

    def say(self, text: str) -> None:
        """A line of progress (stderr on the command line)."""


@dataclass(frozen=True)
class Options:
    """The options of one run of a study, beside its file."""

    #: Runs per point instead of the file's (the studies that take it).
    runs: int | None = None
    #: Stop after the screening (the studies that have one).
    screening_only: bool = False


@dataclass
class Outcome:
    """What a study run gave: its exit code, the files it wrote (in order) and the one
    to print (its summary table)."""

    code: int
    files: list[Path] = field(default_factory=list)
    summary: Path | None = None
    #: Lines to say at the end (wall times).
    notes: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class Study:
    """A kind of study."""

    #: Its kind: the value of ``[study] kind`` in its files.
    kind: str
    #: One line: what it does.
    title: str
    #: ``run(data, source, out, runner, options) -> Outcome``; ``data`` the file's
    #: contents (its quick variant applied), ``out`` its folder.
    run: Callable[..., Outcome]
    #: The example file of its format (for --help and docs).
    format: str = ""
    #: The options of :class:`Options` it takes (others are refused, naming them).
    takes: frozenset[str] = frozenset()
    #: The extras it needs beyond figures ("" none; "search" for Optuna, ...).
    extras: tuple[str, ...] = ()
    #: For a kind whose files state hypotheses (:mod:`.confirm`): ``hypotheses(data,
    #: source) -> list`` checks them, ``judge(data, source, store, hypotheses,
    #: complete=False) -> list[Judged]`` judges them on the runs of ``data``'s seeds.
    hypotheses: Callable[..., list] | None = None
    judge: Callable[..., list] | None = None


def example_of(doc: str | None) -> str:
    """The example file in a module's docstring (the indented block after '::')."""
    doc = doc or ""
    return doc.split("::", 1)[1].strip("\n") if "::" in doc else ""


class LocalRunner:
    """A :class:`Runner` for Python: sweeps on ``workers`` local processes (or the Dask
    cluster at ``scheduler``) into the SQLite database ``db``, progress bars optional,
    lines said to ``say``."""

    def __init__(self, db: str | Path, workers: int | None = None, scheduler: str | None = None,
                 progress: bool = False, say: Callable[[str], Any] = print):  # fmt: skip
        self._db = Path(db)
        self.workers, self.scheduler, self.progress = workers, scheduler, progress
        self._say = say

    @property
    def db(self) -> Path:
        return self._db

    def say(self, text: str) -> None:
        self._say(text)

    def sweep(self, specs, name: str, seconds: float | None = None) -> int:
        from ..experiments.storage.store import Store
        from ..experiments.sweeps.sweep import Executors, run_sweep

        executors = Executors(self.workers, self.scheduler)
        try:
            store = Store(self._db)
            try:
                report = run_sweep(specs, store, executors=executors, progress=self.progress,
                                   seconds=seconds)  # fmt: skip
            finally:
                store.close()
        finally:
            executors.close()
        self.say(
            f"{name}: {report.already + report.ran} of {report.total} runs stored "
            f"({report.ran} run now)"
        )
        if report.interrupted:
            return INTERRUPTED
        return TIMED_OUT if report.timed_out else DONE

    @contextlib.contextmanager
    def store(self) -> Iterator:
        from ..experiments.storage.store import Store

        store = Store(self._db, readonly=True)
        try:
            yield store
        finally:
            store.close()

"""The search: readings proposed by Optuna over every open reading, each scored as the
paper's 4-run experiment, then the best held out (:mod:`bodyexp.experiments.search`);
resumable where it stopped."""

from __future__ import annotations

import time

from ..experiments import search as sr
from .base import DONE, TIMED_OUT, Outcome, Study, example_of


def run(data, source, out, runner, options) -> Outcome:
    from ..views.figures import plot_replication

    study = sr.parse_search(data, source)
    t0 = time.perf_counter()

    def say(k: int, n: int, label: str, value: float) -> None:
        runner.say(f"{study.name}: reading {k} of {n}: score {value:.3f} ({label})")

    def sweep(name):
        return lambda specs, seconds: runner.sweep(specs, name, seconds=seconds)

    code, rows = sr.search(study, runner.db, sweep(f"{study.name} reading"), progress=say,
                           timed_out=TIMED_OUT)  # fmt: skip
    if code != DONE:
        return Outcome(code)
    t1 = time.perf_counter()
    picked = sr.best(study, rows)

    def said(k: int, n: int, label: str) -> None:
        runner.say(f"{study.name}: held out {k} of {n}: {label}")

    code, done = sr.heldout(study, runner.db, picked, sweep(f"{study.name} held out"),
                            progress=said, timed_out=TIMED_OUT)  # fmt: skip
    if code != DONE:
        return Outcome(code)
    with runner.store() as store:
        held = sr.heldout_rows(store, study, done)
    left = [r for r in picked if r not in done]
    files = sr.write_tables(study, rows, held, out, left)
    files = [*files[:-1], *plot_replication(held, out, study.name), files[-1]]
    here = time.perf_counter() - t1
    total = sr.heldout_seconds(study, runner.db)
    return Outcome(DONE, files, files[-1],
                   [f"search {t1 - t0:.0f} s of wall time; held out {here:.0f} s in this "
                    f"command, {total:.0f} s over every command that ran it"])  # fmt: skip


STUDY = Study(
    kind="search",
    title="a model-based search over every open reading, scored as the paper's 4-run "
    "experiment, the best held out",
    run=run,
    format=example_of(sr.__doc__),
    extras=("search",),
)

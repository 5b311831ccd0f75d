"""The sensitivity study: each open setting varied on its own around the defaults
(:mod:`bodyexp.experiments.sensitivity`): one sweep per value, then the convergence rate,
trials and steps per value as tables and a figure."""

from __future__ import annotations

from ..experiments import sensitivity as sens
from .base import DONE, Outcome, Study, example_of


def run(data, source, out, runner, options) -> Outcome:
    from ..views.figures import plot_study

    study = sens.parse_study(data, source, runs=options.runs)
    code = runner.sweep(list(study.specs.values()), study.name)
    if code != DONE:
        return Outcome(code)
    with runner.store() as store:
        rows = sens.summarise(store, study)
    tables = sens.write_tables(rows, study, out)
    return Outcome(DONE, [*tables, *plot_study(rows, study, out)], tables[-1])


STUDY = Study(
    kind="sensitivity",
    title="each open setting varied on its own (convergence, trials, steps per value)",
    run=run,
    format=example_of(sens.__doc__),
    takes=frozenset({"runs"}),
)

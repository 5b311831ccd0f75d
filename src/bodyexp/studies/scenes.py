"""The scenes study: cases (and the ORCA baseline) in scenes of more robots and junctions,
each scene a sweep, with 95% intervals (:mod:`bodyexp.experiments.scenes`)."""

from __future__ import annotations

from ..experiments import scenes as sc
from .base import DONE, Outcome, Study, example_of


def run(data, source, out, runner, options) -> Outcome:
    from ..views.figures import plot_beyond

    study = sc.parse_scenes(data, source)
    code = runner.sweep(study.specs, study.name)
    if code != DONE:
        return Outcome(code)
    with runner.store() as store:
        rows = sc.summarise(store, study)
    tables = sc.write_tables(rows, out, study.name)
    return Outcome(DONE, [*tables, *plot_beyond(rows, out, study.name)], tables[-1])


STUDY = Study(
    kind="scenes",
    title="cases and the ORCA baseline in scenes of more robots, with 95% intervals",
    run=run,
    format=example_of(sc.__doc__),
)

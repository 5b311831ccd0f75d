"""The readings study: a (fractional) factorial over the paper's open readings screened on
a few seeds, then the chosen readings and the defaults on held-out seeds
(:mod:`bodyexp.experiments.readings`)."""

from __future__ import annotations

import time

from ..experiments import readings as rd
from .base import DONE, Outcome, Study, example_of


def run(data, source, out, runner, options) -> Outcome:
    from ..views.figures import plot_readings

    study = rd.parse_readings(data, source)
    t0 = time.perf_counter()
    code = runner.sweep(study.screening_specs(), f"{study.name} screening")
    if code != DONE:
        return Outcome(code)
    t1 = t2 = time.perf_counter()
    with runner.store() as store:
        screening = [rd.verdicts(store, study, r, heldout=False) for r in study.readings]
    heldout: list[dict] = []
    if not options.screening_only:
        picked = rd.chosen(study, screening)
        code = runner.sweep(rd.heldout_specs(study, picked), f"{study.name} held out")
        if code != DONE:
            return Outcome(code)
        t2 = time.perf_counter()
        with runner.store() as store:
            heldout = [rd.verdicts(store, study, r, heldout=True) for r in picked]
    files = [*rd.write_tables(study, screening, heldout, out),
             *plot_readings(study, screening, out)]  # fmt: skip
    timing = f"screening {t1 - t0:.0f} s, held out {t2 - t1:.0f} s of wall time"
    return Outcome(DONE, files, out / "readings.md", [timing])


STUDY = Study(
    kind="readings",
    title="the open readings varied jointly, screened, then checked on held-out seeds",
    run=run,
    format=example_of(rd.__doc__),
    takes=frozenset({"screening_only"}),
)

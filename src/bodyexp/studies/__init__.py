"""Studies: a file of a declared kind and the module that runs it (its sweeps, tables,
figures and summary). ``run_study(path, LocalRunner(db))`` runs one from Python;
``bodyexp study FILE`` from the command line."""

from .base import LocalRunner, Options, Outcome, Runner, Study
from .registry import KINDS, run_study, study

__all__ = ["KINDS", "LocalRunner", "Options", "Outcome", "Runner", "Study", "run_study", "study"]

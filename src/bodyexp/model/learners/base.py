"""What a learner declares: the interface every learner (or non-learning baseline)
implements.

A learner turns a built model (:class:`bodyexp.model.loop.model.Model`: the settings, the world
and the parameter vector), a seed and a random state into a
:class:`bodyexp.model.learners.results.RunResult`: per-trial records, convergence, the steps of the
solution. ``bodyexp.run`` dispatches to it, so sweeps, the results database, replay and
figures treat its runs like any run.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Learner:
    """A learner, or a baseline that plays without learning."""

    #: Its name: a value of ``learning.learner`` (or, for a baseline, its case's name).
    name: str
    #: One line: what it is.
    title: str
    #: ``run(model, seed, rng, trajectory_of, progress) -> RunResult``.
    run: Callable[..., Any]
    #: Whether it keeps Q-tables of Table 2's states (their memory is checked first).
    tables: bool = True
    #: The extra that its dependencies come with, if any ("" none).
    extra: str = ""
    #: Whether one of its trials can be played again, recorded step by step (replay,
    #: animations, trajectory plots).
    replays: bool = True
    #: ``evaluate(model, result, rng) -> Evaluation``: the learned policy played for
    #: ``run.evaluation_trials`` trials without learning (None: it has no learned policy
    #: to play apart from its run, as ORCA).
    evaluate: Callable[..., Any] | None = None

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

from ..registered import DECLARED, Declared


@dataclass(frozen=True)
class Learner:
    """A learner, or a baseline that plays without learning: what it does; what it is
    (its title, extra and capabilities) is its declaration, ``declared``
    (:mod:`bodyexp.model.registered`)."""

    #: Its name, as declared.
    name: str
    #: ``run(model, seed, rng, trajectory_of, progress) -> RunResult``.
    run: Callable[..., Any]
    #: ``evaluate(model, result, rng) -> Evaluation``: the learned policy played for
    #: ``run.evaluation_trials`` trials without learning (None: it has no learned policy
    #: to play apart from its run, as ORCA).
    evaluate: Callable[..., Any] | None = None
    #: ``sample(model, result, rng) -> Evaluation``, for a learner that ``samples``: the
    #: learned policy played with its own draws (None: it has no policy of its own).
    sample: Callable[..., Any] | None = None
    #: Its declaration (by default the one registered under its name).
    declared: Declared | None = None

    def __post_init__(self) -> None:
        if self.declared is None:
            object.__setattr__(self, "declared", DECLARED[self.name])

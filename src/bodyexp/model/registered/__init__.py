"""The learners there are, each declared by a module of this package (its name, the
module under ``bodyexp.model.learners`` that implements it, its extra, what it can do and
its own section of the settings), and the baselines that a case names.

Importing nothing of the model above its base, so that the settings gather the learners'
sections and name them (the values of ``learning.learner``) without importing any
learner; :mod:`bodyexp.model.learners.registry` imports a learner's implementation when a
run needs it. A new learner is its implementation, its declaration here and one line of
:data:`DECLARED`.
"""

from __future__ import annotations

from . import dqn, orca, ppo, q_table, vdn
from .base import Declared, Instead

#: Every learner's declaration, by name.
DECLARED: dict[str, Declared] = {
    d.name: d for d in (q_table.DECLARED, orca.DECLARED, dqn.DECLARED, ppo.DECLARED, vdn.DECLARED)
}
#: Each learner's name and its module in ``bodyexp.model.learners``.
LEARNERS = {name: d.module for name, d in DECLARED.items()}
#: The extra each learner's dependencies come with (none: the core's).
EXTRAS = {name: d.extra for name, d in DECLARED.items() if d.extra}
#: The baselines: a case of this name is played by this learner.
BASELINES = {d.baseline: name for name, d in DECLARED.items() if d.baseline}
#: The values of ``learning.learner``: the learners of the communication schemes.
NAMES: tuple[str, ...] = tuple(name for name, d in DECLARED.items() if d.learns)
#: The learners' sections of the settings: each name and its declaration.
SECTIONS: dict[str, type] = {d.section: d.settings for d in DECLARED.values() if d.section}

__all__ = ["BASELINES", "DECLARED", "EXTRAS", "LEARNERS", "NAMES", "SECTIONS",
           "Declared", "Instead", "extra_of", "playing"]  # fmt: skip

if len(SECTIONS) != sum(bool(d.section) for d in DECLARED.values()):
    raise ImportError("two learners declare one section of the settings")


def playing(case: str, learner: str) -> str:
    """The name of the learner that plays a run of ``case`` with ``learning.learner =
    learner``: a baseline's own, or ``learner``."""
    return BASELINES.get(case, learner)


def extra_of(case: str, learner: str) -> str | None:
    """The extra a run of ``case`` with ``learner`` needs (None: the core's)."""
    return EXTRAS.get(playing(case, learner))

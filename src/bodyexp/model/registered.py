"""The learners there are, by name: the module of each under ``learners/``, the extra its
dependencies come with, and the baselines that a case names.

Data only, importing nothing, so that the settings can name the learners (the values of
``learning.learner``) without importing them; :mod:`bodyexp.model.learners.registry`
imports each learner's module when a run needs it. A new learner is its module and one
line of :data:`LEARNERS`.
"""

#: Each learner's name and its module in ``bodyexp.model.learners``.
LEARNERS = {
    "q-table": "tabular",
    "orca": "orca",
    "dqn": "dqn",
    "ppo": "ppo",
}
#: The extra each learner's dependencies come with (none: the core's).
EXTRAS = {"orca": "orca", "dqn": "deep", "ppo": "deep"}
#: The baselines: a case of this name is played by this learner.
BASELINES = {"ORCA": "orca"}
#: The values of ``learning.learner``: the learners of the communication schemes.
NAMES: tuple[str, ...] = tuple(n for n in LEARNERS if n not in BASELINES.values())


def playing(case: str, learner: str) -> str:
    """The name of the learner that plays a run of ``case`` with ``learning.learner =
    learner``: a baseline's own, or ``learner``."""
    return BASELINES.get(case, learner)


def extra_of(case: str, learner: str) -> str | None:
    """The extra a run of ``case`` with ``learner`` needs (None: the core's)."""
    return EXTRAS.get(playing(case, learner))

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

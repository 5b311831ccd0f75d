"""The paper's learner: tabular SMDP Q-learning (its settings are the model's
``learning.*``, ``adjustment.*``)."""

from .base import Declared

DECLARED = Declared(
    name="q-table",
    module="tabular",
    title="SMDP Q-learning with a table of Table 2's states (Eqs. 1-2), Boltzmann selection",
    reads=(
        "learning.alpha",
        "learning.temperature",
        "learning.q_init",
        "learning.shared_table",
        "learning.selection",
        "adjustment.rule",
    ),
    explores="learning.temperature",
)

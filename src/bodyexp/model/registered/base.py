"""What a learner declares of itself, importing nothing of the model above its base: its
name, the module that implements it, its extra, what it can do and its settings."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple


class Instead(NamedTuple):
    """A setting of a learner's own that it reads in the place of a model's setting."""

    #: The model's setting (``learning.temperature``).
    model: str
    #: The learner's own (``deep.temperature``).
    own: str
    #: What the learner does with it, as a refusal of the model's setting says it: "dqn
    #: explores at deep.temperature".
    verb: str
    #: Whether its value fills the model's slot of the parameter vector (where the
    #: compiled code reads the model's setting for this learner too, as the temperature
    #: of Eq. 3's selection).
    slot: bool = False


@dataclass(frozen=True)
class Declared:
    """A learner's declaration (its implementation is ``bodyexp.model.learners.<module>``)."""

    #: Its name: a value of ``learning.learner`` (or the learner a baseline's case names).
    name: str
    #: Its module in ``bodyexp.model.learners`` (which holds its ``LEARNER``).
    module: str
    #: One line: what it is.
    title: str
    #: The extra its dependencies come with ("" none: the core's).
    extra: str = ""
    #: Whether it keeps Q-tables of Table 2's states (their memory is checked first).
    tables: bool = True
    #: Whether one of its trials can be played again, recorded step by step (replay,
    #: animations, trajectory plots).
    replays: bool = True
    #: For a baseline that does not learn: the case that chooses it (``case.name``), the
    #: way it is stored and drawn beside the cases ("" a learner of the schemes, chosen
    #: by ``learning.learner``).
    baseline: str = ""
    #: Its section of the settings (``<section>.*``; "" none), declared by ``settings``:
    #: a frozen dataclass of :func:`bodyexp.model.declare.setting` fields, read by this
    #: learner alone.
    section: str = ""
    settings: type | None = None
    #: The model's settings declared ``by = "declared"`` that it reads (as the paper's
    #: tables read ``learning.alpha``): no other learner reads them.
    reads: tuple[str, ...] = ()
    #: Settings of its own that it reads in the place of a model's setting
    #: (:class:`Instead`): a refusal of the model's setting names them, and where the
    #: compiled code reads the model's slot for this learner, its own fills it.
    instead: tuple[Instead, ...] = ()
    #: Whether its learned behaviour is a policy's own draw (a policy learner): its
    #: evaluation then plays the policy both ways, its most probable action ("greedy",
    #: at ``run.evaluation_temperature`` 0) and drawn from its own probabilities
    #: ("sampled"), and both are stored.
    samples: bool = False
    #: The setting that says how it explores while it learns (its Boltzmann temperature,
    #: its policy's entropy weight): named beside its numbers in the studies' tables.
    explores: str = ""

    @property
    def learns(self) -> bool:
        """Whether it learns (a baseline plays without learning)."""
        return not self.baseline

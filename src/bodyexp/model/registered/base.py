"""What a learner declares of itself, importing nothing of the model above its base: its
name, the module that implements it, its extra, what it can do and its settings."""

from __future__ import annotations

from dataclasses import dataclass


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
    #: a frozen dataclass of :func:`bodyexp.model.declare.setting` fields. A learner's
    #: section is left out of the settings hash while it holds its defaults (a run stored
    #: before the learner existed keeps its identity).
    section: str = ""
    settings: type | None = None
    #: The settings of its section that changed what it computes at their defaults after
    #: its runs were stored: part of the hash of its runs even at their defaults.
    keyed: tuple[str, ...] = ()

    @property
    def learns(self) -> bool:
        """Whether it learns (a baseline plays without learning)."""
        return not self.baseline

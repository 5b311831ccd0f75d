"""Learners: the paper's tabular SMDP Q-learning, the ORCA baseline, and any other, each
one module (:mod:`.base` for what a learner declares, :mod:`.registry` for adding one)."""

from .base import Learner
from .registry import BASELINES, NAMES, REGISTERED, learner, learner_of

__all__ = ["BASELINES", "NAMES", "REGISTERED", "Learner", "learner", "learner_of"]

"""The value-factorisation learner (VDN on the decision epochs): its settings ``vdn.*``."""

from __future__ import annotations

from dataclasses import dataclass

from ..declare import again
from .base import Declared, Instead
from .networks import ValueNetworkSettings


@dataclass(frozen=True)
class VdnSettings(ValueNetworkSettings):
    """The value-factorisation learner (``learning.learner = "vdn"``; D throughout: not
    in the paper): TorchRL's ``QMixerLoss`` with its ``VDNMixer`` on the batched world's
    decision epochs."""

    hidden: int = again(ValueNetworkSettings, "hidden", 64)
    """Units of each of the two hidden layers of the robots' shared Q-network. (D)"""
    batch: int = again(ValueNetworkSettings, "batch", 256)
    """Joint transitions (one decision epoch of one world) per gradient step. (D)"""
    replay: int = again(ValueNetworkSettings, "replay", 100_000)
    """Joint transitions the replay buffer keeps (the oldest are dropped). (D)"""
    train_every: int = again(ValueNetworkSettings, "train_every", 1)
    """Decision epochs of the batched world between gradient steps. (D)"""
    target_every: int = again(ValueNetworkSettings, "target_every", 200)
    warmup: int = again(ValueNetworkSettings, "warmup", 1000)
    """Joint transitions stored before the first gradient step. (D)"""
    temperature: float = again(ValueNetworkSettings, "temperature", 0.02)
    """Boltzmann temperature of the selection and action adjustment while it learns
    (D: the dqn learner's, ``deep.temperature``, for the same reason)."""


DECLARED = Declared(
    name="vdn",
    module="vdn",
    title="VDN (TorchRL's QMixerLoss and VDNMixer): one Q-network shared by the robots, "
    "their values summed into the team's, on the batched world's decision epochs",
    extra="deep",
    tables=False,
    replays=False,  # its trials run in parallel worlds
    section="vdn",
    settings=VdnSettings,
    reads=("learning.selection", "adjustment.rule"),
    instead=(
        Instead("learning.temperature", "vdn.temperature", "explores at", slot=True),
        Instead("learning.alpha", "vdn.lr", "learns at the rate"),
    ),
    explores="vdn.temperature",
)

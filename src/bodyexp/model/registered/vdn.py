"""The value-factorisation learner (VDN on the decision epochs): its settings ``vdn.*``."""

from __future__ import annotations

from dataclasses import dataclass

from ..declare import DEVICES, MAX_REWARD, Section, setting
from .base import Declared, Instead


@dataclass(frozen=True)
class VdnSettings(Section):
    """The value-factorisation learner (``learning.learner = "vdn"``; D throughout: not
    in the paper): TorchRL's ``QMixerLoss`` with its ``VDNMixer`` on the batched world's
    decision epochs."""

    worlds: int = setting(64, lo=1, hi=100_000)
    """Worlds trained on at once; trials are counted as they end. (D)"""
    hidden: int = setting(64, lo=1, hi=4096)
    """Units of each of the two hidden layers of the robots' shared Q-network. (D)"""
    lr: float = setting(1e-3, lo=0, hi=1, lo_open=True)
    """Adam's learning rate. (D)"""
    batch: int = setting(256, lo=1, hi=1_000_000)
    """Joint transitions (one decision epoch of one world) per gradient step. (D)"""
    replay: int = setting(100_000, lo=1, hi=100_000_000)
    """Joint transitions the replay buffer keeps (the oldest are dropped). (D)"""
    train_every: int = setting(1, lo=1, hi=1_000_000)
    """Decision epochs of the batched world between gradient steps. (D)"""
    target_every: int = setting(200, lo=1, hi=100_000_000)
    """Gradient steps between copies of the network into the target network. (D)"""
    warmup: int = setting(1000, lo=0, hi=100_000_000)
    """Joint transitions stored before the first gradient step. (D)"""
    temperature: float = setting(0.02, lo=0, hi=MAX_REWARD, lo_open=True)
    """Boltzmann temperature of the selection and action adjustment while it learns
    (D: the dqn learner's, ``deep.temperature``, for the same reason)."""
    device: str = setting("cpu", choices=DEVICES)
    """Where the network trains: 'cpu', or 'cuda' where a CUDA device is present. (D)"""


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

"""The settings every network learner shares (the base of the ``deep``, ``vdn`` and ``ppo``
sections): how many worlds it trains on, its layers, its learning rate, its device; and,
for the learners of Q-values from a replay buffer, the buffer, the updates and the
temperature they explore at. A learner's section adds its own and changes a default with
:func:`~bodyexp.model.declare.again`."""

from __future__ import annotations

from dataclasses import dataclass

from ..declare import DEVICES, MAX_REWARD, Section, setting


@dataclass(frozen=True)
class NetworkSettings(Section):
    """What every network learner is set by (D throughout: not in the paper)."""

    worlds: int = setting(64, lo=1, hi=100_000)
    """Worlds trained on at once (a batched world); trials are counted as they end. (D)"""
    hidden: int = setting(64, lo=1, hi=4096)
    """Units of each of the network's two hidden layers. (D)"""
    lr: float = setting(1e-3, lo=0, hi=1, lo_open=True)
    """Adam's learning rate. (D)"""
    device: str = setting("cpu", choices=DEVICES)
    """Where the network trains: 'cpu', or 'cuda' where a CUDA device is present. (D)"""


@dataclass(frozen=True)
class ValueNetworkSettings(NetworkSettings):
    """A network learner of Q-values from a replay buffer (D throughout)."""

    batch: int = setting(128, lo=1, hi=1_000_000)
    """Transitions per gradient step (drawn from the replay buffer). (D)"""
    replay: int = setting(50_000, lo=1, hi=100_000_000)
    """Transitions the replay buffer keeps (the oldest are dropped). (D)"""
    train_every: int = setting(4, lo=1, hi=1_000_000)
    """Steps of the batched world between gradient steps. (D)"""
    target_every: int = setting(250, lo=1, hi=100_000_000)
    """Gradient steps between copies of the network into the target network. (D)"""
    warmup: int = setting(1000, lo=0, hi=100_000_000)
    """Transitions stored before the first gradient step. (D)"""
    temperature: float = setting(0.02, lo=0, hi=MAX_REWARD, lo_open=True)
    """Boltzmann temperature of the network's selection and action adjustment while it
    learns, > 0. (D: the paper's T = 0.2 is a table's, whose values grow from 0 and
    part early; the network's values are near their true level from the first updates,
    where most actions differ by a tenth or two, so that at T = 0.2 it explores almost
    at random: docs/deep.md.)"""

"""The policy-gradient learner: its settings ``ppo.*``."""

from __future__ import annotations

from dataclasses import dataclass

from ..declare import MAX_REWARD, again, setting
from .base import Declared, Instead
from .networks import NetworkSettings

#: Critics of the policy-gradient learner: each robot's value of its own observation
#: (IPPO), or of every robot's (MAPPO).
CRITICS = ("local", "central")
#: The activation between the hidden layers of the policy and the critic.
ACTIVATIONS = ("tanh", "relu")


@dataclass(frozen=True)
class PolicySettings(NetworkSettings):
    """The policy-gradient learner (``learning.learner = "ppo"``; D throughout: not in
    the paper): TorchRL's PPO losses on the batched world's decision epochs."""

    hidden: int = again(NetworkSettings, "hidden", 64)
    """Units of each of the two hidden layers of the policy and of the critic. (D)"""
    lr: float = again(NetworkSettings, "lr", 3e-4)
    device: str = again(NetworkSettings, "device", "cpu")
    """Where the networks train: 'cpu', or 'cuda' where a CUDA device is present. (D)"""
    horizon: int = setting(16, lo=1, hi=100_000)
    """Decision epochs of every world collected between updates. (D)"""
    passes: int = setting(4, lo=1, hi=1000)
    """Passes of PPO over each collected batch. (D)"""
    minibatch: int = setting(1024, lo=1, hi=10_000_000)
    """Robot decisions per gradient step. (D)"""
    activation: str = setting("tanh", choices=ACTIVATIONS)
    """The activation of those layers: 'tanh' (D: as TorchRL's PPO tutorials), or 'relu',
    which on a CPU costs a fraction of tanh's time (``benchmarks/bench_learners.py``). (D)"""
    clip: float = setting(0.2, lo=0, hi=1, lo_open=True)
    """PPO's clipping of the probability ratio. (D)"""
    entropy: float = setting(0.01, lo=0, hi=MAX_REWARD)
    """Weight of the policy's entropy in the loss. (D)"""
    lmbda: float = setting(0.95, lo=0, hi=1)
    """GAE's lambda; its discount per epoch is gamma to the power of the epoch's cycles
    (learning.gamma, P). (D)"""
    critic: str = setting("local", choices=CRITICS)
    """'local': each robot's value of its own observation (IPPO); 'central': of every
    robot's observation, its own first (MAPPO). (D)"""


DECLARED = Declared(
    name="ppo",
    module="ppo",
    title="PPO (TorchRL's ClipPPOLoss and GAE) with one policy shared by the robots, on the "
    "batched world's decision epochs",
    extra="deep",
    tables=False,
    replays=False,  # its trials run in parallel worlds
    section="ppo",
    settings=PolicySettings,
    instead=(
        Instead(
            "learning.temperature",
            "ppo.entropy",
            "draws its actions from its policy, whose spread is weighted by",
        ),
        Instead("learning.alpha", "ppo.lr", "learns at the rate"),
    ),
    explores="ppo.entropy",
    samples=True,
)

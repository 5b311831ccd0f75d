"""The Q-network learner: its settings ``deep.*``."""

from __future__ import annotations

from dataclasses import dataclass

from ..declare import DEVICES, MAX_REWARD, Section, setting
from .base import Declared, Instead

OBSERVATIONS = ("table-2", "rich")


@dataclass(frozen=True)
class DeepSettings(Section):
    """The deep learner (``learning.learner = "dqn"``; D throughout: not in the paper)."""

    worlds: int = setting(32, lo=1, hi=100_000)
    """Worlds trained on at once (a batched world); trials are counted as they end. (D)"""
    hidden: int = setting(64, lo=1, hi=4096)
    """Units of each of the Q-network's two hidden layers. (D)"""
    lr: float = setting(1e-3, lo=0, hi=1, lo_open=True)
    """Adam's learning rate. (D)"""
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
    device: str = setting("cpu", choices=DEVICES)
    """Where the network trains: 'cpu', or 'cuda' where a CUDA device is present. (D)"""
    observation: str = setting("table-2", choices=OBSERVATIONS)
    """The network's input: 'table-2', Table 2's state one-hot per component (D: the
    paper's state); 'rich', that and, in the robot's frame, the vector to its goal, its
    speed, the nearest deep.neighbours robots (vector and relative velocity) and the
    nearest points of the deep.walls nearest walls (bodyexp.model.loop.features). (D)"""
    neighbours: int = setting(2, lo=0, hi=64, given=("deep.observation", "rich"))
    """Other robots in a rich observation, nearest first. (D)"""
    walls: int = setting(2, lo=0, hi=64, given=("deep.observation", "rich"))
    """Walls in a rich observation, nearest first. (D)"""
    double: bool = False
    """Double DQN: the target's next action chosen by the network, valued by the target
    network (Eq. 2's max otherwise). (D)"""
    temperature: float = setting(0.02, lo=0, hi=MAX_REWARD, lo_open=True)
    """Boltzmann temperature of the network's selection and action adjustment while it
    learns, > 0. (D: the paper's T = 0.2 is a table's, whose values grow from 0 and
    part early; the network's values are near their true level from the first updates,
    where most actions differ by a tenth or two, so that at T = 0.2 it explores almost
    at random: docs/deep.md.)"""


DECLARED = Declared(
    name="dqn",
    module="dqn",
    title="SMDP Q-learning with one Q-network shared by the robots, on a batched world",
    extra="deep",
    tables=False,
    replays=False,  # its trials run in parallel worlds, one network learning from all
    section="deep",
    settings=DeepSettings,
    reads=("learning.selection", "adjustment.rule"),
    instead=(
        Instead("learning.temperature", "deep.temperature", "explores at", slot=True),
        Instead("learning.alpha", "deep.lr", "learns at the rate"),
    ),
    explores="deep.temperature",
)

"""The Q-network learner: its settings ``deep.*``."""

from __future__ import annotations

from dataclasses import dataclass

from ..declare import again, setting
from .base import Declared, Instead
from .networks import ValueNetworkSettings

OBSERVATIONS = ("table-2", "rich")


@dataclass(frozen=True)
class DeepSettings(ValueNetworkSettings):
    """The deep learner (``learning.learner = "dqn"``; D throughout: not in the paper)."""

    worlds: int = again(ValueNetworkSettings, "worlds", 32)
    hidden: int = again(ValueNetworkSettings, "hidden", 64)
    """Units of each of the Q-network's two hidden layers. (D)"""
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

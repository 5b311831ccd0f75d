"""bodyexp: body-expansion behaviour of two robots that learn to pass each other.

A fast, faithful implementation of "Adaptive Action Selection of Body Expansion
Behavior in Multi-Robot System Using Communication": SMDP Q-learning robots whose
actions include requests to the other robot, with an action adjustment function.
"""

from .model.config import Settings, SettingsError, from_dict, load_toml
from .model.runs.run import RunResult, run
from .model.words import OUTCOMES
from .model.world.scenario import crossroad, straightway
from .model.world.world import World
from .version import __version__

__all__ = [
    "OUTCOMES",
    "RunResult",
    "Settings",
    "SettingsError",
    "World",
    "__version__",
    "crossroad",
    "from_dict",
    "load_toml",
    "run",
    "straightway",
]

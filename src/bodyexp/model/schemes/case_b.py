"""Case B: each robot broadcasts its latest move as information; nothing to obey."""

from .base import Scheme

SCHEME = Scheme(
    name="B",
    title="information: each robot's latest move, broadcast",
    message="move",
    speech=False,
    source="case B: the robots communicate their own action as information",
    colour="tab:blue",
    marker="s",
)

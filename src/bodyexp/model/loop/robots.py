"""A robot of the compiled loop's arrays, read by name: what the environments show of a
robot (its place, heading, speed, whether it is still active, whom it perceives, the
message it sees and its sender, what it says and to whom), without naming the arrays'
columns outside the loop."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .layout import (
    ACTIVE,
    HEAD,
    MESSAGE,
    MESSAGE_REQUEST,
    PERCEIVED,
    SEEN,
    SENDER,
    SIGNAL,
    SPEED,
    TARGET,
    X,
    Y,
)


@dataclass(frozen=True)
class Robot:
    """Robot ``i`` as the arrays ``rf`` and ``ri`` hold it now."""

    x: float
    y: float
    heading: int
    speed: float
    active: bool
    perceived: int
    seen: int
    sender: int
    signal: int
    target: int


def robot(rf: np.ndarray, ri: np.ndarray, i: int) -> Robot:
    return Robot(float(rf[i, X]), float(rf[i, Y]), int(ri[i, HEAD]), float(rf[i, SPEED]),
                 bool(ri[i, ACTIVE]), int(ri[i, PERCEIVED]), int(ri[i, SEEN]),
                 int(ri[i, SENDER]), int(ri[i, SIGNAL]), int(ri[i, TARGET]))  # fmt: skip


def speaks_requests(p: np.ndarray) -> bool:
    """Whether the scheme of the parameter vector ``p`` sends requests."""
    return int(p[MESSAGE]) == MESSAGE_REQUEST

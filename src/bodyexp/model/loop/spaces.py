"""The spaces of a run: the communication scheme its case names, its headings, its
Q-tables, its actions and the components of its state (Table 2's, and the scheme's
message). Everything outside the compiled loop that sizes a table, an observation or a
figure asks here."""

from __future__ import annotations

import math

from ..config import CASES, Settings
from ..errors import SettingsError
from ..schemes import NAMES, Scheme, scheme


def scheme_of(settings: Settings) -> Scheme:
    """The communication scheme of ``settings``' case; a baseline's case (ORCA, which
    drives the robots itself) sends nothing, as case C; any other name is refused."""
    name = settings.case.name
    if name in NAMES:
        return scheme(name)
    if name in CASES:
        return scheme("C")
    raise SettingsError(f"case.name = {name!r} is not allowed: one of {', '.join(CASES)}")


def n_headings(settings: Settings) -> int:
    return round(360.0 / settings.robot.turn_step)


def n_tables(settings: Settings, n_robots: int) -> int:
    """Q-tables of a run: one per robot, or one shared by all."""
    return 1 if settings.learning.shared_table else n_robots


def n_actions(settings: Settings) -> int:
    return scheme_of(settings).n_actions(settings.case.symbols)


def state_shape(settings: Settings) -> tuple[int, ...]:
    """Sizes of the state's components: size, other robot, goal, wall, message, speed.
    The message's values are the scheme's (``Scheme.message_values``)."""
    s = settings.sensing
    n_comm = scheme_of(settings).message_values(settings.case.symbols)
    return (2, s.other_sectors, s.goal_sectors, s.wall_sectors + 1, n_comm, 2)


def n_states(settings: Settings) -> int:
    return math.prod(state_shape(settings))

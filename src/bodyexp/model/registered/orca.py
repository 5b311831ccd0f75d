"""The ORCA baseline: no learning, chosen by its case; its settings ``orca.*``."""

from __future__ import annotations

from dataclasses import dataclass

from ..declare import MAX_LENGTH, Section, setting
from .base import Declared


@dataclass(frozen=True)
class OrcaSettings(Section):
    """The ORCA baseline (case 'ORCA'; D throughout: the paper has no baseline)."""

    neighbor_distance: float = setting(1500.0, lo=0, hi=MAX_LENGTH, lo_open=True, unit="mm")
    """Other robots within this distance are taken into account, mm (D)."""
    max_neighbors: int = setting(10, lo=1, hi=1000)
    """At most this many other robots are taken into account (D)."""
    time_horizon: float = setting(10.0, lo=0, hi=3600, lo_open=True, unit="s")
    """Velocities are kept free of collisions with other robots for this long, s (D)."""
    time_horizon_obstacles: float = setting(5.0, lo=0, hi=3600, lo_open=True, unit="s")
    """Velocities are kept free of collisions with walls for this long, s (D)."""
    margin: float = setting(5.0, lo=0, hi=MAX_LENGTH, unit="mm")
    """Added to the radius in ORCA's planning (not in bodyexp's collision test), mm (D)."""
    perturbation: float = setting(0.5, lo=0, hi=MAX_LENGTH, unit="mm/s")
    """Largest random change of a preferred velocity per step (from the run's seed),
    mm/s; breaks perfect symmetry (D)."""


DECLARED = Declared(
    name="orca",
    module="orca",
    title="ORCA (optimal reciprocal collision avoidance), no learning: one trial per seed",
    extra="orca",
    tables=False,
    baseline="ORCA",
    section="orca",
    settings=OrcaSettings,
)

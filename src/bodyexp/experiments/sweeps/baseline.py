"""Baseline sweeps: ORCA in a paper simulation (its widths) or a scenario, stored as case
'ORCA' of a sweep like any other, and read back with the straight-line bound."""

from __future__ import annotations

import math
from typing import Any

from ...model.config import SettingsError
from ..analysis.points import sweep_points
from ..spec import SweepSpec, config_path, load_spec, parse_spec
from ..storage.store import Store

PAPER = ("sim1", "sim2")


def baseline_spec(where: str | None, scenario: str | None, widths: list[float] | None,
                  robots: int | None, runs: int, seed: int) -> SweepSpec:  # fmt: skip
    """The ORCA sweep of a paper simulation (``where``: sim1, sim2) or of a scenario."""
    if (where is None) == (scenario is None):
        raise SettingsError("give a paper simulation (sim1, sim2) or --scenario, one of them")
    if where is not None:
        if where not in PAPER:
            raise SettingsError(f"{where!r} is not allowed: one of {', '.join(PAPER)}")
        paper = load_spec(config_path(where))
        world = paper.axes["world.name"][0]
        widths = widths or paper.axes["world.width"]
        name = f"orca-{where}"
    else:
        world = scenario
        widths = widths or [1500.0]
        name = f"orca-{scenario.rsplit('/', 1)[-1].removesuffix('.toml')}"
        if robots:
            name += f"-{robots}robots"
    sweep: dict[str, Any] = {"name": name, "world": world, "widths": list(widths),
                             "cases": ["ORCA"], "runs": runs, "seed": seed}  # fmt: skip
    if robots:
        sweep["robots"] = robots
    if runs != 4:
        sweep["name"] = f"{name}-{runs}runs"
    return parse_spec({"sweep": sweep}, source="baseline")


def straight_line_bound(settings) -> int:
    """Fewest steps in which every robot can be at its goal: the farthest goal (less the
    goal tolerance) at full speed, ignoring the others and the walls."""
    w = settings.build_world()
    step = settings.robot.speed_max * settings.robot.dt
    far = max(math.dist(w.starts[i], w.goals[i]) for i in range(w.robots))
    return max(1, math.ceil((far - settings.sensing.goal_tolerance) / step))


def baseline_rows(store: Store, spec: SweepSpec) -> list[dict[str, Any]]:
    """Per point: world, width, robots, runs, how many reached every goal, mean steps."""
    rows = []
    for settings, point in zip(spec.points(), sweep_points(store, spec), strict=True):
        rows.append({"world": settings.world.name, "width": settings.world.width,
                     "robots": settings.build_world().robots, "runs": point.runs,
                     "converged": point.converged,
                     "steps": point.steps if point.converged else None,
                     "bound": straight_line_bound(settings)})  # fmt: skip
    return rows

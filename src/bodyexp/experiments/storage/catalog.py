"""What a results database holds, for people: its sweeps, and its runs with the sweep
each belongs to and the settings in which it differs from the defaults."""

from __future__ import annotations

from typing import Any

from ...model.config import non_defaults
from .store import Store

#: Settings shown as columns of their own, left out of a run's "changed" settings.
COLUMNS = ("world.name", "world.width", "case.name")


def sweeps(store: Store) -> list[dict[str, Any]]:
    """A row per sweep: name, runs per point, points, runs stored of runs in total."""
    done = store.done_keys()
    rows = []
    for name, spec in store.sweeps().items():
        keys = store.sweep_keys(name)
        rows.append({
            "sweep": name, "runs_per_point": spec["runs"], "points": len(keys) // spec["runs"],
            "stored": len(keys & done), "total": len(keys),
        })  # fmt: skip
    return rows


def runs(store: Store, *, sweep: str | None = None, world: str | None = None,
         width: float | None = None, case: str | None = None, seed: int | None = None,
         converged: bool | None = None) -> list[dict[str, Any]]:  # fmt: skip
    """A row per stored run that matches every filter given."""
    member = store.memberships()
    keys = store.sweep_keys(sweep) if sweep is not None else None
    marks = store.verified()
    rows = []
    for r in store.runs(keys, against_records=True):
        if world is not None and r["world"] != world:
            continue
        if width is not None and r["width"] != width:
            continue
        if case is not None and r["case_name"] != case:
            continue
        if seed is not None and r["seed"] != seed:
            continue
        if converged is not None and bool(r["converged"]) != converged:
            continue
        rows.append({
            "id": r["id"], "sweeps": member.get(r["id"], []), "world": r["world"],
            "width": r["width"], "case": r["case_name"], "seed": r["seed"],
            "converged": bool(r["converged"]), "trials_to_convergence": r["trials_to_convergence"],
            "steps_at_convergence": r["steps_at_convergence"], "trials_run": r["trials_run"],
            "changed": non_defaults(r.settings, COLUMNS), "settings_hash": r["settings_hash"],
            "version": r["version"], "eval_trials": r["eval_trials"],
            "eval_goals": r["eval_goals"], "eval_steps": r["eval_steps"],
            "eval_sampled_trials": r["eval_sampled_trials"],
            "eval_sampled_goals": r["eval_sampled_goals"],
            "verified": marks.get(r["id"]),
        })  # fmt: skip
    return rows

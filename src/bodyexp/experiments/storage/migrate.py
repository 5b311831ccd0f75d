"""A results database's runs brought from keys of version 1 to version 2.

bodyexp 0.3.0 and before keyed a run by every setting, read or not
(:func:`bodyexp.model.keys.key_v1`); now a run's key holds only the settings it reads
(:func:`bodyexp.model.keys.key`). Migrating a database of schema 3 or 4 (done when it is
opened for writing, in the transaction that brings it to schema 5):

- each run's key becomes its key of version 2, its settings those it was run with with
  every setting it does not read at its default (what it is, however it was asked for);
- runs that become one run (the same key and seed: they differed only in a setting
  neither read, as case C at two values of ``case.hearing_range``) are kept once, the
  first stored, after their records and evaluations are found byte for byte equal
  (they are the same computation); records that differ refuse the migration;
- each sweep's members are its spec's runs under the new keys (or, where the spec no
  longer expands here, its stored members' new keys).

A row whose key is not the key of version 1 of its settings and scenario refuses the
migration, naming it: nothing is changed (the transaction is rolled back).
"""

from __future__ import annotations

import json
import sqlite3

from ...model.errors import SettingsError
from ...model.keys import key, key_v1
from . import integrity


class MigrationError(Exception):
    """A database that cannot be migrated; the message says why and where."""


def _settings(rid: int, text: str):
    try:
        return integrity._settings_of(text)
    except (SettingsError, ValueError, TypeError) as e:
        raise MigrationError(f"table runs, row {rid}, column settings: {e}") from None


def migrate_keys(db: sqlite3.Connection, write: bool = True) -> dict[str, int]:
    """Migrate the runs and sweep members of ``db`` (inside the caller's transaction) to
    keys of version 2; returns counts: runs rekeyed, runs kept once, sweeps. Without
    ``write``, only check that it can be done (MigrationError if not), changing nothing:
    a database that cannot be migrated is refused before it is opened for writing."""
    rows = db.execute("SELECT id, settings_hash, seed, settings, scenario FROM runs "
                      "ORDER BY id").fetchall()  # fmt: skip
    new_of: dict[str, str] = {}
    kept: dict[tuple[str, int], int] = {}
    merged = 0
    updates = []
    for rid, old, seed, settings_text, scenario_text in rows:
        s = _settings(rid, settings_text)
        texts = integrity.scenario_variants(scenario_text)
        text = next((t for t in texts if key_v1(s, t) == old), None)
        if text is None:
            raise MigrationError(
                f"table runs, row {rid}, column settings_hash: {old!r} is not the key of the "
                f"run's settings and scenario ({key_v1(s, scenario_text)}): a damaged or "
                "altered database, which cannot be migrated"
            )
        norm = s.normalised()
        new = key(norm, text)
        new_of[old] = new
        if (new, seed) in kept:
            _same(db, kept[new, seed], rid)
            merged += 1
            if not write:
                continue
            for table, column in (("evaluations", "run_id"), ("trials", "run_id"), ("runs", "id")):
                db.execute(f"DELETE FROM {table} WHERE {column} = ?", (rid,))
            continue
        kept[new, seed] = rid
        # the row's columns that repeat its settings follow them
        updates.append((new, json.dumps(norm.to_dict(), sort_keys=True), text, norm.world.name,
                        norm.world.width, norm.case.name, norm.adjustment.rule, rid))  # fmt: skip
    sweeps = db.execute("SELECT name, spec FROM sweeps").fetchall()
    if not write:
        return {"rekeyed": len(updates), "merged": merged, "sweeps": len(sweeps)}
    # two passes: no row takes a key that another holds before it has let go of it
    for rid in (u[-1] for u in updates):
        db.execute("UPDATE runs SET settings_hash = ? WHERE id = ?", (f"migrating {rid}", rid))
    db.executemany("UPDATE runs SET settings_hash = ?, settings = ?, scenario = ?, world = ?, "
                   "width = ?, case_name = ?, rule = ? WHERE id = ?", updates)  # fmt: skip
    for name, spec_text in sweeps:
        members = spec_members(spec_text)
        if members is None:
            old = db.execute("SELECT settings_hash, seed FROM sweep_runs WHERE sweep = ?",
                             (name,)).fetchall()  # fmt: skip
            members = {(new_of[h], seed) for h, seed in old if h in new_of}
        db.execute("DELETE FROM sweep_runs WHERE sweep = ?", (name,))
        db.executemany("INSERT OR IGNORE INTO sweep_runs VALUES (?, ?, ?)",
                       [(name, h, seed) for h, seed in sorted(members)])  # fmt: skip
    return {"rekeyed": len(updates), "merged": merged, "sweeps": len(sweeps)}


def spec_members(spec_text: str) -> set[tuple[str, int]] | None:
    """The (key, seed) of every run of a stored sweep spec, as a sweep of it stores them
    today; None where it does not expand here (a setting or a scenario file gone)."""
    from ..spec import SweepSpec

    try:
        spec = SweepSpec.from_dict(json.loads(spec_text))
        return {(s.hash, seed) for s, seed in spec.tasks()}
    except (SettingsError, ValueError, TypeError, KeyError, OSError):
        return None


def _same(db: sqlite3.Connection, first: int, other: int) -> None:
    """Refuse to keep two stored runs as one unless their records and evaluations are
    equal byte for byte."""
    for table, columns in (("trials", "records"), ("evaluations", "trials, goals, steps")):
        a = db.execute(f"SELECT {columns} FROM {table} WHERE run_id = ?", (first,)).fetchall()
        b = db.execute(f"SELECT {columns} FROM {table} WHERE run_id = ?", (other,)).fetchall()
        if a != b:
            raise MigrationError(
                f"runs {first} and {other} are one run under keys of version 2 (they differ "
                f"only in settings neither reads) but their {table} differ: not migrated"
            )

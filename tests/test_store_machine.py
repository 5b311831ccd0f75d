"""A state machine over the results database: random sequences of sweeps, interrupted
sweeps, changed cells and records, resumes and reads. Invariants: no run is lost or stored
twice, no changed value is shown as right (a read refuses it, naming where, or a replay
does), and every refusal is one clean line."""

from __future__ import annotations

import io
import json
import sqlite3

import numpy as np
import pytest
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, invariant, precondition, rule

from bodyexp.experiments.spec import parse_spec
from bodyexp.experiments.storage.store import Store, StoreError
from bodyexp.experiments.sweeps.sweep import run_sweep

#: Columns a read checks against the run's other cells and its records: a change of one
#: is refused on reading. (The seed is checked by a replay only.)
CHECKED = {
    "converged": lambda v: 1 - v,
    "trials_run": lambda v: v + 1,
    "env_steps": lambda v: v + 1,
    "decisions": lambda v: v + 3,
    "requests_sent": lambda v: v + 2,
    "width": lambda v: v + 100.0,
    "case_name": lambda v: "B" if v != "B" else "C",
    "robots": lambda v: v + 1,
    "outcomes": lambda v: json.dumps({"goal": 999}),
}


def _spec(seeds: int, name: str = "m"):
    return parse_spec({"sweep": {"name": name, "world": "straightway", "widths": [2400],
                                 "cases": ["A", "C"], "runs": seeds, "trials": 6}})  # fmt: skip


class StoreMachine(RuleBasedStateMachine):
    def __init__(self):
        super().__init__()
        import tempfile
        from pathlib import Path

        self.dir = tempfile.TemporaryDirectory()
        self.path = Path(self.dir.name) / "m.db"
        #: run id -> its row as stored, before any change
        self.truth: dict[int, dict] = {}
        #: run ids whose stored cells or records were changed since (and how)
        self.changed: dict[int, str] = {}
        self.refused = False

    def teardown(self):
        self.dir.cleanup()

    def _rows(self) -> dict[int, dict]:
        with sqlite3.connect(self.path) as con:
            con.row_factory = sqlite3.Row
            return {r["id"]: dict(r) for r in con.execute("SELECT * FROM runs")}

    @rule(seeds=st.integers(1, 3))
    def sweep(self, seeds):
        """A sweep, or a resume of one with more seeds (a sweep of its own name)."""
        try:
            with Store(self.path) as store:
                run_sweep(_spec(seeds, f"m{seeds}"), store, workers=1, progress=False)
        except StoreError as e:
            assert "\n" not in str(e)
            assert self.changed, f"a clean database refused: {e}"
            self.refused = True
            return
        for rid, row in self._rows().items():
            self.truth.setdefault(rid, row)

    @rule()
    def interrupted_sweep(self):
        """A sweep stopped at once (its time budget spent before any run): nothing
        half-stored."""
        before = self._rows() if self.path.exists() else {}
        try:
            with Store(self.path) as store:
                report = run_sweep(_spec(3, "m3"), store, workers=1, progress=False, seconds=0)
            assert report.timed_out
        except StoreError:
            assert self.changed
            return
        assert self._rows() == before

    @precondition(lambda self: self.truth)
    @rule(data=st.data(), column=st.sampled_from(sorted(CHECKED)))
    def change_cell(self, data, column):
        rid = data.draw(st.sampled_from(sorted(self.truth)))
        with sqlite3.connect(self.path) as con:
            (value,) = con.execute(f"SELECT {column} FROM runs WHERE id = ?", (rid,)).fetchone()
            con.execute(f"UPDATE runs SET {column} = ? WHERE id = ?", (CHECKED[column](value),
                                                                       rid))  # fmt: skip
        self.changed[rid] = column

    @precondition(lambda self: self.truth)
    @rule(data=st.data())
    def change_records(self, data):
        """Two trials' outcomes swapped where they differ, else one trial's steps: the
        row's sums may still hold."""
        rid = data.draw(st.sampled_from(sorted(self.truth)))
        with sqlite3.connect(self.path) as con:
            (blob,) = con.execute("SELECT records FROM trials WHERE run_id = ?", (rid,)).fetchone()
            z = np.load(io.BytesIO(blob))
            cols = {k: z[k].copy() for k in z.files}
            cols["steps"][0] = cols["steps"][0] + 1
            buf = io.BytesIO()
            np.savez_compressed(buf, **cols)
            con.execute("UPDATE trials SET records = ? WHERE run_id = ?", (buf.getvalue(), rid))
        self.changed[rid] = "records"

    @rule()
    def read(self):
        if not self.path.exists():
            return
        try:
            with Store(self.path, readonly=True) as store:
                shown = {r["id"]: r for r in store.runs(against_records=True)}
        except StoreError as e:
            assert "\n" not in str(e) and str(self.path) in str(e)
            assert self.changed, f"a clean database refused: {e}"
            return
        for rid, r in shown.items():  # what is shown as right is what was stored
            if rid in self.truth and rid not in self.changed:
                want = self.truth[rid]
                for column in ("converged", "trials_run", "env_steps", "decisions", "width",
                               "case_name", "robots", "seed"):  # fmt: skip
                    assert r[column] == want[column], (rid, column)
        assert not (set(self.changed) & set(shown)), "a changed run was shown as right"

    @invariant()
    def no_run_lost_or_doubled(self):
        if not self.path.exists():
            return
        rows = self._rows()
        assert set(self.truth) <= set(rows)  # nothing lost
        keys = [(r["settings_hash"], r["seed"]) for r in rows.values()]
        assert len(keys) == len(set(keys))  # nothing stored twice


@pytest.mark.slow
def test_the_store_under_random_sequences():
    run = StoreMachine.TestCase
    run.settings = settings(max_examples=12, stateful_step_count=8, deadline=None,
                            suppress_health_check=[HealthCheck.too_slow])  # fmt: skip
    run().runTest()

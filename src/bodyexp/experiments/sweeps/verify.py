"""Trust by replay: a stored run checked the strongest way there is, by running it again.

A run is a function of its settings, its seed and its scenario, and a results database
stores all three (the scenario as its text). Reading a database checks every value on
its own and against the others (:mod:`bodyexp.experiments.storage.integrity`), but a row
forged whole, its key computed again, reads as right: only a replay tells it apart.
:func:`verify` replays each run in the scenario of its stored text (no file of this
machine is opened, whatever the stored settings name) on a local process pool or a Dask
cluster, and compares what the replay gives with what is stored: every per-trial record,
the row's summary columns and its evaluations. A run of a learner trained on a CUDA
device is not replayed (its numbers are that device's), and says so.

With ``record``, each run that agrees is marked in the database as verified: by which
bodyexp, when, and a digest of what was verified (a later change of the row, its records
or its evaluations is seen). A mark in a file from someone else is what their bodyexp
said: only a replay of one's own proves a run.
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ...model.config import from_dict
from ...model.registered import DECLARED, playing
from ...version import __version__
from ..storage.store import Store, StoreError

#: The summary columns of a runs row that a replay gives again.
SUMMARY = ("converged", "trials_to_convergence", "steps_at_convergence", "trials_run",
           "env_steps", "decisions", "requests_sent", "requests_accepted", "outcomes",
           "request_types", "robots")  # fmt: skip
#: The evaluation columns (the play of run.evaluation_temperature, a policy's own draws).
EVALUATION = (("evaluation", "eval_"), ("sampled", "eval_sampled_"))


@dataclass
class Disagreement:
    """A stored value that the replay does not give: where, and both values."""

    table: str
    row: int
    column: str
    stored: Any
    replayed: Any

    def line(self, path) -> str:
        return (f"{path}: table {self.table}, row {self.row}, column {self.column}: stored "
                f"{_shown(self.stored)}, replayed {_shown(self.replayed)}")  # fmt: skip


@dataclass
class Verified:
    """One run's verification: agrees, disagrees (with the first disagreements), or not
    replayed here (``reason``)."""

    run_id: int
    disagreements: list[Disagreement] = field(default_factory=list)
    reason: str = ""
    seconds: float = 0.0

    @property
    def agrees(self) -> bool:
        return not self.reason and not self.disagreements


@dataclass
class VerifyReport:
    runs: list[Verified]
    seconds: float
    interrupted: bool = False

    @property
    def agreeing(self) -> list[Verified]:
        return [v for v in self.runs if v.agrees]

    @property
    def disagreeing(self) -> list[Verified]:
        return [v for v in self.runs if v.disagreements]

    @property
    def skipped(self) -> list[Verified]:
        return [v for v in self.runs if v.reason]


def _shown(v: Any, limit: int = 60) -> str:
    text = repr(v)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def not_replayable(settings) -> str:
    """Why a run of ``settings`` is not replayed here ("" where it is)."""
    d = DECLARED[playing(settings.case.name, settings.learning.learner)]
    if d.section and "device" in {f for f in vars(getattr(settings, d.section))}:
        device = getattr(settings, d.section).device
        if device != "cpu":
            return (f"trained on {device} ({d.section}.device): its numbers are that "
                    "device's, not replayed on this one")  # fmt: skip
    return ""


def replay(settings_text: str, seed: int, scenario_text: str) -> dict[str, Any]:
    """A stored run computed again (in a worker): its summary, evaluations and per-trial
    records, in the scenario of its stored text."""
    from ...model.runs.run import run

    settings = from_dict(json.loads(settings_text), world=False).normalised()
    reason = not_replayable(settings)
    if reason:
        return {"skipped": reason}
    t0 = time.perf_counter()
    result = run(settings, seed, world=settings.build_world(scenario_text))
    return {"summary": result.summary(), "records": dict(result.records.columns),
            "seconds": time.perf_counter() - t0}  # fmt: skip


def _equal(a: Any, b: Any) -> bool:
    if isinstance(a, float) or isinstance(b, float):
        return a is not None and b is not None and math.isclose(a, b, rel_tol=1e-12,
                                                                 abs_tol=1e-12)  # fmt: skip
    return a == b


def compare(stored, records: dict[str, np.ndarray], got: dict[str, Any]) -> list[Disagreement]:
    """The disagreements of a stored run (its row ``stored``, its ``records``) with its
    replay ``got`` (:func:`replay`): summary columns, evaluations, then records (the
    first trial that differs in each column)."""
    rid = stored["id"]
    out = []
    s = got["summary"]
    for column in SUMMARY:
        want = stored[column]
        have = s[column]
        if column == "converged":
            want, have = bool(want), bool(have)
        if not _equal(want, have):
            out.append(Disagreement("runs", rid, column, want, have))
    for key, prefix in EVALUATION:
        ev = s.get(key)
        for part in ("trials", "goals", "steps"):
            want = stored[f"{prefix}{part}"]
            have = None if ev is None else ev[part]
            if not _equal(want, have):
                out.append(Disagreement("evaluations", rid, f"{key}.{part}", want, have))
    rec = got["records"]
    for column in sorted(set(records) | set(rec)):
        a, b = records.get(column), rec.get(column)
        if a is None or b is None or len(a) != len(b):
            out.append(Disagreement("trials", rid, f"records.{column}",
                                    None if a is None else f"{len(a)} trials",
                                    None if b is None else f"{len(b)} trials"))  # fmt: skip
            continue
        diff = np.flatnonzero(~np.isclose(a.astype(float), b.astype(float), rtol=1e-12,
                                          atol=1e-12))  # fmt: skip
        if len(diff):
            k = int(diff[0])
            out.append(Disagreement("trials", rid, f"records.{column} (trial {k + 1})",
                                    a[k].item(), b[k].item()))  # fmt: skip
    return out


def choose(ids: list[int], runs: list[int] | None, sample: int | None, seed: int) -> list[int]:
    """The run ids to verify: ``runs`` (each must be stored), else a seeded sample of
    ``sample`` of them, else all."""
    if runs is not None:
        missing = sorted(set(runs) - set(ids))
        if missing:
            span = f"{min(ids)}..{max(ids)}" if ids else "none"
            raise StoreError(f"no run with id {missing[0]} in the database (its ids: {span})")
        return sorted(set(runs))
    if sample is not None and sample < len(ids):
        pick = np.random.default_rng(seed).choice(len(ids), size=sample, replace=False)
        return sorted(ids[k] for k in pick)
    return list(ids)


def verify(store: Store, *, runs: list[int] | None = None, sample: int | None = None,
           seed: int = 0, executors=None, progress: bool = True) -> VerifyReport:  # fmt: skip
    """Replay the chosen runs of ``store`` (read only) and compare each with what is
    stored. Ctrl-C stops at once, keeping what was verified."""
    from tqdm.auto import tqdm

    from .sweep import Executors

    t0 = time.perf_counter()
    stored = {r["id"]: r for r in store.runs()}
    chosen = choose(sorted(stored), runs, sample, seed)
    out: dict[int, Verified] = {}
    own = executors is None
    executors = executors or Executors()
    bar = tqdm(total=len(chosen), desc="verify", unit="run", disable=None if progress else True,
               dynamic_ncols=True)  # fmt: skip
    interrupted = False
    ex = None
    try:
        ex = executors.make()
        futures = {}
        for rid in chosen:
            r = stored[rid]
            text = json.dumps(r.settings, sort_keys=True)
            futures[ex.submit(replay, text, r["seed"], store.scenario(rid))] = rid
        for fut in cf.as_completed(futures):
            rid = futures[fut]
            got = fut.result()
            if "skipped" in got:
                out[rid] = Verified(rid, reason=got["skipped"])
            else:
                found = compare(stored[rid], store.records(rid), got)
                out[rid] = Verified(rid, found, seconds=got["seconds"])
            bar.update(1)
            bar.set_postfix(disagree=sum(bool(v.disagreements) for v in out.values()))
    except KeyboardInterrupt:
        interrupted = True
    finally:
        bar.close()
        if ex is not None:
            executors.stop(ex, kill=interrupted)
        if own:
            executors.close()
    return VerifyReport([out[k] for k in chosen if k in out], time.perf_counter() - t0,
                        interrupted)  # fmt: skip


def record(path, report: VerifyReport) -> int:
    """Mark each run of ``report`` that agrees as verified by this bodyexp (the
    database opened for writing); returns how many."""
    ids = [v.run_id for v in report.agreeing]
    with Store(path) as st:
        st.record_verified(ids, __version__)
    return len(ids)

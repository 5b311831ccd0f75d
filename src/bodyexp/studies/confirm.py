"""The confirmation protocol: a study's hypotheses, stated in its file before they are
tested, judged on a block of seeds that no study of the project has used.

A study file states its hypotheses in ``[[hypotheses]]`` tables (what is compared with
what, where, by which measure, in which direction: each kind says its keys) and the
protocol's settings in ``[confirmation]``::

    [confirmation]
    alpha = 0.05       # the level of the study's tests, after Holm's correction
    power = 0.8        # the power the seeds are chosen for ...
    effect = 0.3       # ... to detect a difference of rates of this size at least

``bodyexp study FILE --confirm`` runs the study unchanged but for its seeds: the seed
ledger's confirmation block of the study (:mod:`.ledger`), under the name
``<name>-confirm`` (its sweeps and tables apart from the exploration's), then judges each
hypothesis on those runs: its effect with a 95% interval, the one-sided p-value of its
test, Holm's correction over the study's hypotheses, and the verdict: **confirmed** when
the corrected p-value is at most ``alpha``, else **not confirmed**. Where the exploration's
runs are in the database too, their numbers stand beside, labelled. It writes
``<name>-confirmation.md``, ``.csv`` and ``.json``.

A kind that takes hypotheses declares two functions in its :class:`~.base.Study`:
``hypotheses(data, source) -> list`` (the file's hypotheses, checked) and ``judge(data,
source, store, hypotheses) -> list[Judged]`` (each one on the runs of ``data``'s seeds).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from statistics import NormalDist
from typing import Any

from ..experiments.analysis.stats import ALPHA, detectable, holm, power, runs_needed
from ..model.errors import SettingsError
from ..model.files import safe_name, write_csv, write_text
from .base import DONE, Options, Outcome, Runner, Study
from .ledger import Block
from .ledger import load as load_ledger

CONFIRMATION_KEYS = ("alpha", "power", "effect")
#: The suffix of a confirmation's name (its sweeps, tables, and files).
SUFFIX = "-confirm"


@dataclass(frozen=True)
class Protocol:
    """A file's ``[confirmation]`` table."""

    alpha: float = ALPHA
    power: float = 0.8
    effect: float = 0.3


@dataclass
class Judged:
    """One hypothesis judged on some runs.

    ``effect`` is what the hypothesis is about (the difference of two rates, or a
    probability), with its 95% interval; ``p`` the one-sided p-value of its test in the
    stated direction; ``p_holm`` that p-value after Holm's correction over the study's
    hypotheses (filled by :func:`decide`); ``detail`` the counts behind it.
    """

    name: str
    claim: str
    measure: str
    effect: float
    low: float
    high: float
    p: float
    improvement: float | None = None
    improvement_low: float | None = None
    improvement_high: float | None = None
    detail: dict[str, Any] = field(default_factory=dict)
    p_holm: float | None = None
    confirmed: bool | None = None
    #: The probability that a fresh block of the same size confirms it again, were the
    #: effect what this block found (at Holm's strictest level; filled by :func:`decide`).
    again: float | None = None
    #: Whether ``effect`` is a difference (shown with its sign) or a probability.
    difference: bool = True

    def shown(self) -> str:
        f = "+.2f" if self.difference else ".2f"
        return f"{self.effect:{f}} [{self.low:{f}}, {self.high:{f}}]"


def protocol(data: dict[str, Any], source: str) -> Protocol:
    table = data.get("confirmation", {})
    if not isinstance(table, dict):
        raise SettingsError(f"{source}: [confirmation] must be a table")
    unknown = [k for k in table if k not in CONFIRMATION_KEYS]
    if unknown:
        raise SettingsError(f"{source}: unknown key confirmation.{unknown[0]}: allowed are "
                            f"{', '.join(CONFIRMATION_KEYS)}")  # fmt: skip
    out = {}
    for key, lo, hi in (("alpha", 0.0, 0.5), ("power", 0.0, 1.0), ("effect", 0.0, 1.0)):
        v = table.get(key, getattr(Protocol, key))
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not lo < v < hi:
            raise SettingsError(f"{source}: confirmation.{key} = {v!r} is not allowed: a number "
                                f"in ({lo:g}, {hi:g})")  # fmt: skip
        out[key] = float(v)
    return Protocol(**out)


def hypotheses_of(found: Study, data: dict[str, Any], source: str) -> list:
    """The file's hypotheses, checked by its kind (SettingsError where there are none, or
    the kind takes none)."""
    if found.hypotheses is None:
        raise SettingsError(f"--confirm: a {found.kind} study states no hypotheses (the kinds "
                            "that do: learners, verdict)")  # fmt: skip
    if not data.get("hypotheses"):
        raise SettingsError(f"{source}: --confirm needs the hypotheses to confirm, stated in "
                            "the file before they are tested: [[hypotheses]] tables "
                            "(docs: the confirmation protocol)")  # fmt: skip
    return found.hypotheses(data, source)


def confirmation_variant(data: dict[str, Any], block: Block) -> dict[str, Any]:
    """The study's contents with the confirmation block's seeds and a name of its own."""
    study = dict(data["study"])
    study["name"] = f"{study.get('name', 'study')}{SUFFIX}"
    study["seed"] = block.first
    study["runs"] = block.runs
    return {**data, "study": study}


def decide(judged: list[Judged], alpha: float) -> list[Judged]:
    """Holm's correction over the hypotheses, each one's verdict, and the chance that a
    fresh block of the same size would confirm it again (:func:`again`)."""
    level = alpha / max(1, len(judged))
    for j, p in zip(judged, holm([j.p for j in judged]), strict=True):
        j.p_holm = p
        j.confirmed = p is not None and p <= alpha
        j.again = again(j, level)
    return judged


def again(j: Judged, level: float) -> float | None:
    """The power of the hypothesis's own test at ``level`` on a fresh block of the same
    size, were the truth what this block found: for two rates the exact power of the
    one-sided Fisher test at the two observed rates; for a probability against a
    threshold the normal power of its distance in standard errors. Taken at the observed
    effect it is optimistic (an effect found significant tends to be found larger than it
    is), so it marks a confirmation as weak, never as sure."""
    d = j.detail
    if d.get("rate_against") is not None:
        p1, p2 = d["rate"], d["rate_against"]
        if d.get("direction") == "less":
            p1, p2 = 1 - p1, 1 - p2
        return power(int(d["n"]), int(d["n_against"]), p1, p2, level)
    if d.get("se") is not None and d.get("threshold") is not None:
        gap = j.effect - d["threshold"]
        gap = gap if d.get("expect") == "replicates" else -gap
        if d["se"] <= 0:
            return 1.0 if gap > 0 else 0.0
        return NormalDist().cdf(gap / d["se"] - NormalDist().inv_cdf(1 - level))
    return None


def _fmt(v: Any, spec: str = ".2f") -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    return format(v, spec)


def _p(v: float | None) -> str:
    if v is None:
        return "–"
    return f"{v:.2g}" if v < 0.001 else f"{v:.3f}"


def power_note(judged: list[Judged], proto: Protocol, runs: int) -> list[str]:
    """Per hypothesis of two rates: the smallest change from the compared case's rate (a
    rise for 'greater', a fall for 'less') that ``runs`` seeds detect with the protocol's
    power at Holm's strictest level (alpha / m), and the seeds its effect of interest
    needs. The power is computed from the compared case's rate, never from the rate the
    hypothesis is about (a fall from p is a rise of the failures from 1 - p)."""
    m = max(1, len(judged))
    level = proto.alpha / m
    lines = []
    for j in judged:
        rate = j.detail.get("rate_against")
        if rate is None:
            continue
        less = j.detail.get("direction") == "less"
        word = "fall" if less else "rise"
        base = min(1 - rate if less else rate, 1 - 1e-9)
        d = detectable(runs, base, alpha=level, target=proto.power)
        room = 1 - base
        if proto.effect > room:
            needs = f"a {word} of {proto.effect:g} is more than the {room:.2f} it has room for"
        else:
            need = runs_needed(proto.effect, base, alpha=level, target=proto.power)
            needs = f"a {word} of {proto.effect:g} needs {need or 'more than 512'} seeds"
        seen = (f"detect a {word} of {d:.2f} or more" if d is not None
                else f"detect no {word} at all")  # fmt: skip
        lines.append(f"- {j.name}: from {rate:.2f}, {runs} seeds a case {seen} with power "
                     f"{proto.power:g} at alpha {level:.3g}; {needs}")  # fmt: skip
    return lines


def write(name: str, judged: list[Judged], explored: list[Judged] | None, block, proto: Protocol,
          out: Path, extra: list[str]) -> list[Path]:  # fmt: skip
    """The confirmation's tables: Markdown, CSV and JSON."""
    out.mkdir(parents=True, exist_ok=True)
    base = safe_name(name)
    by_name = {j.name: j for j in explored or []}
    rows = []
    for j in judged:
        e = by_name.get(j.name)
        rows.append({
            "hypothesis": j.name, "claim": j.claim, "measure": j.measure,
            "effect": j.effect, "low": j.low, "high": j.high,
            "improvement": j.improvement, "improvement_low": j.improvement_low,
            "improvement_high": j.improvement_high, "p": j.p, "p_holm": j.p_holm,
            "confirmed": j.confirmed, "again": j.again,
            "robust": bool(j.confirmed) and j.again is not None and j.again >= proto.power,
            "seeds": f"{block.first}-{block.last}",
            **{f"detail_{k}": v for k, v in j.detail.items()},
            "explored_effect": None if e is None else e.effect,
            "explored_low": None if e is None else e.low,
            "explored_high": None if e is None else e.high,
            "explored_p_holm": None if e is None else e.p_holm,
        })  # fmt: skip
    header = list(dict.fromkeys(k for r in rows for k in r))
    files = [write_csv(out / f"{base}-confirmation.csv", header,
                       [[r.get(k) for k in header] for r in rows])]  # fmt: skip
    files.append(write_text(out / f"{base}-confirmation.json", json.dumps(
        {"study": name, "seeds": [block.first, block.last], "alpha": proto.alpha,
         "power": proto.power, "effect": proto.effect, "hypotheses": rows},
        indent=1, default=str) + "\n"))  # fmt: skip
    confirmed = sum(bool(j.confirmed) for j in judged)
    weak = sum(bool(r["confirmed"]) and not r["robust"] for r in rows)
    md = [f"# {name}: the hypotheses on fresh seeds", "",
          f"Confirmation block: seeds {block.first}-{block.last} ({block.runs} a point), from "
          "the seed ledger; no study of the project used them to choose a hypothesis. Each "
          "hypothesis was stated in the study file before this run. Effect: its 95% "
          "interval; p: the one-sided test in the stated direction; Holm: corrected over the "
          f"study's {len(judged)} hypotheses; **confirmed** when Holm's p <= {proto.alpha:g}. "
          "Again: the chance that a fresh block of this size confirms it again, were the "
          "effect what this block found (optimistic: an effect found significant tends to be "
          f"found larger than it is); a confirmation with again below {proto.power:g} is "
          "marked *weak*: a lead for a larger block, not a conclusion.",
          "", f"{confirmed} of {len(judged)} confirmed, {weak} of them weakly.", "",
          "| hypothesis | measure | effect [95%] | P(improvement) [95%] | p | Holm | verdict |"
          " again | exploration: effect [95%], Holm |",
          "|---|---|---|---|---:|---:|---|---:|---|"]  # fmt: skip
    for j in judged:
        e = by_name.get(j.name)
        poi = "–" if j.improvement is None else (
            f"{j.improvement:.2f} [{j.improvement_low:.2f}, {j.improvement_high:.2f}]")  # fmt: skip
        ex = "–" if e is None else f"{e.shown()}, {_p(e.p_holm)}"
        weakly = j.again is None or j.again < proto.power
        word = ("not confirmed" if not j.confirmed else
                "**confirmed**, *weak*" if weakly else "**confirmed**")  # fmt: skip
        md.append(f"| {j.name} | {j.measure} | {j.shown()} | {poi} | {_p(j.p)} | "
                  f"{_p(j.p_holm)} | {word} | {_fmt(j.again)} | {ex} |")  # fmt: skip
    md += ["", *extra] if extra else []
    files.append(write_text(out / f"{base}-confirmation.md", "\n".join(md) + "\n"))
    return [*files, *_forest(name, judged, block, out, base, proto.power)]


def _forest(name: str, judged: list[Judged], block, out: Path, base: str,
            power_level: float) -> list[Path]:  # fmt: skip
    """The confirmation's forest plot: each hypothesis's effect with its interval."""
    from ..views.forest import plot_forest
    from .confirmations import row_of

    rows = [row_of(j.name, j.effect, j.low, j.high, bool(j.confirmed),
                   j.detail.get("rate_against"), str(j.detail.get("explores", "")),
                   j.again is not None and j.again >= power_level)
            for j in judged if j.effect is not None and math.isfinite(j.effect)]  # fmt: skip
    if not rows:
        return []
    title = f"{name}: each hypothesis on fresh seeds {block.first}-{block.last}"
    return plot_forest([(f"{name} (seeds {block.first}-{block.last})", rows)], out,
                       f"{base}-confirmation-forest", title)  # fmt: skip


def confirm(found: Study, data: dict[str, Any], source: str, out: Path, runner: Runner,
            options: Options, ledger_path: str | Path | None = None) -> Outcome:  # fmt: skip
    """Run the study ``data`` on its confirmation block and judge its hypotheses."""
    hyps = hypotheses_of(found, data, source)
    proto = protocol(data, source)
    name = data["study"].get("name")
    if not isinstance(name, str):
        raise SettingsError(f"{source}: --confirm needs study.name (the ledger's name of it)")
    ledger = load_ledger(ledger_path)
    block = ledger.confirmation(name)
    variant = confirmation_variant(data, block)
    runner.say(f"{name}: confirming {len(hyps)} hypotheses on {block}")
    outcome = found.run(variant, source, out, runner, options)
    if outcome.code != DONE:
        return outcome
    with runner.store() as store:
        judged = decide(found.judge(variant, source, store, hyps), proto.alpha)
        explored = _explored(found, data, source, store, hyps, proto)
    notes = power_note(judged, proto, block.runs)
    extra = ["## Power", "", *notes] if notes else []
    files = write(variant["study"]["name"], judged, explored, block, proto, out, extra)
    table = next(f for f in files if f.suffix == ".md")
    return Outcome(DONE, [*outcome.files, *files], table, outcome.notes)


def _explored(found, data, source, store, hyps, proto) -> list[Judged] | None:
    """The hypotheses on the exploration's seeds, where every one of their runs is
    stored; None otherwise."""
    try:
        judged = found.judge(data, source, store, hyps, complete=True)
    except MissingRuns:
        return None
    return decide(judged, proto.alpha)


class MissingRuns(Exception):
    """A judge was asked for complete runs and some are not stored."""

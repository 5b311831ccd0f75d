"""The verdict study: readings of the paper's model on held-out seeds, each of the paper's
statements judged on all of their runs at once (:mod:`bodyexp.experiments.analysis.pooled`).

Each reading is the paper's sweeps (its simulations, widths and budgets) with the
reading's settings, run on the held-out seeds ``seed .. seed + runs - 1``; a reading's
``cases`` limits its settings to those cases (the others are the defaults' runs, shared
with the defaults reading, not run again). Both statement sets are judged: as the paper
words them (:data:`bodyexp.experiments.analysis.statements.WORDED`) and the strict one the readings
and search studies score. A file::

    [study]
    kind = "verdict"
    name = "verdict"
    simulations = ["sim1"]     # sim1, sim2: the paper's sweeps
    seed = 16                  # the held-out seeds: seed .. seed + runs - 1
    runs = 64                  # runs per point
    sets = 4                   # seed sets of runs / sets each, for the spread between them
    need = [3, 4]              # a point is drawn at this many converged runs of 4: "more
                               # than 3 out of 4" read as 3 of 4, and literally (4 of 4)
    experiments = 2000         # 4-run experiments drawn for each probability
    resamples = 100            # bootstrap resamples of the runs (200 experiments each)
    paper_quick = false        # true: the simulations' quick variants (fewer widths, trials)

    [settings]                 # optional: for every reading's runs
    "run.evaluation_trials" = 0

    [[readings]]
    label = "defaults"

    [[readings]]
    label = "the paper's acceptance rule"
    cases = ["A"]              # optional: the settings apply to these cases only
    settings = { "adjustment.rule" = "both" }

    [[readings]]
    label = "a reading of A and B"
    cases = ["A"]
    settings = { "learning.selection" = "move-or-speak" }
    by_case = { B = { "case.request_lifetime" = 2 } }   # optional: more, case by case

    [[hypotheses]]             # optional: what --confirm tests on fresh seeds
    statement = "a-where-others-fail"
    reading = "the paper's acceptance rule"
    expect = "replicates"      # or "does not replicate"
    need = 3                   # default the first of study.need
    set = "worded"             # or "strict"

It writes ``<name>.csv`` (a row per reading, drawing rule, statement set and statement:
probability, interval, seed sets' range, verdict), ``<name>.json`` (the same, and the share of
requests obeyed) and ``<name>.md``.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..experiments.analysis.pooled import (
    NOT_REPLICATED,
    REPLICATES,
    RESAMPLES,
    THRESHOLD,
    pooled,
)
from ..experiments.analysis.replication import EXPERIMENTS, STRICT, point_runs
from ..experiments.analysis.statements import WORDED
from ..experiments.spec import SweepSpec, check_keys, config_path, load_spec
from ..model.config import LEARNING_CASES, SettingsError, from_dict
from ..model.files import write_csv, write_text
from .base import DONE, Outcome, Study, example_of

STUDY_KEYS = (
    "kind",
    "name",
    "simulations",
    "seed",
    "runs",
    "sets",
    "need",
    "paper_quick",
    "experiments",
    "resamples",
)
READING_KEYS = ("label", "cases", "settings", "by_case")
HYPOTHESIS_KEYS = ("name", "statement", "reading", "expect", "need", "set")
EXPECTS = (REPLICATES, NOT_REPLICATED)
SIMULATIONS = ("sim1", "sim2")
SETS = {"worded": WORDED, "strict": STRICT}
MAX_READINGS = 50


@dataclass(frozen=True)
class Reading:
    label: str
    settings: dict[str, Any] = field(default_factory=dict)
    cases: tuple[str, ...] | None = None
    #: Settings of some cases only, beside ``settings`` (a case's on top of them).
    by_case: dict[str, dict[str, Any]] = field(default_factory=dict)


@dataclass(frozen=True)
class VerdictStudy:
    name: str
    simulations: tuple[str, ...]
    seed: int
    runs: int
    sets: int
    #: The drawing rules: a point is drawn at this many converged runs of 4, each judged.
    need: tuple[int, ...]
    paper_quick: bool
    readings: tuple[Reading, ...]
    settings: dict[str, Any] = field(default_factory=dict)
    experiments: int = EXPERIMENTS
    resamples: int = RESAMPLES

    def spec(self, reading: Reading, sim: str) -> SweepSpec:
        """The paper's sweep ``sim`` with the reading's settings on the held-out seeds."""
        paper = load_spec(config_path(sim), quick=self.paper_quick)
        settings = {**paper.settings, **self.settings}
        overrides = dict(paper.overrides)
        if reading.cases is None:
            settings.update(reading.settings)
        else:
            for c in reading.cases:
                overrides[f"case.name={c}"] = {**overrides.get(f"case.name={c}", {}),
                                               **reading.settings}  # fmt: skip
        for c, more in reading.by_case.items():
            overrides[f"case.name={c}"] = {**overrides.get(f"case.name={c}", {}), **more}
        slug = re.sub(r"[^a-z0-9]+", "-", reading.label.lower()).strip("-") or "reading"
        spec = SweepSpec(f"{self.name}/{slug}/{sim}", paper.axes, self.runs, self.seed,
                         settings, overrides)  # fmt: skip
        spec.points()  # every setting validated before anything runs
        return spec

    def specs(self) -> list[SweepSpec]:
        return [self.spec(r, sim) for r in self.readings for sim in self.simulations]


def _int(st: dict, key: str, default: int, lo: int, hi: int, source: str) -> int:
    v = st.get(key, default)
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise SettingsError(f"{source}: study.{key} = {v!r} is not allowed: an integer in "
                            f"[{lo}, {hi}]")  # fmt: skip
    return v


def _settings_table(value: Any, where: str, source: str) -> dict[str, Any]:
    """A table of settings of the file, each checked (SettingsError naming ``where``)."""
    if not isinstance(value, dict):
        raise SettingsError(f"{source}: {where} must be a table of settings")
    try:
        from_dict(value, world=False)
    except SettingsError as e:
        raise SettingsError(f"{source}: {where}: {e}") from None
    return value


def parse_verdict(data: dict[str, Any], source: str = "verdict file") -> VerdictStudy:
    check_keys(data, ("study", "readings", "settings", "hypotheses", "confirmation"), "", source)
    st = check_keys(data.get("study", {}), STUDY_KEYS, "study.", source)
    name = st.get("name", "verdict")
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]{0,63}", name):
        raise SettingsError(f"{source}: study.name = {name!r} is not allowed: letters, digits, "
                            "'.', '_' and '-', at most 64")  # fmt: skip
    sims = st.get("simulations", ["sim1"])
    if (not isinstance(sims, list) or not sims or any(s not in SIMULATIONS for s in sims)
            or len(set(sims)) != len(sims)):  # fmt: skip
        raise SettingsError(f"{source}: study.simulations = {sims!r} is not allowed: a list of "
                            f"{', '.join(SIMULATIONS)}")  # fmt: skip
    runs = _int(st, "runs", 64, 4, 100_000, source)
    sets = _int(st, "sets", 4, 1, runs // 4, source)
    needs = st.get("need", 3)
    needs = needs if isinstance(needs, list) else [needs]
    if (not needs or len(set(map(str, needs))) != len(needs)
            or any(isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 4
                   for v in needs)):  # fmt: skip
        raise SettingsError(f"{source}: study.need = {st.get('need')!r} is not allowed: an "
                            "integer in [1, 4], or a list of them")  # fmt: skip
    seed = _int(st, "seed", 16, 0, 2**62, source)
    experiments = _int(st, "experiments", EXPERIMENTS, 100, 1_000_000, source)
    resamples = _int(st, "resamples", RESAMPLES, 10, 10_000, source)
    quick = st.get("paper_quick", False)
    if not isinstance(quick, bool):
        raise SettingsError(f"{source}: study.paper_quick = {quick!r} is not allowed: true or "
                            "false")  # fmt: skip
    given = data.get("readings", [{"label": "defaults"}])
    if not isinstance(given, list) or not 1 <= len(given) <= MAX_READINGS:
        raise SettingsError(f"{source}: [[readings]] must be 1 to {MAX_READINGS} tables")
    readings, labels = [], set()
    for k, r in enumerate(given):
        where = f"readings[{k}]."
        r = check_keys(r, READING_KEYS, where, source)
        label = r.get("label", f"reading {k}")
        if not isinstance(label, str) or not 0 < len(label) <= 80 or label in labels:
            raise SettingsError(f"{source}: {where}label = {label!r} is not allowed: a text of "
                                "1 to 80 characters, one per reading")  # fmt: skip
        labels.add(label)
        settings = _settings_table(r.get("settings", {}), f"{where}settings", source)
        cases = r.get("cases")
        if cases is not None and (not isinstance(cases, list) or not cases
                                  or any(c not in LEARNING_CASES for c in cases)):  # fmt: skip
            raise SettingsError(f"{source}: {where}cases = {cases!r} is not allowed: a list of "
                                f"{', '.join(LEARNING_CASES)}")  # fmt: skip
        by_case = r.get("by_case", {})
        if not isinstance(by_case, dict) or any(c not in LEARNING_CASES for c in by_case):
            raise SettingsError(f"{source}: {where}by_case = {by_case!r} is not allowed: a table "
                                f"of cases ({', '.join(LEARNING_CASES)}), each a table of "
                                "settings")  # fmt: skip
        more = {c: dict(_settings_table(v, f"{where}by_case.{c}", source))
                for c, v in by_case.items()}  # fmt: skip
        readings.append(Reading(label, dict(settings), None if cases is None else tuple(cases),
                                more))  # fmt: skip
    common = _settings_table(data.get("settings", {}), "[settings]", source)
    study = VerdictStudy(name, tuple(sims), seed, runs, sets, tuple(needs), quick, tuple(readings),
                         dict(common), experiments, resamples)  # fmt: skip
    study.specs()
    return study


def judge(store, study: VerdictStudy, complete: bool = False) -> list[dict[str, Any]]:
    """A row per reading, drawing rule, statement set and statement (with ``complete``,
    :class:`bodyexp.studies.confirm.MissingRuns` where a point lacks runs)."""
    return [row for row, _ in _judged(store, study, complete)]


#: Judged studies of this process: (database, its runs, study) -> rows (the study's tables
#: and its hypotheses judge the same runs).
_JUDGED: dict[tuple[str, str, str], list] = {}


def _judged(store, study: VerdictStudy, complete: bool = False):
    """(row, its Pooled) of every reading, drawing rule, statement set and statement."""
    stored = store.db.execute("SELECT count(*), max(id) FROM runs").fetchone()
    key = (str(Path(store.path).resolve()), repr(stored), repr(study))
    if key in _JUDGED:
        return _JUDGED[key]
    out = []
    for k, reading in enumerate(study.readings):
        specs = {sim: study.spec(reading, sim) for sim in study.simulations}
        given = {sim: point_runs(store, spec) for sim, spec in specs.items()}
        if complete and any(p.runs < study.runs for pts in given.values() for p in pts):
            from .confirm import MissingRuns

            raise MissingRuns(f"{reading.label}: not every run of {study.runs} a point stored")
        obeyed = _obeyed(store, list(specs.values()))
        for need in study.need:
            for set_name, statements in SETS.items():
                got = pooled(given.get("sim1"), given.get("sim2"), statements, need=need,
                             sets=study.sets, seed=k, resamples=study.resamples,
                             experiments=study.experiments)  # fmt: skip
                for name, v in got.items():
                    if v is None:
                        continue
                    out.append(({"reading": reading.label, "need": need, "set": set_name,
                                 "statement": name, "probability": round(v.p, 4),
                                 "lo": round(v.lo, 4), "hi": round(v.hi, 4),
                                 "set_min": None if v.set_min is None else round(v.set_min, 4),
                                 "set_max": None if v.set_max is None else round(v.set_max, 4),
                                 "verdict": v.verdict, "runs": study.runs, "sets": study.sets,
                                 "obeyed": obeyed}, v))  # fmt: skip
    _JUDGED[key] = out
    return out


@dataclass(frozen=True)
class Hypothesis:
    """A statement's verdict under a reading, stated before it is tested."""

    name: str
    statement: str
    reading: str
    expect: str
    need: int
    set: str

    @property
    def claim(self) -> str:
        return (f"{self.statement} {self.expect} ({self.reading}; {self.need} of 4; "
                f"{self.set})")  # fmt: skip


def parse_hypotheses(data: dict[str, Any], source: str) -> list[Hypothesis]:
    """The file's ``[[hypotheses]]``, each checked against the study's readings, drawing
    rules and statements."""
    study = parse_verdict(data, source)
    given = data.get("hypotheses", [])
    if not isinstance(given, list) or not all(isinstance(h, dict) for h in given):
        raise SettingsError(f"{source}: hypotheses must be [[hypotheses]] tables")
    labels = [r.label for r in study.readings]
    out, names = [], set()
    for k, h in enumerate(given):
        where = f"hypotheses[{k}]."
        check_keys(h, HYPOTHESIS_KEYS, where, source)
        set_name = h.get("set", "worded")
        if set_name not in SETS:
            raise SettingsError(f"{source}: {where}set = {set_name!r} is not allowed: one of "
                                f"{', '.join(SETS)}")  # fmt: skip
        names_of = [*SETS[set_name], "all"]
        statement = h.get("statement")
        if statement not in names_of:
            raise SettingsError(f"{source}: {where}statement = {statement!r} is not allowed: one "
                                f"of {', '.join(names_of)}")  # fmt: skip
        reading = h.get("reading", labels[0])
        if reading not in labels:
            raise SettingsError(f"{source}: {where}reading = {reading!r} is not allowed: one of "
                                f"the study's readings ({'; '.join(labels)})")  # fmt: skip
        expect = h.get("expect")
        if expect not in EXPECTS:
            raise SettingsError(f"{source}: {where}expect = {expect!r} is not allowed: one of "
                                f"{', '.join(EXPECTS)}")  # fmt: skip
        need = h.get("need", study.need[0])
        if need not in study.need:
            raise SettingsError(f"{source}: {where}need = {need!r} is not allowed: one of the "
                                f"study's drawing rules ({study.need})")  # fmt: skip
        hyp = Hypothesis("", statement, reading, expect, need, set_name)
        name = h.get("name", hyp.claim)
        if not isinstance(name, str) or not name.strip() or name in names:
            raise SettingsError(f"{source}: {where}name = {name!r} is not allowed: a text, one "
                                "per hypothesis")  # fmt: skip
        names.add(name)
        out.append(Hypothesis(name, statement, reading, expect, need, set_name))
    return out


def judge_hypotheses(data, source, store, hypotheses: list[Hypothesis],
                     complete: bool = False) -> list:  # fmt: skip
    """Each hypothesis on the stored runs of ``data``'s seeds: the statement's
    replication probability with its 95% bootstrap interval, and the one-sided bootstrap
    p-value of its expected verdict."""
    from .confirm import Judged

    study = parse_verdict(data, source)
    pooled_of = {(r["reading"], r["need"], r["set"], r["statement"]): v
                 for r, v in _judged(store, study, complete)}  # fmt: skip
    out = []
    for h in hypotheses:
        v = pooled_of[(h.reading, h.need, h.set, h.statement)]
        out.append(Judged(h.name, h.claim, "replication probability", v.p, v.lo, v.hi,
                          v.p_value(h.expect),
                          detail={"statement": h.statement, "reading": h.reading,
                                  "need": h.need, "set": h.set, "expect": h.expect,
                                  "verdict": v.verdict, "resamples": v.resamples,
                                  "se": v.se, "threshold": THRESHOLD},
                          difference=False))  # fmt: skip
    return out


def _obeyed(store, specs: list[SweepSpec]) -> float | None:
    """The share of the requests case A's robots saw that they obeyed, over every run."""
    seen = accepted = 0
    for spec in specs:
        keys = {(s.hash, seed) for s, seed in spec.tasks() if s.case.name == "A"}
        for r in store.runs(keys):
            for counts in r["request_types"].values():
                seen += counts["seen"]
                accepted += counts["accepted"]
    return round(accepted / seen, 4) if seen else None


def summary_table(rows: list[dict[str, Any]], set_name: str = "worded",
                  need: int | None = None) -> list[str]:  # fmt: skip
    """The Markdown table of one statement set and drawing rule (``need``, default the
    first of the rows'): a row per statement, a column per reading, each cell
    "probability [interval] (seed sets' range) **verdict**". The README's and the docs'
    tables are this function's output for the stored rows (a test checks it)."""
    labels = list(dict.fromkeys(r["reading"] for r in rows))
    needs = list(dict.fromkeys(int(r.get("need", 3)) for r in rows))
    need = needs[0] if need is None and needs else need
    mine = [r for r in rows if r["set"] == set_name and int(r.get("need", 3)) == need]
    names = list(dict.fromkeys(r["statement"] for r in mine))
    cell = {(r["reading"], r["statement"]): r for r in mine}
    out = ["| statement | " + " | ".join(labels) + " |", "|---|" + "---|" * len(labels)]
    for n in names:
        parts = []
        for label in labels:
            r = cell.get((label, n))
            if r is None:
                parts.append("–")
                continue
            spread = "" if r["set_min"] is None else f" ({r['set_min']:.2f}-{r['set_max']:.2f})"
            word = f" **{r['verdict']}**" if r["verdict"] else ""
            parts.append(f"{r['probability']:.2f} [{r['lo']:.2f}, {r['hi']:.2f}]{spread}{word}")
        out.append(f"| {n} | " + " | ".join(parts) + " |")
    return out


def write_tables(study: VerdictStudy, rows: list[dict[str, Any]], out: Path) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    header = list(rows[0]) if rows else ["reading", "set", "statement"]
    csv = write_csv(out / f"{study.name}.csv", header, [[r[k] for k in header] for r in rows])
    js = write_text(out / f"{study.name}.json", json.dumps(rows, indent=1) + "\n")
    sims = ", ".join(study.simulations)
    md = [f"# {study.name}: the paper's statements on {study.runs} held-out runs per point", "",
          f"Simulations {sims}{' (quick variants)' if study.paper_quick else ''}; seeds "
          f"{study.seed}..{study.seed + study.runs - 1}, in {study.sets} sets; a point drawn at "
          f"{' or '.join(map(str, study.need))} of 4 (a table each). Each number is the "
          "probability that the paper's 4-run experiment "
          "shows the statement, from all the runs; [95% bootstrap interval over runs]; "
          "(lowest - highest of the seed sets). The verdict, by the rule fixed before the "
          f"numbers: replicates when the interval's lower end is at least {THRESHOLD}, does "
          f"not replicate when its upper end is below {THRESHOLD}, undecided otherwise.",
          ""]  # fmt: skip
    for need in study.need:
        rule = "a point drawn at 4 of 4 (\"more than 3\" read literally)" if need == 4 else (
            f"a point drawn at {need} of 4")  # fmt: skip
        for set_name in SETS:
            title = "statements as the paper words them" if set_name == "worded" else "strict set"
            md += [f"## The {title}, {rule}", "", *summary_table(rows, set_name, need), ""]
    share = {r["reading"]: r["obeyed"] for r in rows}
    md += ["Share of seen requests that case A's robots obeyed: "
           + ", ".join(f"{label} {'–' if v is None else f'{v:.2f}'}" for label, v in share.items()),
           ""]  # fmt: skip
    mdp = write_text(out / f"{study.name}.md", "\n".join(md))
    return [csv, js, mdp]


def run(data, source, out, runner, options) -> Outcome:
    study = parse_verdict(data, source)
    code = runner.sweep(study.specs(), study.name)
    if code != DONE:
        return Outcome(code)
    with runner.store() as store:
        rows = judge(store, study)
    files = write_tables(study, rows, out)
    return Outcome(DONE, files, files[-1])


STUDY = Study(
    kind="verdict",
    title="the paper's statements judged on every held-out run of each reading, with intervals",
    run=run,
    format=example_of(__doc__),
    hypotheses=parse_hypotheses,
    judge=judge_hypotheses,
)

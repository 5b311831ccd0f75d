"""The joint study of the paper's open readings: a (fractional) factorial over readings,
screened on a few seeds and reduced widths, the best readings then checked on the full
paper sweeps with seeds held out from the screening.

A readings file (TOML)::

    [study]
    kind = "readings"
    name = "readings"
    cases = ["A", "B", "C"]
    design = "fractional"      # "full", or the smallest resolution-V fraction
    runs = 8                   # screening seeds: seed .. seed + runs - 1
    seed = 0
    heldout_runs = 16          # held-out seeds: heldout_seed .. + heldout_runs - 1
    heldout_seed = 16
    heldout_quick = false      # true: held out on the paper sweeps' [quick] variants
    best = 3                   # readings carried to the held-out runs (besides the default)

    [study.worlds.straightway]
    widths = [800, 900, 2400]  # screening widths
    trials = 30000
    paper = "sim1"             # the full sweep of the held-out runs (a shipped sweep)

    [readings.request_answer]  # a factor: two readings of one open choice
    setting = "case.request_answer"
    values = ["each-decision", "once"]   # the first: the default reading
    cases = ["A"]              # where the choice means something (else left at the first)
    worlds = ["crossroad"]     # optional, likewise
    paper = "..."              # the paper's sentence it reads

A factor whose setting is ``run.steps_measure`` (how a run is summarised, not what it
computes) costs no runs: every design point is read under each of its values.

Each claim's test is the one of :mod:`bodyexp.experiments.analysis.claims`, on the study's widths;
a reading's score is the number of claims that hold, then the number that partly hold.
"""

from __future__ import annotations

import itertools
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..model.config import ANALYSIS_ONLY, SettingsError, read_toml
from ..model.files import write_csv, write_text
from ..model.schemes.registry import PAPER_CASES
from .analysis.claims import HOLDS, PARTLY, check_claims
from .analysis.points import sweep_points
from .analysis.replication import STATEMENTS, point_runs, replication
from .spec import SweepSpec, check_keys, study_variant
from .storage.store import Store
from .sweeps.design import design_points
from .sweeps.space import flag, parse_entry, parse_worlds, simulations, sweep_of

STUDY_KEYS = ("kind", "name", "cases", "design", "runs", "seed", "heldout_runs", "heldout_seed",
              "best", "worlds", "heldout_quick")  # fmt: skip
DESIGNS = ("full", "fractional")
#: Runs per point from which the replication probabilities are computed (a 4-run
#: experiment drawn from fewer is too close to the runs themselves).
REPLICATION_MIN_RUNS = 16
#: Largest number of design points a study may have.
MAX_POINTS = 4096


@dataclass(frozen=True)
class Factor:
    name: str
    setting: str
    values: tuple[Any, Any]
    cases: tuple[str, ...]
    worlds: tuple[str, ...]
    paper: str = ""

    @property
    def analysis(self) -> bool:
        return self.setting in ANALYSIS_ONLY


@dataclass(frozen=True)
class Reading:
    """One combination of the factors' values (0 = the first, the default reading)."""

    number: int
    levels: tuple[int, ...]

    def label(self, factors: list[Factor]) -> str:
        changed = [f"{f.name}={f.values[lv]}" for f, lv in zip(factors, self.levels, strict=True)
                   if lv]  # fmt: skip
        return ", ".join(changed) or "today's defaults"


@dataclass
class ReadingsStudy:
    name: str
    cases: list[str]
    worlds: dict[str, dict[str, Any]]
    factors: list[Factor]
    design: str
    runs: int
    seed: int
    heldout_runs: int
    heldout_seed: int
    best: int
    readings: list[Reading] = field(default_factory=list)
    #: the held-out runs on the quick variants of the paper's sweeps (``--quick``)
    heldout_quick: bool = False

    @property
    def simulated(self) -> list[Factor]:
        return [f for f in self.factors if not f.analysis]

    def spec(self, reading: Reading, world: str, *, heldout: bool) -> SweepSpec:
        """The sweep of ``reading`` in ``world``: the screening grid, or the full paper
        sweep with the held-out seeds."""
        chosen = [(f, f.values[lv]) for f, lv in zip(self.factors, reading.levels, strict=True)]
        source = f"readings study {self.name}"
        if heldout:
            return sweep_of(f"{self.name}/heldout/r{reading.number}/{world}", chosen, world,
                            self.cases, self.worlds[world], self.heldout_runs,
                            self.heldout_seed, paper=True, quick=self.heldout_quick,
                            source=source)  # fmt: skip
        return sweep_of(
            f"{self.name}/screening/r{reading.number}/{world}",
            chosen,
            world,
            self.cases,
            self.worlds[world],
            self.runs,
            self.seed,
            source=source,
        )

    def screening_specs(self) -> list[SweepSpec]:
        """Every sweep of the screening (a reading's analysis factors share its runs)."""
        out = {}
        for r in self.readings:
            for world in self.worlds:
                spec = self.spec(r, world, heldout=False)
                out.setdefault(spec.name, spec)
        return list(out.values())


def parse_readings(data: dict[str, Any], source: str = "readings file") -> ReadingsStudy:
    check_keys(data, ("study", "readings"), "", source)
    st = check_keys(data.get("study", {}), STUDY_KEYS, "study.", source)
    worlds = parse_worlds(st, source)
    cases = st.get("cases", list(PAPER_CASES))
    design = st.get("design", "fractional")
    if design not in DESIGNS:
        raise SettingsError(
            f"study.design = {design!r} is not allowed: one of {', '.join(DESIGNS)}"
        )
    ints = {}
    for key, default, lo in (("runs", 8, 1), ("seed", 0, 0), ("heldout_runs", 16, 1),
                             ("heldout_seed", 16, 0), ("best", 3, 0)):  # fmt: skip
        v = st.get(key, default)
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            raise SettingsError(f"study.{key} = {v!r} is not allowed: an integer >= {lo}")
        ints[key] = v
    if ints["seed"] + ints["runs"] > ints["heldout_seed"] and (
        ints["heldout_seed"] + ints["heldout_runs"] > ints["seed"]
    ):
        raise SettingsError(
            f"study.heldout_seed = {ints['heldout_seed']} is not allowed: the held-out seeds "
            f"must not overlap the screening seeds {ints['seed']}.."
            f"{ints['seed'] + ints['runs'] - 1}"
        )
    entries = data.get("readings", {})
    if not isinstance(entries, dict) or not entries:
        raise SettingsError(f"{source}: [readings] is empty: name at least one reading")
    factors = []
    for name, e in entries.items():
        x = parse_entry("readings", name, e, cases, worlds, source, two=True)
        factors.append(Factor(name, x.setting, (x.values[0], x.values[1]), x.cases, x.worlds,
                              x.paper))  # fmt: skip
    heldout_quick = flag(st, "heldout_quick")
    study = ReadingsStudy(str(st.get("name", "readings")), list(cases), worlds, factors, design,
                          **ints, heldout_quick=heldout_quick)  # fmt: skip
    sim = [i for i, f in enumerate(factors) if not f.analysis]
    ana = [i for i, f in enumerate(factors) if f.analysis]
    rows = design_points(len(sim), design)
    if len(rows) * 2 ** len(ana) > MAX_POINTS:
        raise SettingsError(f"{source}: {len(rows) * 2 ** len(ana)} readings; at most "
                            f"{MAX_POINTS} are allowed")  # fmt: skip
    number = 0
    for row in rows:
        for extra in itertools.product((0, 1), repeat=len(ana)):
            levels = [0] * len(factors)
            for i, lv in zip(sim, row, strict=True):
                levels[i] = int(lv)
            for i, lv in zip(ana, extra, strict=True):
                levels[i] = lv
            study.readings.append(Reading(number, tuple(levels)))
            number += 1
    for spec in study.screening_specs():  # every point valid before anything runs
        spec.points()
    return study


def load_readings(path: str | Path, quick: bool = False) -> ReadingsStudy:
    """A readings file, or (``quick``) its ``[quick]`` variant."""
    data = study_variant(read_toml(path, "readings file"), quick, str(path))
    return parse_readings(data, str(path))


# --- reading the results ---------------------------------------------------------------


def _points(store: Store, study: ReadingsStudy, reading: Reading, world: str, heldout: bool):
    return sweep_points(store, study.spec(reading, world, heldout=heldout))


def _sims(study: ReadingsStudy) -> tuple[str | None, str | None]:
    return simulations(study.worlds)


def verdicts(store: Store, study: ReadingsStudy, reading: Reading, heldout: bool) -> dict:
    """The five claims' verdicts for ``reading`` (screening or held-out runs)."""
    sim1, sim2 = _sims(study)
    p1 = _points(store, study, reading, sim1, heldout) if sim1 else None
    p2 = _points(store, study, reading, sim2, heldout) if sim2 else None
    claims = check_claims(p1, p2)
    row = {"reading": reading.number, "label": reading.label(study.factors)}
    for f, lv in zip(study.factors, reading.levels, strict=True):
        row[f.name] = f.values[lv]
    for c in claims:
        row[f"claim{c.number}"] = c.verdict
    row["holds"] = sum(c.verdict == HOLDS for c in claims)
    row["partly"] = sum(c.verdict == PARTLY for c in claims)
    row["evidence"] = {c.number: c.evidence for c in claims}
    row["converged"] = {f"{w}/{p.case}/{p.width:g}": f"{p.converged}/{p.runs}"
                        for w, pts in ((sim1, p1), (sim2, p2)) if pts for p in pts}  # fmt: skip
    runs = min((p.runs for pts in (p1, p2) if pts for p in pts), default=0)
    if runs >= REPLICATION_MIN_RUNS:  # the paper's 4-run experiment, drawn from these runs
        r1 = point_runs(store, study.spec(reading, sim1, heldout=heldout)) if sim1 else None
        r2 = point_runs(store, study.spec(reading, sim2, heldout=heldout)) if sim2 else None
        for need in (3, 4):
            probs = replication(r1, r2, need=need, seed=reading.number)
            for name, v in probs.items():
                row[f"rep{need}_{name}"] = v
    return row


def rank(rows: list[dict]) -> list[dict]:
    """Best first: most claims holding, then most partly holding, then the lower number
    (the default reading, number 0, wins a tie)."""
    return sorted(rows, key=lambda r: (-r["holds"], -r["partly"], r["reading"]))


def chosen(study: ReadingsStudy, screening: list[dict]) -> list[Reading]:
    """The readings of the held-out runs: the ``best`` of the screening and the default."""
    ranked = rank(screening)
    numbers = [r["reading"] for r in ranked[: study.best]]
    if 0 not in numbers:
        numbers.append(0)
    return [study.readings[n] for n in numbers]


def heldout_specs(study: ReadingsStudy, readings: list[Reading]) -> list[SweepSpec]:
    out = {}
    for r in readings:
        for world in study.worlds:
            spec = study.spec(r, world, heldout=True)
            out.setdefault(spec.name, spec)
    return list(out.values())


def effects(study: ReadingsStudy, rows: list[dict], score: str = "holds") -> dict[str, float]:
    """Main effects and two-way interactions of the factors on ``score`` (a column of the
    screening rows): mean at +1 minus mean at -1 of the factor (or of the product of two
    factors' +-1 codes)."""
    x = 2 * np.array([[study.readings[r["reading"]].levels[i] for i in range(len(study.factors))]
                      for r in rows]) - 1  # fmt: skip
    y = np.array([float(r[score]) for r in rows])
    out = {}
    names = [f.name for f in study.factors]
    for i, n in enumerate(names):
        out[n] = float(y[x[:, i] > 0].mean() - y[x[:, i] < 0].mean())
    for i, j in itertools.combinations(range(len(names)), 2):
        prod = x[:, i] * x[:, j]
        out[f"{names[i]} x {names[j]}"] = float(y[prod > 0].mean() - y[prod < 0].mean())
    return out


def write_tables(study: ReadingsStudy, screening: list[dict], heldout: list[dict],
                 out: Path) -> list[Path]:  # fmt: skip
    """screening.csv, heldout.csv, effects.csv, readings.json and readings.md."""
    out.mkdir(parents=True, exist_ok=True)
    names = [f.name for f in study.factors]
    cols = ["reading", *names, *[f"claim{i}" for i in range(1, 6)], "holds", "partly"]
    files = []
    for stem, rows in (("screening", rank(screening)), ("heldout", rank(heldout))):
        rep = [k for k in dict.fromkeys(k for r in rows for k in r) if k.startswith("rep")]
        files.append(write_csv(out / f"{stem}.csv", cols + rep,
                               ([r.get(c, "") for c in cols + rep] for r in rows)))  # fmt: skip
    with_claim_scores(screening)
    eff = {s: effects(study, screening, s) for s in EFFECT_SCORES} if screening else {}
    terms = next(iter(eff.values()), {})
    files.append(write_csv(out / "effects.csv", ["term", *eff],
                           ([t, *[f"{eff[s][t]:.4f}" for s in eff]] for t in terms)))  # fmt: skip
    files.append(
        write_text(
            out / "readings.json",
            json.dumps(
                {"screening": rank(screening), "heldout": rank(heldout)}, indent=1, default=str
            ),
        )
    )
    md = ["# The readings, screened and held out", "",
          f"Screening: {len(study.readings)} readings ({study.design} design over "
          f"{len(study.simulated)} simulated factors, {len(study.factors) - len(study.simulated)} "
          f"read from the same runs), seeds {study.seed}..{study.seed + study.runs - 1}.", "",
          "| rank | reading | 1 | 2 | 3 | 4 | 5 | holds | partly |",
          "|---:|---|---|---|---|---|---|---:|---:|"]  # fmt: skip
    short = {HOLDS: "holds", PARTLY: "partly", "does not hold": "no"}
    for k, r in enumerate(rank(screening)[:15], 1):
        md.append(f"| {k} | r{r['reading']}: {r['label']} | "
                  + " | ".join(short[r[f"claim{i}"]] for i in range(1, 6))
                  + f" | {r['holds']} | {r['partly']} |")  # fmt: skip
    last = study.heldout_seed + study.heldout_runs - 1
    md += ["", f"Held out: seeds {study.heldout_seed}..{last}, the full paper sweeps.", "",
           "| reading | 1 | 2 | 3 | 4 | 5 | holds | partly |",
           "|---|---|---|---|---|---|---:|---:|"]  # fmt: skip
    for r in rank(heldout):
        md.append(f"| r{r['reading']}: {r['label']} | "
                  + " | ".join(short[r[f"claim{i}"]] for i in range(1, 6))
                  + f" | {r['holds']} | {r['partly']} |")  # fmt: skip
    md += replication_table(heldout)
    files.append(write_text(out / "readings.md", "\n".join(md) + "\n"))
    return files


def replication_table(rows: list[dict]) -> list[str]:
    """Markdown: per reading, the replication probability of each statement in a 4-run
    experiment (a point drawn at 3 of 4 converged runs), all at once, the score, and the
    score when a point needs all 4 (docs/readings.md)."""
    rows = [r for r in rows if "rep3_score" in r]
    if not rows:
        return []
    names = list(STATEMENTS)
    md = ["", "Replication probabilities of a 4-run experiment (a point drawn at 3 of 4; "
          "score = the mean of the eight; last column: the score when a point needs 4 of 4):",
          "", "| reading | " + " | ".join(names) + " | all | score | score (4 of 4) |",
          "|---|" + "---:|" * (len(names) + 3)]  # fmt: skip

    def f(v):
        return "–" if v is None else f"{v:.2f}"

    for r in sorted(rows, key=lambda r: -r["rep3_score"]):
        md.append(
            f"| r{r['reading']}: {r['label']} | "
            + " | ".join(f(r[f"rep3_{n}"]) for n in names)
            + f" | {f(r['rep3_all'])} | {f(r['rep3_score'])} | {f(r['rep4_score'])} |"
        )
    return md


def with_claim_scores(rows: list[dict]) -> list[dict]:
    """Add to each row ``claim<i>_score`` (1 holds, 0.5 partly, 0 does not hold) and
    ``score``, their sum: a finer measure than ``holds`` for the effects."""
    value = {HOLDS: 1.0, PARTLY: 0.5}
    for r in rows:
        for i in range(1, 6):
            r[f"claim{i}_score"] = value.get(r[f"claim{i}"], 0.0)
        r["score"] = sum(r[f"claim{i}_score"] for i in range(1, 6))
    return rows


#: The columns of the screening rows the effects are computed on.
EFFECT_SCORES = ("holds", "score", *[f"claim{i}_score" for i in range(1, 6)])

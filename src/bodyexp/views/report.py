"""The reproduction report: Fig. 7 and Fig. 8 of both simulations, the paper's claims
checked one by one (4 runs per point as in the paper, and 16 runs with 95% intervals),
as Markdown and as a self-contained HTML page (images and animations embedded)."""

from __future__ import annotations

import dataclasses
import re
import time
from datetime import datetime
from pathlib import Path

import numpy as np

from ..experiments.analysis.claims import Claim, check_claims
from ..experiments.analysis.points import CI_MIN_RUNS, Point, sweep_points, write_tables
from ..experiments.analysis.replication import point_runs, replication
from ..experiments.analysis.statements import WORDED
from ..experiments.spec import SweepSpec
from ..experiments.storage.store import Store, StoreError
from ..model.config import LEARNING_CASES
from ..model.files import safe_name, subfolder, write_text
from .figures import paper_title, plot_paper_figures
from .page import md_code, md_text, render

SIMS = {
    "sim1": ("Simulation 1", "straightway", "configs/sim1.toml"),
    "sim2": ("Simulation 2", "crossroad", "configs/sim2.toml"),
}
PAPER_FIGURES = {
    7: "Fig. 7 of the paper plots the number of trials to convergence against the road width "
       "x for cases A, B and C (means of 4 runs, a point only where at least 3 of 4 converged). "
       "Its caption: case B did not converge at x = 800, 900 and case C did not converge at "
       "x = 800 (Sim. 1). Sec. 5.2: C converges fastest when the road is wide; B shows large "
       "oscillation; A converges where the others do not.",
    8: "Fig. 8 of the paper plots the number of steps of the converged solution against x. "
       "Sec. 5.2: case A tends to generate better (shorter) solutions than the others.",
}  # fmt: skip


class ReportError(Exception):
    """The database does not hold the sweeps the report needs; the message says which."""


def paper_sweeps(store: Store, sim: str, chosen: str | None = None
                 ) -> tuple[SweepSpec | None, SweepSpec | None]:  # fmt: skip
    """The sweeps to report for ``sim``: (4 runs per point, 16 or more runs per point).

    By default the sweep named ``sim`` (4 runs) and the largest ``sim-<N>runs`` with N >=
    16; the 4-run section falls back to the first 4 seeds of the larger one, then to the
    quick variant ``sim-quick`` (``bodyexp reproduce sim --quick``); (None, None) when the
    database holds none of them. ``chosen``
    names another sweep (its first 4 seeds, and all of them if it has 16 or more);
    "none" leaves the simulation out.
    """
    stored = store.sweeps()
    names = ", ".join(stored) or "none"
    if chosen == "none":
        return None, None
    if chosen is not None:
        if chosen not in stored:
            raise ReportError(
                f"--{sim} {chosen!r}: no such sweep in {store.path} (sweeps: {names})"
            )
        spec = _spec(store, chosen, stored[chosen])
        four = dataclasses.replace(spec, runs=min(4, spec.runs))
        return four, spec if spec.runs >= CI_MIN_RUNS else None
    many = [_spec(store, k, v) for k, v in stored.items()
            if k.startswith(f"{sim}-") and k.endswith("runs")]  # fmt: skip
    many = max((m for m in many if m.runs >= CI_MIN_RUNS), key=lambda m: m.runs, default=None)
    four = _spec(store, sim, stored[sim]) if sim in stored else None
    if four is None and many is not None:
        four = dataclasses.replace(many, runs=4)
    if four is None and f"{sim}-quick" in stored:
        four = _spec(store, f"{sim}-quick", stored[f"{sim}-quick"])
    return four, many


def _spec(store: Store, name: str, stored: dict) -> SweepSpec:
    """A stored sweep's spec with its points resolved. The paper's sweeps are in shipped
    scenarios: a world it names that is not one (a path) is refused before anything is
    read, since a database names it; one this bodyexp cannot make is refused too."""
    from ..model.config import SettingsError
    from ..model.world.scenario import shipped

    spec = SweepSpec.from_dict(stored)
    named = [*spec.axes.get("world.name", []), spec.settings.get("world.name", "straightway"),
             *(o["world.name"] for o in spec.overrides.values()
               if isinstance(o, dict) and "world.name" in o)]  # fmt: skip
    known = set(shipped())
    if any(not isinstance(w, str) or w not in known for w in named):
        worlds = ", ".join(repr(w)[:80] for w in named if not isinstance(w, str) or w not in known)
        raise StoreError(
            f"{store.path}: table sweeps, row {name!r:.60}, column spec: world {worlds} is not a "
            f"shipped scenario ({', '.join(sorted(known))}); the report reads the paper's sweeps, "
            "and a file a database names is not read"
        )
    try:
        spec.points()
    except SettingsError:
        worlds = ", ".join(repr(w)[:80] for w in spec.axes.get("world.name", []))
        raise StoreError(
            f"{store.path}: table sweeps, row {name!r:.60}, column spec: its points are not "
            f"runs this bodyexp can make here (world {worlds}: a shipped scenario, or a scenario "
            "file at that path on this machine, with settings it allows)"
        ) from None
    return spec


def is_quick(spec: SweepSpec) -> bool:
    """Is this the quick variant of a paper's sweep (fewer widths and trials), with its
    own number of runs or another (``sim1-quick``, ``sim1-quick-16runs``)?"""
    return re.search(r"-quick(-\d+runs)?$", spec.name) is not None


def _span(store: Store, spec: SweepSpec) -> tuple[float, float]:
    """(wall seconds from the first run's start to the last run's end, CPU seconds)."""
    runs = store.runs({(s.hash, seed) for s, seed in spec.tasks()}, against_records=True)
    if not runs:
        return 0.0, 0.0
    t0 = min(datetime.fromisoformat(r["started"]) for r in runs)
    t1 = max(datetime.fromisoformat(r["finished"]) for r in runs)
    return (t1 - t0).total_seconds(), sum(r["seconds"] for r in runs)


def _claims_md(claims: list[Claim]) -> list[str]:
    lines = ["| # | claim (paper, Sec. 5.2) | verdict | numbers |", "|---|---|---|---|"]
    for c in claims:
        ev = c.evidence.replace(" || ", " — ").replace("|", "/")
        lines.append(f"| {c.number} | {c.text} | **{c.verdict}** | {ev} |")
    return lines


#: Dots per inch of the report's animation: its legend's 7-point words are 10 pixels high,
#: readable where the page shows the frame at its own size (within the page's 1100 px).
ANIMATION_DPI = 100


def _animation(store: Store, spec: SweepSpec, points: list[Point], out: Path) -> Path | None:
    """A GIF of case A's converged solution at the narrowest width where A converged."""
    from ..model.runs.replay import ReplayMismatch, record_of, replay, replayable
    from .animate import animate

    drawn = sorted((p for p in points if p.case == "A" and p.converged), key=lambda p: p.width)
    for p in drawn:
        s = next(s for s in spec.points() if s.case.name == "A" and s.world.width == p.width)
        if not replayable(s):
            return None
        runs = [r for r in store.runs({(s.hash, spec.seed + k) for k in range(spec.runs)})
                if r["converged"]]  # fmt: skip
        if runs:
            r = runs[0]
            n = r["trials_to_convergence"]
            stored = record_of(store.records(r["id"]), n)
            try:
                rep = replay(r.settings, r["seed"], n, r["settings_hash"], stored, r.scenario)
            except ReplayMismatch as e:
                raise StoreError(f"{store.path}: table runs, row {r['id']}, column seed: "
                                 f"{e}") from None  # fmt: skip
            return animate(rep, out / safe_name(f"{spec.name}_A_{p.width:g}.gif"), fps=12,
                           dpi=ANIMATION_DPI)  # fmt: skip
    return None


def _prob(v: float | None) -> str:
    return "–" if v is None else f"{v:.2f}"


def _replication_md(replicated: dict[int, dict], source: str) -> list[str]:
    """The replication probabilities of the paper's statements (docs/readings.md)."""
    labels = {"claim1": "C converges fastest when the road is wide (both simulations)",
              "claim2": "B not drawn at 800 nor at 900 mm (Sim. 1)",
              "claim3": "C not drawn at 800 mm (Sim. 1)",
              "claim4-sim1": "A drawn where B and C are not, and wherever they are (Sim. 1)",
              "claim4-sim2": "the same in Sim. 2",
              "claim5": "A has the fewest steps (both simulations)",
              "drawn-sim1": "every point no caption names as failing is drawn (Sim. 1)",
              "drawn-sim2": "every point is drawn (Sim. 2)",
              "all": "all of them in one experiment",
              "score": "score: the mean of the eight"}  # fmt: skip

    md = ["## How likely the paper's own 4-run experiment shows each statement", "",
          f"From {source}: the share of 2,000 experiments of 4 runs per point, drawn "
          "without replacement, in which a statement is seen (`docs/readings.md` states "
          "them); a point is drawn at 3 of 4 converged runs, or at 4 of 4.", "",
          "| statement | 3 of 4 | 4 of 4 |", "|---|---:|---:|"]  # fmt: skip
    for name, label in labels.items():
        md.append(f"| {label} | {_prob(replicated[3][name])} | {_prob(replicated[4][name])} |")
    return [*md, ""]


def _worded_md(worded: dict[int, dict]) -> list[str]:
    """The same experiments read by the statements as the paper words them
    (:data:`bodyexp.experiments.analysis.statements.WORDED`)."""

    md = ["### The statements as the paper words them", "",
          "The set above is the strict one the readings and search studies score (claim 4 "
          "with the clause \"and wherever they are\", asked of the crossroad too, where every "
          "point is drawn: \"all\" is 0 there by construction). Each statement below is one "
          "sentence of the paper, tested as said beside it; together they can all hold "
          "(`bodyexp.experiments.analysis.statements`).", "",
          "| statement | tested | 3 of 4 | 4 of 4 |", "|---|---|---:|---:|"]  # fmt: skip
    for name, st in WORDED.items():
        quote, tested = (t.replace("|", "\\|") for t in (st.quote, st.tested))  # our own text
        md.append(f'| "{quote}" | {tested} | {_prob(worded[3][name])} | {_prob(worded[4][name])} |')
    for key, label in (("all", "all of them in one experiment"),
                       ("score", f"score: the mean of the {len(WORDED)}")):  # fmt: skip
        md.append(f"| {label} | | {_prob(worded[3][key])} | {_prob(worded[4][key])} |")
    return [*md, ""]


def _relative(paths, out: Path) -> set[str]:
    """Names relative to ``out`` (with /) of the files written there."""
    return {p.relative_to(out).as_posix() for p in paths}


def _sweep_line(store: Store, spec: SweepSpec, replayed: bool = False) -> str:
    wall, cpu = _span(store, spec)
    w = spec.axes.get("world.width") or [spec.points()[0].world.width]
    cases = md_text(", ".join(spec.axes["case.name"]))
    keys = {(s.hash, seed) for s, seed in spec.tasks()}
    runs = store.runs(keys)
    marks = store.verified()
    marked = sum(r["id"] in marks for r in runs)
    trust = ("every one replayed now and agreeing (`bodyexp report --verify`)" if replayed
             else f"{marked} of them recorded as verified by replay (`bodyexp verify --record`), "
             "the others checked by reading only")  # fmt: skip
    return (f"{md_code(spec.name)}: widths {w[0]:g}..{w[-1]:g} mm, cases {cases}, budget "
            f"{spec.points()[0].run.trials} trials, "
            f"seeds {spec.seed}..{spec.seed + spec.runs - 1} ({spec.runs} runs per point; wall "
            f"{wall:.0f} s from first start to last end, {cpu:.0f} s of the runs' own compute, "
            f"the compile of the trial loop not counted); {len(runs)} of its {len(keys)} runs "
            f"stored, {trust}")  # fmt: skip


def reference_lines(store: Store, sim: str, spec, points: dict[str, list[Point]]):
    """Fig. 8's references for a simulation: the straight-line bound at every width, and
    ORCA's steps where a sweep ``orca-<sim>`` or ``orca-<sim>-<N>runs`` (``bodyexp
    baseline orca <sim>``) is stored (the one of most runs); and a sentence on how far
    each case's solutions are from them."""
    from ..experiments.sweeps.baseline import straight_line_bound

    bound = {s.world.width: float(straight_line_bound(s)) for s in spec.points()}
    ref: dict[str, dict[float, float | None]] = {}
    import re

    stored = store.sweeps()
    names = [n for n in stored if re.fullmatch(rf"orca-{sim}(-\d+runs)?", n)]
    orca_name = max(names, key=lambda n: stored[n]["runs"], default=None)
    if orca_name is not None:
        orca_spec = _spec(store, orca_name, stored[orca_name])
        opts = sweep_points(store, orca_spec)
        ref[f"ORCA ({orca_spec.runs} runs; sweep {orca_name})"] = {
            p.width: (p.steps if p.converged else None) for p in opts}  # fmt: skip
    ref["straight-line bound (farthest goal at full speed)"] = bound
    pts = points.get("16") or points["4"]
    orca = next(iter(ref.values())) if orca_name else None
    parts = []
    for case in LEARNING_CASES:
        drawn = [p for p in pts if p.case == case and p.drawn and p.steps is not None]
        if not drawn:
            continue
        over_bound = np.mean([p.steps / bound[p.width] for p in drawn])
        text = f"{case} {over_bound:.2f}x the bound"
        if orca:
            ratios = [p.steps / orca[p.width] for p in drawn if orca.get(p.width)]
            if ratios:
                text += f", {np.mean(ratios):.2f}x ORCA"
        parts.append(text)
    line = (
        (
            "*Against a reference* (Fig. 8, mean over the drawn widths of the ratio of a "
            "case's steps to the reference's): " + "; ".join(parts) + "."
        )
        if parts
        else ""
    )
    if orca_name is None:
        line += (" ORCA is not drawn: its sweep is not in the database (`bodyexp baseline "
                 f"orca {sim} --db {store.path}` adds it).")  # fmt: skip
    return ref, line


def build_report(db: str | Path, out: str | Path, notes: str | None = None,
                 animations: bool = True, sweeps: dict[str, str | None] | None = None,
                 replayed: bool = False) -> list[Path]:  # fmt: skip
    """Write reproduction.md, reproduction.html and their figures into ``out``.

    ``notes`` (Markdown text) is appended; ``sweeps`` names the sweep to use per
    simulation (see :func:`paper_sweeps`); ``replayed``: every run of the database was
    replayed just before and agreed (the report says so).

    Raises:
        ReportError: a simulation's sweeps are not in the database, or none is reported.
    """
    t_start = time.perf_counter()
    sweeps = sweeps or {}
    store = Store(db, readonly=True)
    sections, claims_in, used = [], {}, []
    drawn: set[str] = set()  # the images this report wrote, relative to ``out``
    replicated: dict[int, dict] = {}  # need (3 or 4 of 4) -> replication probabilities
    worded: dict[int, dict] = {}  # the same, of the statements as the paper words them
    replicated_from = ""
    try:
        chosen = {sim: paper_sweeps(store, sim, sweeps.get(sim)) for sim in SIMS}
        if not any(four for four, _ in chosen.values()):
            if all(sweeps.get(sim) == "none" for sim in SIMS):
                raise ReportError("--sim1 none --sim2 none: nothing to report")
            names = ", ".join(store.sweeps()) or "none"
            raise ReportError(
                f"{store.path} holds no sweep of Simulation 1 or 2 (named sim1, sim2, "
                f"sim1-<N>runs, sim1-quick, ...; sweeps in it: {names}): run `bodyexp "
                f"reproduce sim1 --db {store.path}` (or sim2, or --quick), or name the "
                "sweeps to use with --sim1 NAME and --sim2 NAME"
            )
        missing = [
            f"- {SIMS[sim][0]}: not in this database "
            f"({md_code(f'bodyexp reproduce {sim} --db {db}')} adds it)"
            for sim in SIMS
            if chosen[sim][0] is None and sweeps.get(sim) != "none"
        ]
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        points_by = {}
        for sim, (label, world, _) in SIMS.items():
            spec, many = chosen[sim]
            if spec is None:
                continue
            p4 = sweep_points(store, spec)
            if not any(p.runs for p in p4):
                raise ReportError(f"sweep {spec.name!r} of {label} has no stored runs in {db}")
            points_by[sim] = {"4": p4}
            quick = (
                (
                    " (the quick variant: fewer widths and trials than the paper's; "
                    f"`bodyexp reproduce {sim}` runs the full one)"
                )
                if is_quick(spec)
                else ""
            )
            used.append(f"- {label}: {_sweep_line(store, spec, replayed)}{quick}")
            title = paper_title(label, world, spec.runs, bool(quick))
            ref, ref_text = reference_lines(store, sim, spec, {"4": p4})
            drawn |= _relative(plot_paper_figures(p4, subfolder(out, sim), title, ref), out)
            write_tables(p4, subfolder(out, sim))
            sec = [f"## {label}: {world}", "",
                   f"Sweep {_sweep_line(store, spec)}.", "",
                   f"![Fig. 7]({sim}/fig7.png)", "", f"*Paper:* {PAPER_FIGURES[7]}", "",
                   f"![Fig. 8]({sim}/fig8.png)", "", f"*Paper:* {PAPER_FIGURES[8]}", "",
                   f"Points ({spec.runs} runs; values in parentheses are not drawn): see "
                   f"[{sim}/points.md]({sim}/points.md).", ""]  # fmt: skip
            if many is not None:
                p16 = sweep_points(store, many)
                points_by[sim]["16"] = p16
                used.append(f"- {label}, more seeds: {_sweep_line(store, many)}")
                t16 = f"{label} ({world}), {many.runs} runs per point"
                sub = f"{sim}-{many.runs}"
                ref, ref_text = reference_lines(store, sim, spec, points_by[sim])
                drawn |= _relative(plot_paper_figures(p16, subfolder(out, sub), t16, ref), out)
                write_tables(p16, subfolder(out, sub))
                sec += [f"With {many.runs} runs per point (sweep {md_code(many.name)}; 95% "
                        "bootstrap intervals shaded, convergence rate below):", "",
                        f"![Fig. 7, {many.runs} runs]({sub}/fig7.png)", "",
                        f"![Fig. 8, {many.runs} runs]({sub}/fig8.png)", ""]  # fmt: skip
            if ref_text:
                sec += [ref_text, ""]
            if animations:
                gif = _animation(store, spec, p4, out)
                if gif is not None:
                    drawn |= _relative([gif], out)
                    sec += [f"![case A animation]({gif.name})", ""]
            sections.append("\n".join(sec))
        for n in ("4", "16"):
            s1 = points_by.get("sim1", {}).get(n)
            s2 = points_by.get("sim2", {}).get(n)
            if s1 or s2:
                claims_in[n] = check_claims(s1, s2)
        larger = {sim: m for sim, (_, m) in chosen.items() if m is not None}
        if larger:  # the paper's 4-run experiment, drawn from the larger sweeps
            runs = {sim: point_runs(store, m) for sim, m in larger.items()}
            replicated = {need: replication(runs.get("sim1"), runs.get("sim2"), need=need)
                          for need in (3, 4)}  # fmt: skip
            worded = {need: replication(runs.get("sim1"), runs.get("sim2"), need=need,
                                        statements=WORDED) for need in (3, 4)}  # fmt: skip
            replicated_from = ", ".join(f"{md_code(m.name)} ({m.runs} runs per point)"
                                        for m in larger.values())  # fmt: skip
    finally:
        store.close()
    md = ["# Reproduction report", "",
          "Generated by `bodyexp report` from the results database "
          f"{md_code(Path(db).name)}; regenerating this page took "
          f"{time.perf_counter() - t_start:.0f} s (the sweeps' own times are given below).", "",
          "Sweeps used:", "", *used, *missing, "",
          "Verdicts: **holds** (the claim is seen in at least 75% of the comparisons it "
          "makes), **partly** (40-75%, or in one simulation only), **does not hold**.",
          ""]  # fmt: skip
    quick = [s.name for s, _ in chosen.values() if s is not None and is_quick(s)]
    if "4" in claims_in:
        what = (f" (quick variant {', '.join(quick)}: fewer widths and trials than the paper's)"
                if quick else " (as in the paper)")  # fmt: skip
        md += [f"## The paper's claims, 4 runs per point{what}", "",
               *_claims_md(claims_in["4"]), ""]  # fmt: skip
    if "16" in claims_in:
        quick16 = [m.name for _, m in chosen.values() if m is not None and is_quick(m)]
        what = f", quick variant {', '.join(quick16)}" if quick16 else ""
        md += [f"## The same claims, 16 runs per point (95% intervals in the points tables{what})",
               "",
               *_claims_md(claims_in["16"]), ""]  # fmt: skip
    if replicated:
        md += _replication_md(replicated, replicated_from)
        md += _worded_md(worded)
    md += sections
    if notes:
        md += ["", notes]
    text = "\n".join(md) + "\n"
    md_path = write_text(out / "reproduction.md", text)
    page = render(text, out, drawn, "bodyexp reproduction report")
    html_path = write_text(out / "reproduction.html", page)
    return [md_path, html_path]

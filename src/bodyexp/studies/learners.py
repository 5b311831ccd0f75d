"""The learners study: every case with every learner in the same scenes, each learned
policy played greedily, against ORCA and the straight-line bound.

Does intention transmission help a learner that learns? Each learner of ``learners``
runs the cases of ``cases`` in every scene (a scenes study per learner:
:mod:`bodyexp.experiments.scenes`, its runs shared with any sweep of the same settings)
and its policy is evaluated greedily after learning (``run.evaluation_trials``). Every
case is compared with C in every scene and for every learner, C's own rate beside (where
a learner solves C in no run, a difference says only that the learner fails there). A
study file (TOML)::

    [study]
    kind = "learners"
    name = "learners"
    cases = ["A", "B", "C", "D"]
    learners = ["q-table", "dqn", "ppo"]
    runs = 5                   # seeds seed .. seed + runs - 1 per scene, case and learner
    seed = 0
    trials = 10000             # every learner's trial budget
    baseline = true            # ORCA in every scene (one trial per seed)
    solved = 0.9               # a run solves the scene: greedy success >= this

    [settings]                 # optional: for every run
    "run.evaluation_trials" = 100

    [[scenes]]
    label = "straightway 1500, 2 robots"
    world = "straightway"
    width = 1500

    [[hypotheses]]             # optional: what --confirm tests on fresh seeds
    scene = "straightway 1500, 2 robots"
    learner = "q-table"        # default: the first learner
    case = "A"
    against = "C"              # default C
    measure = "solved"         # runs that solve (greedy); "converged" (the paper's test)
    direction = "greater"      # or "less": the one-sided Fisher test's

It writes ``<name>.csv`` and ``<name>.md`` (a row per scene, learner and case: greedy
success with its 95% bootstrap interval over runs, greedy steps, the runs in which it
solves the scene, ORCA's steps and the bound), ``<name>-vs-c.md`` (each case against C:
the difference of the rates of runs that solve, with Newcombe's 95% interval, and the
two-sided Fisher test) and ``<name>-curves-frames`` and ``<name>-curves-time`` (PNG, SVG):
the share of goal trials over the frames (robot-steps) and over the wall time of
learning, per learner, in every scene (the wall time of a trial read in proportion to
its run's frames).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..experiments.analysis.significance import fisher_exact
from ..experiments.analysis.stats import Comparison, newcombe
from ..experiments.scenes import ScenesStudy, parse_scenes, summarise
from ..experiments.spec import check_keys
from ..model.config import SettingsError
from ..model.files import safe_name, write_csv, write_text
from ..model.learners import NAMES as LEARNERS
from ..model.registered import BASELINES
from ..model.schemes.registry import NAMES as CASES
from .base import DONE, Outcome, Study, example_of

#: The baseline every scene is played by when study.baseline is true (its steps are
#: the orca_steps column).
BASELINE = next(iter(BASELINES))

STUDY_KEYS = ("kind", "name", "cases", "learners", "runs", "seed", "trials", "baseline",
              "solved")  # fmt: skip
HYPOTHESIS_KEYS = ("name", "scene", "learner", "case", "against", "measure", "direction")
#: What a hypothesis compares, per run: it solves the scene (its greedy success reaches
#: ``study.solved``), or it converged (the paper's test, while learning).
MEASURES = ("solved", "converged")
DIRECTIONS = ("greater", "less")
#: Trials per window of a learning curve.
WINDOW = 200


@dataclass(frozen=True)
class LearnersStudy:
    name: str
    cases: list[str]
    learners: list[str]
    #: One scenes study per learner (ORCA, the baseline, with the first).
    parts: dict[str, ScenesStudy]
    solved: float

    @property
    def specs(self) -> list:
        return [spec for part in self.parts.values() for spec in part.specs]


def parse_learners(data: dict[str, Any], source: str = "learners file") -> LearnersStudy:
    check_keys(data, ("study", "scenes", "settings", "hypotheses", "confirmation"), "", source)
    if isinstance(data.get("study"), dict) and "solved_runs" in data["study"]:
        raise SettingsError(f"{source}: study.solved_runs is not taken any more: every case is "
                            "compared with C, C's own rate beside (remove it)")  # fmt: skip
    st = check_keys(data.get("study", {}), STUDY_KEYS, "study.", source)
    name = str(st.get("name", "learners"))
    learners = st.get("learners", list(LEARNERS))
    if not isinstance(learners, list) or not learners or any(x not in LEARNERS
                                                             for x in learners):  # fmt: skip
        raise SettingsError(f"{source}: study.learners = {learners!r} is not allowed: a list "
                            f"of {', '.join(LEARNERS)}")  # fmt: skip
    cases = st.get("cases", list(CASES))
    if not isinstance(cases, list) or any(c in BASELINES for c in cases):
        raise SettingsError(f"{source}: study.cases = {cases!r} is not allowed: a list of the "
                            f"learning cases ({BASELINE} is study.baseline)")  # fmt: skip
    baseline = st.get("baseline", True)
    if not isinstance(baseline, bool):
        raise SettingsError(f"{source}: study.baseline = {baseline!r} is not allowed: true or "
                            "false")  # fmt: skip
    solved = st.get("solved", 0.9)
    if isinstance(solved, bool) or not isinstance(solved, (int, float)) or not 0 < solved <= 1:
        raise SettingsError(f"{source}: study.solved = {solved!r} is not allowed: a number in "
                            "(0, 1]")  # fmt: skip
    settings = data.get("settings", {})
    if not isinstance(settings, dict):
        raise SettingsError(f"{source}: [settings] must be a table of settings")
    parts = {}
    for k, learner in enumerate(learners):
        with_orca = baseline and k == 0
        part = {"study": {"name": f"{name}/{learner}", "cases": [*cases] + ([BASELINE] if
                                                                            with_orca else []),
                          **{key: st[key] for key in ("runs", "seed", "trials") if key in st}},
                "settings": {**settings, "learning.learner": learner},
                "scenes": data.get("scenes", [])}  # fmt: skip
        parts[learner] = parse_scenes(part, source)
    return LearnersStudy(name, list(cases), list(learners), parts, float(solved))


def rows_of(store, study: LearnersStudy) -> list[dict[str, Any]]:
    """A row per (scene, learner, case) (ORCA's under the first learner's name as
    "ORCA"), with the scenes study's columns, the runs whose greedy success reaches
    ``solved`` and the scene's ORCA steps."""
    rows = []
    for learner, part in study.parts.items():
        for r in summarise(store, part):
            r = {"learner": r["case"] if r["case"] in BASELINES else learner, **r}
            rows.append(r)
    orca = {r["scene"]: r["steps"] for r in rows if r["case"] == BASELINE}
    for r, part in _with_parts(rows, study):
        r["solved_runs"] = _solved_runs(store, part, r, study.solved)
        r["orca_steps"] = orca.get(r["scene"])
        r["explores"] = explores(_settings(part, r["scene"], r["case"]))
    return rows


def _settings(part: ScenesStudy, scene: str, case: str):
    sc = next(s for s in part.scenes if s.label == scene)
    return next(s for s in sc.spec.points() if s.case.name == case)


def explores(settings) -> str:
    """How the learner of a run explores while it learns, in a few words: the setting of
    its exploration and its value ("learning.temperature = 0.2")."""
    from ..model.registered import DECLARED, playing

    d = DECLARED[playing(settings.case.name, settings.learning.learner)]
    if not d.explores:
        return "–"
    section, _, name = d.explores.partition(".")
    return f"{d.explores} = {getattr(getattr(settings, section), name):g}"


def _with_parts(rows, study):
    for r in rows:
        yield r, study.parts[study.learners[0] if r["learner"] in BASELINES else r["learner"]]


def _runs(store, part: ScenesStudy, scene: str, case: str) -> list:
    sc = next(s for s in part.scenes if s.label == scene)
    for settings in sc.spec.points():
        if settings.case.name == case:
            return store.runs({(settings.hash, sc.spec.seed + k) for k in range(sc.spec.runs)},
                              against_records=True)  # fmt: skip
    return []


def _solved_runs(store, part, row, solved: float) -> int | None:
    if row["case"] in BASELINES:
        return row["converged"]  # ORCA: the runs that reached every goal
    runs = [r for r in _runs(store, part, row["scene"], row["case"]) if r["eval_trials"]]
    if not runs:
        return None
    return sum(r["eval_goals"] / r["eval_trials"] >= solved for r in runs)


def comparisons(rows, study: LearnersStudy) -> list[dict[str, Any]]:
    """Each case against C, for every scene and learner (C's own rate beside): greedy
    success, the runs that solve, the difference of the two rates with Newcombe's 95%
    interval and the two-sided p-value of Fisher's exact test, and greedy steps."""
    out = []
    key = {(r["scene"], r["learner"], r["case"]): r for r in rows}
    for (scene, learner, case), r in key.items():
        c = key.get((scene, learner, "C"))
        if case == "C" or case in BASELINES or c is None:
            continue
        p = diff = None
        if r["solved_runs"] is not None and r["greedy_runs"] and c["greedy_runs"]:
            k1, n1, k2, n2 = r["solved_runs"], r["greedy_runs"], c["solved_runs"], c["greedy_runs"]
            p = fisher_exact(k1, n1, k2, n2)
            diff = newcombe(k1, n1, k2, n2)
        out.append({"scene": scene, "learner": learner, "case": case,
                    "explores": r.get("explores"),
                    "greedy": r["greedy"], "greedy_c": c["greedy"],
                    "solved_runs": r["solved_runs"], "solved_runs_c": c["solved_runs"],
                    "runs": r["greedy_runs"], "runs_c": c["greedy_runs"],
                    "difference": None if diff is None else diff[0],
                    "difference_low": None if diff is None else diff[1],
                    "difference_high": None if diff is None else diff[2],
                    "fisher_p": p, "steps": r["greedy_steps"],
                    "steps_c": c["greedy_steps"]})  # fmt: skip
    return out


def _windows(goal: np.ndarray, frames: np.ndarray, seconds: float):
    """One run's share of goal trials in windows of :data:`WINDOW` trials (the last one
    partial where the run ended inside it), and the frames and seconds it had spent at
    each window's end."""
    k = -(-len(goal) // WINDOW)
    ends = np.minimum(np.arange(1, k + 1) * WINDOW, len(goal)) - 1
    share = np.add.reduceat(goal.astype(float), np.arange(0, len(goal), WINDOW))
    share /= np.diff(np.append(np.arange(0, len(goal), WINDOW), len(goal)))
    cum = np.cumsum(frames)
    spent = cum[ends] / cum[-1] * seconds if cum[-1] > 0 else np.zeros(k)
    return share, cum[ends], spent


def _carried(values: list[np.ndarray]) -> np.ndarray:
    """Runs' window values as one array, each run's last value carried on to the
    longest run's end."""
    k = max(len(v) for v in values)
    return np.array([np.append(v, np.full(k - len(v), v[-1])) for v in values])


def curves(store, study: LearnersStudy) -> dict[tuple[str, str, str], dict[str, np.ndarray]]:
    """Per (scene, learner, case): the share of goal trials in windows of :data:`WINDOW`
    trials, averaged over runs, against the mean frames (robot-steps) and the mean wall
    seconds of learning each run had spent at each window's end. A run that stopped
    before the longest (the paper's convergence test, ``run.stop_at_convergence``) counts
    with its last window's share from then on and spends no more frames or seconds, so
    that a curve is not cut at the first run to stop nor lifted by the runs that go on."""
    from ..model.words import GOAL

    out = {}
    for learner, part in study.parts.items():
        for sc in part.scenes:
            for settings in sc.spec.points():
                if settings.case.name in BASELINES:
                    continue
                runs = _runs(store, part, sc.label, settings.case.name)
                shares, frames, seconds = [], [], []
                for r in runs:
                    rec = store.records(r["id"])
                    if len(rec["outcome"]) == 0:
                        continue
                    steps = rec["steps"].astype(float) * settings.build_world().robots
                    share, f, t = _windows(rec["outcome"] == GOAL, steps, float(r["seconds"]))
                    shares.append(share)
                    frames.append(f)
                    seconds.append(t)
                if not shares:
                    continue
                out[(sc.label, learner, settings.case.name)] = {
                    "share": _carried(shares).mean(0),
                    "frames": _carried(frames).mean(0),
                    "seconds": _carried(seconds).mean(0),
                }
    return out


def _fmt(v, fmt: str) -> str:
    return "–" if v is None or (isinstance(v, float) and math.isnan(v)) else format(v, fmt)


def write_tables(rows, comps, study: LearnersStudy, out: Path) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    name = safe_name(study.name)
    cols = list(rows[0])
    files = [write_csv(out / f"{name}.csv", cols, ([r[c] for c in cols] for r in rows))]
    md = [f"# {study.name}: every scene, learner and case", "",
          f"{study.name}: greedy success (share of evaluation trials in which every robot "
          f"reached its goal; mean over runs [95% bootstrap]), the runs that solve the scene "
          f"(greedy success >= {study.solved:g}), greedy steps, ORCA's steps and the "
          "straight-line bound.", "",
          "| scene | robots | learner (explores at) | case | runs | greedy success [95%] | "
          "runs solving | greedy steps | converged (paper's test) | ORCA steps | bound |",
          "|---|---:|---|---|---:|---|---:|---:|---:|---:|---:|"]  # fmt: skip
    for r in rows:
        if r["case"] in BASELINES:
            greedy, solving = "–", f"{r['converged']} (every goal)"
            steps = _fmt(r["steps"], ".1f")
        else:
            greedy = _fmt(r["greedy"], ".2f")
            if r["greedy_low"] is not None:
                greedy += f" [{r['greedy_low']:.2f}, {r['greedy_high']:.2f}]"
            solving, steps = _fmt(r["solved_runs"], "d"), _fmt(r["greedy_steps"], ".1f")
        who = r["learner"] if r["case"] in BASELINES else f"{r['learner']} ({r['explores']})"
        md.append(f"| {r['scene']} | {r['robots']} | {who} | {r['case']} | "
                  f"{r['runs']} | {greedy} | {solving} | {steps} | {r['converged']} | "
                  f"{_fmt(r['orca_steps'], '.1f')} | {r['bound']} |")  # fmt: skip
    files.append(write_text(out / f"{name}.md", "\n".join(md) + "\n"))
    vs = [f"# {study.name}: each case against C", "",
          f"Each case against C in every scene, for every learner (C's own numbers in "
          f"parentheses): greedy success, the runs that solve the scene (greedy success >= "
          f"{study.solved:g}), the difference of the two rates of solving runs with "
          "Newcombe's 95% interval, the two-sided p-value of Fisher's exact test (not "
          "corrected for the table's many comparisons: these are the exploration's numbers; "
          "a conclusion is confirmed with `bodyexp study FILE --confirm`), greedy steps.",
          "", "| scene | learner (explores at) | case | greedy success (C) | runs solving (C) | "
          "difference [95%] | p (Fisher, vs C) | greedy steps (C) |",
          "|---|---|---|---|---|---|---:|---|"]  # fmt: skip
    for c in comps:
        diff = ("–" if c["difference"] is None else f"{c['difference']:+.2f} "
                f"[{c['difference_low']:+.2f}, {c['difference_high']:+.2f}]")  # fmt: skip
        vs.append(f"| {c['scene']} | {c['learner']} ({c['explores'] or '–'}) | {c['case']} | "
                  f"{_fmt(c['greedy'], '.2f')} ({_fmt(c['greedy_c'], '.2f')}) | "
                  f"{_fmt(c['solved_runs'], 'd')} of {c['runs']} ({c['solved_runs_c']}) | "
                  f"{diff} | {_fmt(c['fisher_p'], '.3g')} | "
                  f"{_fmt(c['steps'], '.1f')} ({_fmt(c['steps_c'], '.1f')}) |")  # fmt: skip
    if not comps:
        vs.append("| (no case C in the study) | | | | | | | |")
    files.append(write_text(out / f"{name}-vs-c.md", "\n".join(vs) + "\n"))
    return files


def plot_curves(lines, study: LearnersStudy, out: Path) -> list[Path]:
    """The learning curves (:func:`bodyexp.views.figures.plot_learning_curves`)."""
    from ..views.figures import plot_learning_curves

    return plot_learning_curves(lines, study.name, study.learners, study.cases, WINDOW, out)


@dataclass(frozen=True)
class Hypothesis:
    """One comparison a learners study states before it is tested."""

    name: str
    scene: str
    learner: str
    case: str
    against: str
    measure: str
    direction: str

    @property
    def claim(self) -> str:
        sign = ">" if self.direction == "greater" else "<"
        return f"{self.case} {sign} {self.against}: {self.scene} ({self.learner})"


def parse_hypotheses(data: dict[str, Any], source: str) -> list[Hypothesis]:
    """The file's ``[[hypotheses]]``, each checked against the study's scenes, learners
    and cases."""
    study = parse_learners(data, source)
    given = data.get("hypotheses", [])
    if not isinstance(given, list) or not all(isinstance(h, dict) for h in given):
        raise SettingsError(f"{source}: hypotheses must be [[hypotheses]] tables")
    scenes = [sc.label for sc in next(iter(study.parts.values())).scenes]
    out, names = [], set()
    for k, h in enumerate(given):
        where = f"hypotheses[{k}]."
        check_keys(h, HYPOTHESIS_KEYS, where, source)
        scene = h.get("scene")
        if scene not in scenes:
            raise SettingsError(f"{source}: {where}scene = {scene!r} is not allowed: one of the "
                                f"study's scenes ({'; '.join(scenes)})")  # fmt: skip
        learner = h.get("learner", study.learners[0])
        if learner not in study.learners:
            raise SettingsError(f"{source}: {where}learner = {learner!r} is not allowed: one of "
                                f"{', '.join(study.learners)}")  # fmt: skip
        case, against = h.get("case"), h.get("against", "C")
        for key, value in (("case", case), ("against", against)):
            if value not in study.cases:
                raise SettingsError(f"{source}: {where}{key} = {value!r} is not allowed: one of "
                                    f"the study's cases ({', '.join(study.cases)})")  # fmt: skip
        if case == against:
            raise SettingsError(f"{source}: {where}: a case is compared with another case")
        measure, direction = h.get("measure", "solved"), h.get("direction", "greater")
        if measure not in MEASURES:
            raise SettingsError(f"{source}: {where}measure = {measure!r} is not allowed: one of "
                                f"{', '.join(MEASURES)}")  # fmt: skip
        if direction not in DIRECTIONS:
            raise SettingsError(f"{source}: {where}direction = {direction!r} is not allowed: one "
                                f"of {', '.join(DIRECTIONS)}")  # fmt: skip
        hyp = Hypothesis("", scene, learner, case, against, measure, direction)
        name = h.get("name", hyp.claim)
        if not isinstance(name, str) or not name.strip() or name in names:
            raise SettingsError(f"{source}: {where}name = {name!r} is not allowed: a text, one "
                                "per hypothesis")  # fmt: skip
        names.add(name)
        out.append(Hypothesis(name, scene, learner, case, against, measure, direction))
    return out


def _successes(store, study: LearnersStudy, h: Hypothesis, case: str, complete: bool):
    """Per run of ``case`` (in seed order): whether it succeeds by the hypothesis's
    measure."""
    from .confirm import MissingRuns

    part = study.parts[h.learner]
    runs = sorted(_runs(store, part, h.scene, case), key=lambda r: r["seed"])
    want = next(s for s in part.scenes if s.label == h.scene).spec.runs
    if complete and len(runs) < want:
        raise MissingRuns(f"{h.scene}, case {case}: {len(runs)} of {want} runs stored")
    if h.measure == "converged":
        return np.array([bool(r["converged"]) for r in runs])
    if any(not r["eval_trials"] for r in runs):
        raise SettingsError(f"{h.name}: measure 'solved' needs every run evaluated "
                            "(run.evaluation_trials > 0)")  # fmt: skip
    return np.array([r["eval_goals"] / r["eval_trials"] >= study.solved for r in runs])


def judge(data, source, store, hypotheses: list[Hypothesis], complete: bool = False) -> list:
    """Each hypothesis on the stored runs of ``data``'s seeds: the difference of the two
    rates (Newcombe's interval), the probability of improvement and the one-sided Fisher
    test (:class:`bodyexp.experiments.analysis.stats.Comparison`)."""
    from .confirm import Judged

    study = parse_learners(data, source)
    out = []
    for k, h in enumerate(hypotheses):
        x = _successes(store, study, h, h.case, complete)
        y = _successes(store, study, h, h.against, complete)
        if len(x) == 0 or len(y) == 0:
            raise SettingsError(
                f"{h.name}: no stored runs of case {h.case if len(x) == 0 else h.against}"
            )
        c = Comparison.of(x, y, h.direction, seed=k)
        settings = _settings(study.parts[h.learner], h.scene, h.case)
        out.append(Judged(h.name, h.claim, f"runs {h.measure}", c.difference, c.low, c.high,
                          c.p, c.improvement, c.improvement_low, c.improvement_high,
                          {"case": h.case, "against": h.against, "scene": h.scene,
                           "learner": h.learner, "explores": explores(settings),
                           "direction": h.direction,
                           "k": c.k1, "n": c.n1, "k_against": c.k2, "n_against": c.n2,
                           "rate": c.k1 / c.n1, "rate_against": c.k2 / c.n2}))  # fmt: skip
    return out


def run(data, source, out, runner, options) -> Outcome:
    from ..model.learners import learner

    study = parse_learners(data, source)
    for name in study.learners:  # each learner's extra is there (else named, before work)
        learner(name)
    code = runner.sweep(study.specs, study.name)
    if code != DONE:
        return Outcome(code)
    with runner.store() as store:
        rows = rows_of(store, study)
        lines = curves(store, study)
    comps = comparisons(rows, study)
    tables = write_tables(rows, comps, study, out)
    return Outcome(DONE, [*tables, *plot_curves(lines, study, out)], tables[1])


STUDY = Study(
    kind="learners",
    title="every case with every learner in the same scenes, played greedily, against ORCA",
    run=run,
    format=example_of(__doc__),
    hypotheses=parse_hypotheses,
    judge=judge,
)

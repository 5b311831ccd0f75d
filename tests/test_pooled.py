"""The paper's statements on every held-out run: pooled probabilities, bootstrap intervals,
the spread between seed sets, the verdict rule, and the verdict study end to end."""

import json
import math

import numpy as np
import pytest

from bodyexp import SettingsError
from bodyexp.experiments.analysis.pooled import (
    NOT_REPLICATED,
    REPLICATES,
    UNDECIDED,
    pooled,
    verdict_word,
)
from bodyexp.experiments.analysis.replication import PointRuns, point_probability
from bodyexp.experiments.analysis.statements import WORDED


def pr(case, width, converged, runs=64, order=None):
    conv = np.zeros(runs, bool)
    conv[(order if order is not None else np.arange(runs))[:converged]] = True
    return PointRuns(case, float(width), conv, np.where(conv, 500.0, np.nan),
                     np.where(conv, 60.0, np.nan))  # fmt: skip


def test_the_verdict_rule_is_read_from_the_interval():
    assert verdict_word(0.5, 0.9) == REPLICATES
    assert verdict_word(0.1, 0.49) == NOT_REPLICATED
    assert verdict_word(0.3, 0.7) == UNDECIDED


def test_a_statement_of_one_point_pools_to_its_hypergeometric_value_with_an_interval():
    sim1 = [pr("A", 800, 64), pr("B", 800, 0), pr("C", 800, 40)]
    got = pooled(sim1, None, WORDED, sets=4, resamples=60, experiments=3000)
    c = got["c-fails-800"]
    want = 1 - point_probability(64, 40, 3)
    assert abs(c.p - want) <= 4 * math.sqrt(want * (1 - want) / 3000)
    assert c.lo <= c.p <= c.hi and c.hi - c.lo > 0.05  # the runs' sampling is in it
    assert got["b-fails-narrow"].p == 1.0 and got["b-fails-narrow"].verdict == REPLICATES
    assert got["drawn-sim2"] is None  # the crossroad is not given
    assert got["score"].verdict == ""  # a mean is not judged


def test_more_runs_narrow_the_interval():
    small = pooled([pr("C", 800, 10, runs=16)], None, WORDED, resamples=60, experiments=1000)
    large = pooled([pr("C", 800, 40, runs=64)], None, WORDED, resamples=60, experiments=1000)
    width = lambda v: v.hi - v.lo  # noqa: E731
    assert width(large["c-fails-800"]) < width(small["c-fails-800"])


def test_the_seed_sets_spread_shows_a_point_that_changes_between_sets():
    # C at 800 converges in every run of the first half of the seeds and in none after
    sim1 = [pr("A", 800, 64), pr("B", 800, 0), pr("C", 800, 32)]
    got = pooled(sim1, None, WORDED, sets=2, resamples=20, experiments=500)
    c = got["c-fails-800"]
    assert (c.set_min, c.set_max) == (0.0, 1.0)
    # the same runs in another seed order: both sets alike
    mixed = [pr("A", 800, 64), pr("B", 800, 0),
             pr("C", 800, 32, order=np.r_[np.arange(0, 64, 2), np.arange(1, 64, 2)])]  # fmt: skip
    m = pooled(mixed, None, WORDED, sets=2, resamples=20, experiments=500)["c-fails-800"]
    assert m.set_max - m.set_min < 0.2


VERDICT = """
[study]
kind = "verdict"
name = "v"
simulations = ["sim1"]
seed = 16
runs = 4
sets = 1
paper_quick = true
experiments = 200
resamples = 10

[settings]
"run.trials" = 200

[[readings]]
label = "short"

[[readings]]
label = "short, both"
cases = ["A"]
settings = {{ "adjustment.rule" = "both" }}
{extra}
"""


def test_a_reading_may_change_each_case_apart():
    import tomllib

    from bodyexp.studies.verdict import parse_verdict

    extra = ('[[readings]]\nlabel = "a and b"\ncases = ["A"]\n'
             'settings = { "learning.selection" = "move-or-speak" }\n'
             'by_case = { B = { "case.request_lifetime" = 2 } }\n')  # fmt: skip
    study = parse_verdict(tomllib.loads(VERDICT.format(extra=extra)))
    short, _, ab = (study.spec(r, "sim1") for r in study.readings)
    got = {}
    for s, _ in ab.tasks():
        got.setdefault(s.case.name, set()).add((s.learning.selection, s.case.request_lifetime))
    assert got == {"A": {("move-or-speak", 0)}, "B": {("flat", 2)}, "C": {("flat", 0)}}
    c = {(s.hash, seed) for s, seed in short.tasks() if s.case.name == "C"}
    assert c == {(s.hash, seed) for s, seed in ab.tasks() if s.case.name == "C"}


def test_a_reading_limited_to_a_case_shares_the_other_cases_runs():
    import tomllib

    from bodyexp.studies.verdict import parse_verdict

    study = parse_verdict(tomllib.loads(VERDICT.format(extra="")))
    short, both = (study.spec(r, "sim1") for r in study.readings)

    def keys(spec, case):
        return {(s.hash, seed) for s, seed in spec.tasks() if s.case.name == case}

    for case in ("B", "C"):
        assert keys(short, case) == keys(both, case)  # not run again
    assert not keys(short, "A") & keys(both, "A")
    assert {s.adjustment.rule for s, _ in both.tasks() if s.case.name == "A"} == {"both"}
    assert len(short.tasks()) == 8 * 3 * 4  # the quick widths, the paper's cases, 4 seeds
    assert {seed for _, seed in short.tasks()} == {16, 17, 18, 19}


@pytest.mark.slow
def test_the_verdict_study_end_to_end(tmp_path):
    from bodyexp.interfaces.cli import main

    f = tmp_path / "v.toml"
    f.write_text(VERDICT.format(extra=""))
    db, out = tmp_path / "v.db", tmp_path / "out"
    assert main(["study", str(f), "--db", str(db), "--out", str(out), "--no-progress"]) == 0
    rows = json.loads((out / "v.json").read_text())
    labels = {r["reading"] for r in rows}
    assert labels == {"short", "short, both"}
    assert {r["set"] for r in rows} == {"worded", "strict"}
    for r in rows:
        assert r["lo"] <= r["probability"] <= r["hi"] and r["runs"] == 4
    md = (out / "v.md").read_text()
    assert "## The statements as the paper words them" in md and "| c-fails-800 |" in md
    assert (out / "v.csv").read_text().splitlines()[0].startswith("reading,need,set,statement")


def test_a_bad_verdict_file_is_refused_naming_the_setting(tmp_path):
    from bodyexp.studies.verdict import parse_verdict

    good = {"study": {"kind": "verdict", "runs": 8, "sets": 2}, "readings": [{"label": "d"}]}
    parse_verdict(good)
    for change, named in [
        ({"study": {"kind": "verdict", "simulations": ["sim3"]}}, "study.simulations"),
        ({"study": {"kind": "verdict", "runs": 8, "sets": 3}}, "study.sets"),
        ({"study": {"kind": "verdict", "colour": 1}}, "unknown key study.colour"),
        ({"readings": [{"label": "x", "cases": ["Z"]}]}, "readings[0].cases"),
        (
            {"readings": [{"label": "x", "settings": {"adjustment.rule": "maybe"}}]},
            "adjustment.rule",
        ),
        ({"readings": [{"label": "x"}, {"label": "x"}]}, "readings[1].label"),
        ({"readings": [{"label": "x", "by_case": {"Z": {}}}]}, "readings[0].by_case"),
        (
            {"readings": [{"label": "x", "by_case": {"B": {"case.request_lifetime": -1}}}]},
            "readings[0].by_case.B",
        ),
    ]:
        bad = {**good, **change}
        with pytest.raises(SettingsError, match=named.replace("[", r"\[").replace(".", r"\.")):
            parse_verdict(bad)


def test_the_verdict_page_is_the_stored_studys_table():
    from pathlib import Path

    from bodyexp.studies.verdict import summary_table

    root = Path(__file__).resolve().parents[1]
    for name in ("verdict", "verdict-confirm"):
        rows = json.loads((root / "docs" / "verdict" / f"{name}.json").read_text())
        page = (root / "docs" / "verdict" / f"{name}.md").read_text().splitlines()
        for need in (3, 4):
            table = summary_table(rows, "worded", need)
            at = page.index(
                table[0],
                page.index(
                    next(
                        line
                        for line in page
                        if line.startswith("## The statements as the paper words them")
                        and f"at {need} of 4" in line
                    )
                ),
            )
            assert page[at : at + len(table)] == table, (name, need)


def test_every_pooled_number_the_docs_quote_is_a_stored_one():
    """Each "p [lo, hi]" of the README and the pages that quote the verdict studies is the
    probability and interval of some statement of some reading in docs/verdict/ or
    docs/verdict-sims/."""
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    files = [
        ("verdict", "verdict"),
        ("verdict", "verdict-confirm"),
        ("verdict-sims", "verdict-sims"),
    ]
    rows = [r for folder, name in files
            for r in json.loads((root / "docs" / folder / f"{name}.json").read_text())]  # fmt: skip
    stored = {(f"{r['probability']:.2f}", f"{r['lo']:.2f}", f"{r['hi']:.2f}") for r in rows}
    obeyed = {f"{round(100 * r['obeyed'])}%" for r in rows if r["obeyed"] is not None}
    pages = [("docs/readings.md", "### The verdict, pooled"),
             ("docs/readings.md", "(seeds 16-79, `bodyexp study verdict`, whose readings"),
             ("docs/reproduction.md", "pooled over 64"),
             ("docs/reproduction_discussion.md", "pooled over 64")]  # fmt: skip
    found = 0
    for page, marker in pages:
        text = (root / page).read_text()
        text = text.split(marker, 1)[1].split("\n\n", 1)[0]  # the paragraph quoting it
        for m in re.finditer(r"(\d\.\d\d)\s+\[(\d\.\d\d),\s+(\d\.\d\d)\]", text):
            assert m.groups() in stored, (page, m.group(0))
            found += 1
        for pct in re.findall(r"\d+%", text):
            assert pct in obeyed, (page, pct)
    assert found >= 4

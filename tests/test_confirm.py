"""The confirmation protocol: the seed ledger refuses overlaps and knows every shipped
study's seeds; ``bodyexp study FILE --confirm`` runs a study's stated hypotheses on its
ledger block, stores them apart from the exploration and judges each one with the
numbers the stored runs give; and a baseline that fails is a result, not a bad row."""

from __future__ import annotations

import csv
import json
import re
import sqlite3
import tomllib
from pathlib import Path

import numpy as np
import pytest

from bodyexp import SettingsError
from bodyexp.experiments.analysis.stats import fisher_greater, fisher_less, holm, newcombe
from bodyexp.interfaces.cli import main
from bodyexp.studies import ledger

ROOT = Path(__file__).resolve().parents[1]

TINY = """
[study]
kind = "learners"
name = "tiny"
cases = ["A", "C"]
learners = ["q-table"]
runs = 4
seed = 0
trials = 300
baseline = false
solved = 0.9

[settings]
"run.evaluation_trials" = 10

[[scenes]]
label = "straightway 1500"
world = "straightway"
width = 1500

[[hypotheses]]
scene = "straightway 1500"
case = "A"
measure = "converged"

[[hypotheses]]
name = "C solves less than A"
scene = "straightway 1500"
case = "C"
against = "A"
direction = "less"
"""

LEDGER = """
[[blocks]]
study = "tiny"
use = "exploration"
first = 0
runs = 4

[[blocks]]
study = "tiny"
use = "confirmation"
first = 500
runs = 6
"""


def _write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


# --- the ledger --------------------------------------------------------------------------
def test_the_shipped_ledger_has_no_overlap_and_a_block_for_every_study_it_confirms():
    led = ledger.load()
    conf = [b for b in led.blocks if b.use == "confirmation"]
    assert {b.study for b in conf} >= {"verdict", "learners-temperature"}
    for b in conf:
        assert [o for o in led.blocks if o is not b and o.overlaps(b)] == []
        assert led.confirmation(b.study) is b


def _used_seeds(path: Path) -> list[tuple[int, int]]:
    """The seeds a shipped study or sweep file uses: each table's seed .. seed + runs - 1
    (its quick variant's too), and the held-out sets."""
    data = tomllib.loads(path.read_text())
    out = []
    for table in (data.get("study") or data.get("sweep") or {}, data.get("quick", {})):
        base = {**(data.get("study") or data.get("sweep") or {}), **table}
        seed = base.get("seed", 16 if base.get("kind") == "verdict" else 0)
        out.append((seed, base.get("runs", 4)))
        for s in base.get("heldout_seeds", []):
            out.append((s, base.get("heldout_runs", 16)))
        if "heldout_seed" in base:
            out.append((base["heldout_seed"], base.get("heldout_runs", 16)))
    return out


def test_every_seed_a_shipped_file_uses_is_in_the_ledger_and_no_confirmation_block():
    led = ledger.load()
    for path in sorted((ROOT / "configs").glob("*.toml")):
        for first, runs in _used_seeds(path):
            used = led.used(first, runs)
            assert used, (path.name, first, runs)
            assert all(b.use == "exploration" for b in used), (path.name, first, runs, used)
            # every seed of the file inside the exploration blocks
            covered = set()
            for b in used:
                covered |= set(range(max(b.first, first), min(b.last, first + runs - 1) + 1))
            assert covered == set(range(first, first + runs)), (path.name, first, runs)


@pytest.mark.parametrize(("text", "words"), [
    (LEDGER + '[[blocks]]\nstudy = "other"\nuse = "exploration"\nfirst = 503\nruns = 2\n',
     "tiny's confirmation block, seeds 500-505 overlaps other's exploration block"),
    (LEDGER + '[[blocks]]\nstudy = "tiny"\nuse = "confirmation"\nfirst = 900\nruns = 2\n',
     "'tiny' has two confirmation blocks"),
    (LEDGER.replace('use = "exploration"', 'use = "explore"'), "blocks[0].use = 'explore'"),
    (LEDGER.replace("runs = 6", "runs = 0"), "blocks[1].runs = 0"),
    (LEDGER + "[other]\n", "unknown section [other]"),
])  # fmt: skip
def test_a_ledger_that_overlaps_or_is_malformed_is_refused_naming_it(tmp_path, text, words):
    with pytest.raises(SettingsError, match=re.escape(words)):
        ledger.load(_write(tmp_path, "ledger.toml", text))


def test_a_study_without_a_block_is_refused_naming_the_ledger(tmp_path):
    led = ledger.load(_write(tmp_path, "ledger.toml", LEDGER))
    with pytest.raises(SettingsError, match="no confirmation block for the study 'other'"):
        led.confirmation("other")


# --- the protocol ------------------------------------------------------------------------
@pytest.fixture(scope="module")
def confirmed(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("confirm")
    study = _write(tmp, "tiny.toml", TINY)
    led = _write(tmp, "ledger.toml", LEDGER)
    db, out = tmp / "t.db", tmp / "out"
    common = [str(study), "--db", str(db), "--out", str(out), "--no-progress", "--workers", "2"]
    assert main(["study", *common]) == 0  # the exploration: seeds 0-3
    assert main(["study", *common, "--confirm", "--ledger", str(led)]) == 0
    return db, out


def _successes(db, name, case, measure):
    """Per seed, from the database itself: did the run of ``case`` in the sweep ``name``
    converge, or solve (greedy success >= 0.9)?"""
    with sqlite3.connect(db) as con:
        rows = con.execute(
            "SELECT r.seed, r.converged, e.goals, e.trials FROM runs r JOIN sweep_runs s ON "
            "s.settings_hash = r.settings_hash AND s.seed = r.seed LEFT JOIN evaluations e ON "
            "e.run_id = r.id WHERE s.sweep LIKE ? AND r.case_name = ? ORDER BY r.seed",
            (f"{name}/%", case)).fetchall()  # fmt: skip
    return rows, np.array([c if measure == "converged" else g / t >= 0.9
                           for _, c, g, t in rows], dtype=bool)  # fmt: skip


def test_a_confirmation_runs_on_its_block_stored_apart_from_the_exploration(confirmed):
    db, out = confirmed
    with sqlite3.connect(db) as con:
        sweeps = {n for (n,) in con.execute("SELECT name FROM sweeps")}
        assert any(n.startswith("tiny-confirm/") for n in sweeps)
        assert any(n.startswith("tiny/") for n in sweeps)
        seeds = {s for (s,) in con.execute("SELECT seed FROM runs")}
    assert seeds == set(range(4)) | set(range(500, 506))
    rows, _ = _successes(db, "tiny-confirm", "A", "converged")
    assert [r[0] for r in rows] == list(range(500, 506))
    assert (out / "tiny.md").exists() and (out / "tiny-confirm.md").exists()


def test_each_hypothesis_is_judged_with_the_numbers_its_stored_runs_give(confirmed):
    db, out = confirmed
    with open(out / "tiny-confirm-confirmation.csv", newline="") as f:
        got = list(csv.DictReader(f))
    assert [g["hypothesis"] for g in got] == ["A > C: straightway 1500 (q-table)",
                                             "C solves less than A"]  # fmt: skip
    ps = []
    for g, (case, against, measure, test) in zip(got, [
        ("A", "C", "converged", fisher_greater), ("C", "A", "solved", fisher_less)],
            strict=True):  # fmt: skip
        _, x = _successes(db, "tiny-confirm", case, measure)
        _, y = _successes(db, "tiny-confirm", against, measure)
        k1, n1, k2, n2 = int(x.sum()), len(x), int(y.sum()), len(y)
        assert (int(g["detail_k"]), int(g["detail_n"]), int(g["detail_k_against"]),
                int(g["detail_n_against"])) == (k1, n1, k2, n2)  # fmt: skip
        assert [float(g[k]) for k in ("effect", "low", "high")] == pytest.approx(
            newcombe(k1, n1, k2, n2))  # fmt: skip
        assert float(g["p"]) == pytest.approx(test(k1, n1, k2, n2))
        assert g["seeds"] == "500-505"
        ps.append(float(g["p"]))
    for g, want in zip(got, holm(ps), strict=True):
        assert float(g["p_holm"]) == pytest.approx(want)
        assert (g["confirmed"] == "True") == (want <= 0.05)
        assert g["explored_effect"] != ""  # the exploration's runs are stored: shown beside
    doc = json.loads((out / "tiny-confirm-confirmation.json").read_text())
    assert doc["seeds"] == [500, 505] and len(doc["hypotheses"]) == 2
    md = (out / "tiny-confirm-confirmation.md").read_text()
    assert "seeds 500-505" in md and "not confirmed" in md and "## Power" in md


def test_confirm_refuses_a_file_without_hypotheses_a_kind_without_and_the_quick_variant(
        tmp_path, capsys):  # fmt: skip
    led = _write(tmp_path, "ledger.toml", LEDGER)
    bare = _write(tmp_path, "bare.toml", TINY.split("[[hypotheses]]")[0])
    args = ["--db", str(tmp_path / "x.db"), "--out", str(tmp_path / "o"), "--ledger", str(led)]
    assert main(["study", str(bare), "--confirm", *args]) == 2
    assert "needs the hypotheses to confirm" in capsys.readouterr().err
    assert main(["study", "beyond", "--confirm", *args]) == 2
    assert "a scenes study states no hypotheses" in capsys.readouterr().err
    full = _write(tmp_path, "tiny.toml", TINY + "[quick]\nruns = 1\n")
    assert main(["study", str(full), "--confirm", "--quick", *args]) == 2
    assert "not with --quick" in capsys.readouterr().err
    assert main(["study", str(full), "--ledger", str(led), "--db", str(tmp_path / "y.db")]) == 2
    assert "--ledger goes with --confirm" in capsys.readouterr().err
    assert not (tmp_path / "x.db").exists() and not (tmp_path / "y.db").exists()


@pytest.mark.parametrize(("change", "words"), [
    (("scene = \"straightway 1500\"\ncase = \"A\"", "scene = \"nowhere\"\ncase = \"A\""),
     "hypotheses[0].scene = 'nowhere'"),
    (('measure = "converged"', 'measure = "fast"'), "hypotheses[0].measure = 'fast'"),
    (('direction = "less"', 'direction = "up"'), "hypotheses[1].direction = 'up'"),
    (('against = "A"', 'against = "C"'), "a case is compared with another case"),
    (('against = "A"', 'against = "B"'), "hypotheses[1].against = 'B'"),
])  # fmt: skip
def test_a_bad_hypothesis_is_refused_naming_it(tmp_path, change, words):
    from bodyexp.studies.learners import parse_hypotheses

    data = tomllib.loads(TINY.replace(*change))
    with pytest.raises(SettingsError, match=re.escape(words)):
        parse_hypotheses(data, "tiny.toml")


def test_study_help_documents_confirm(capsys):
    assert main(["study", "--help"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "--confirm" in out and "seed ledger" in out and "Holm" in out and "--ledger" in out


# --- a baseline that fails ---------------------------------------------------------------
def test_a_baseline_that_collides_is_a_result_not_a_bad_row(tmp_path, capsys):
    """ORCA collides in the six-robot straightway at 1200 mm with seed 16: a sweep that
    gives every case a trial budget stored that one trial under the budget, and every
    reading command then refused the database ("trials_run: 1 is not the run's budget")."""
    pytest.importorskip("pyrvo")
    sweep = _write(tmp_path, "s.toml", """
[sweep]
name = "six"
world = "straightway"
widths = [1200]
robots = [6]
cases = ["C", "ORCA"]
runs = 1
seed = 16
trials = 20
""")  # fmt: skip
    db = tmp_path / "x.db"
    assert main(["sweep", str(sweep), "--db", str(db), "--no-progress", "--workers", "1"]) == 0
    capsys.readouterr()
    assert main(["runs", str(db), "--json"]) == 0
    rows = {r["case"]: r for r in json.loads(capsys.readouterr().out)["runs"]}
    assert rows["ORCA"]["converged"] is False and rows["ORCA"]["trials_run"] == 1
    assert rows["C"]["trials_run"] == 20
    assert main(["export", str(db), "--format", "csv", "--out", str(tmp_path / "e")]) == 0
    with open(tmp_path / "e" / "trials.csv", newline="") as f:
        orca = [r for r in csv.DictReader(f) if r["run_id"] == str(rows["ORCA"]["id"])]
    assert [r["outcome"] for r in orca] == ["robot_collision"]


def test_the_power_note_counts_from_the_compared_case_rising_or_falling():
    from bodyexp.experiments.analysis.stats import detectable, runs_needed
    from bodyexp.studies.confirm import Judged, Protocol, power_note

    proto = Protocol()
    up = Judged(
        "A > C",
        "",
        "solved",
        0.1,
        0.0,
        0.2,
        0.01,
        detail={"direction": "greater", "rate": 0.9, "rate_against": 0.3},
    )
    down = Judged(
        "D < C",
        "",
        "solved",
        -0.5,
        -0.6,
        -0.4,
        0.01,
        detail={"direction": "less", "rate": 0.05, "rate_against": 0.76},
    )
    full = Judged(
        "B > C",
        "",
        "solved",
        0.05,
        0.0,
        0.1,
        0.2,
        detail={"direction": "greater", "rate": 0.95, "rate_against": 0.9},
    )
    lines = power_note([up, down, full], proto, 32)
    level = proto.alpha / 3
    d_up = detectable(32, 0.3, alpha=level)
    d_down = detectable(32, 1 - 0.76, alpha=level)
    assert f"from 0.30, 32 seeds a case detect a rise of {d_up:.2f}" in lines[0]
    assert f"needs {runs_needed(0.3, 0.3, alpha=level)} seeds" in lines[0]
    # a fall from C's 0.76: the failures rise from 0.24; the case's own 0.05 plays no part
    assert f"from 0.76, 32 seeds a case detect a fall of {d_down:.2f}" in lines[1]
    assert f"a fall of 0.3 needs {runs_needed(0.3, 0.24, alpha=level)} seeds" in lines[1]
    assert "a rise of 0.3 is more than the 0.10 it has room for" in lines[2]


def test_again_is_the_power_of_the_same_test_on_a_fresh_block_at_the_effect_found():
    from statistics import NormalDist

    from bodyexp.experiments.analysis.stats import power
    from bodyexp.studies.confirm import Judged, again, decide

    up = Judged(
        "A > C",
        "",
        "solved",
        0.2,
        0.1,
        0.3,
        0.001,
        detail={"direction": "greater", "rate": 0.6, "rate_against": 0.4, "n": 96, "n_against": 96},
    )
    down = Judged(
        "D < C",
        "",
        "solved",
        -0.3,
        -0.4,
        -0.2,
        0.001,
        detail={"direction": "less", "rate": 0.1, "rate_against": 0.4, "n": 64, "n_against": 64},
    )
    prob = Judged("c-fastest-wide", "", "replication probability", 0.7, 0.6, 0.8, 0.01,
                  detail={"se": 0.08, "threshold": 0.5, "expect": "replicates"},
                  difference=False)  # fmt: skip
    no = Judged("b-fails", "", "replication probability", 0.2, 0.1, 0.3, 0.01,
                detail={"se": 0.1, "threshold": 0.5, "expect": "does not replicate"},
                difference=False)  # fmt: skip
    decide([up, down, prob, no], 0.05)
    level = 0.05 / 4
    assert up.again == pytest.approx(power(96, 96, 0.6, 0.4, level))
    assert down.again == pytest.approx(power(64, 64, 0.9, 0.6, level))  # the failures rise
    z = NormalDist().inv_cdf(1 - level)
    assert prob.again == pytest.approx(NormalDist().cdf(0.2 / 0.08 - z))
    assert no.again == pytest.approx(NormalDist().cdf(0.3 / 0.1 - z))
    # by hand: power(96, 96, 0.6, 0.4) at 0.0125 lies between the normal approximations
    assert 0.4 < up.again < 0.75
    assert again(Judged("x", "", "m", 0.1, 0.0, 0.2, 0.5), level) is None

"""bodyexp study of kind channel: every scene at every loss and delay, a figure of success
against them, the diagnosis of the learned tables, and hypotheses on the expanded scenes
confirmed on a ledger block of their own."""

from __future__ import annotations

import csv
import sqlite3

import pytest

from bodyexp import SettingsError
from bodyexp.interfaces.cli import main
from bodyexp.studies import channel

TINY = """
[study]
kind = "channel"
name = "tiny-channel"
cases = ["A", "C", "F"]
learners = ["q-table"]
runs = 3
seed = 0
trials = 300
baseline = false
diagnose = 2
loss = [0.0, 1.0]
delay = [0, 3]

[settings]
"run.evaluation_trials" = 10

[[scenes]]
label = "straightway 1500"
world = "straightway"
width = 1500

[[hypotheses]]
scene = "straightway 1500, loss 0, delay 0"
case = "A"
"""

LEDGER = """
[[blocks]]
study = "tiny-channel"
use = "exploration"
first = 0
runs = 10

[[blocks]]
study = "tiny-channel"
use = "confirmation"
first = 500
runs = 3
"""


@pytest.fixture(scope="module")
def studied(tmp_path_factory):
    pytest.importorskip("matplotlib")
    tmp = tmp_path_factory.mktemp("channel")
    f = tmp / "tiny.toml"
    f.write_text(TINY)
    led = tmp / "ledger.toml"
    led.write_text(LEDGER)
    db, out = tmp / "c.db", tmp / "out"
    common = [str(f), "--db", str(db), "--out", str(out), "--no-progress", "--workers", "2"]
    assert main(["study", *common]) == 0
    assert main(["study", *common, "--confirm", "--ledger", str(led)]) == 0
    return db, out


def test_every_scene_is_run_at_every_loss_and_delay_and_c_once(studied):
    db, out = studied
    with sqlite3.connect(db) as con:
        runs = dict(con.execute("SELECT case_name, count(*) FROM runs WHERE seed < 3 "
                                "GROUP BY case_name"))  # fmt: skip
    assert runs["A"] == runs["F"] == 3 * 4  # four channels, three seeds
    assert runs["C"] == 3  # C reads no channel setting: the same run at every one
    names = {p.name for p in out.iterdir()}
    assert {"tiny-channel-success.png", "tiny-channel-diagnosis.md",
            "tiny-channel-confirm-confirmation.md"} <= names  # fmt: skip
    with (out / "tiny-channel.csv").open() as fh:
        scenes = {r["scene"] for r in csv.DictReader(fh)}
    assert scenes == {channel.label("straightway 1500", loss, delay)
                      for loss in (0.0, 1.0) for delay in (0, 3)}  # fmt: skip


def test_the_diagnosis_of_c_is_unchanged_by_the_ablations_and_loss_one_hears_nothing(studied):
    _, out = studied
    with (out / "tiny-channel-diagnosis.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    for r in rows:
        if r["case"] == "C":
            assert r["success"] == r["success_dropped"] == r["success_random"]
        if "loss 1" in r["scene"]:
            assert r["information"] == ""  # nothing heard: no information to measure
        assert int(r["seeds"]) == 2


def test_the_hypotheses_name_the_expanded_scenes(tmp_path):
    bad = TINY.replace('scene = "straightway 1500, loss 0, delay 0"',
                       'scene = "straightway 1500"')  # fmt: skip
    f = tmp_path / "bad.toml"
    f.write_text(bad)
    from bodyexp.studies.registry import load

    found, data, _ = load(f)
    with pytest.raises(SettingsError, match="straightway 1500"):
        found.hypotheses(data, str(f))


@pytest.mark.parametrize(("change", "words"), [
    ("loss = [0.0, 1.0]", "loss = 7"),
    ("delay = [0, 3]", "delay = [0, 0]"),
    ("diagnose = 2", "diagnose = -1"),
])  # fmt: skip
def test_a_bad_channel_table_is_refused_naming_it(tmp_path, change, words):
    f = tmp_path / "bad.toml"
    f.write_text(TINY.replace(change, words))
    from bodyexp.studies.registry import load

    _, data, _ = load(f)
    with pytest.raises(SettingsError, match=r"study\.(loss|delay|diagnose)"):
        channel.expand(data, str(f))

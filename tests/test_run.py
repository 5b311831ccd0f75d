import hashlib
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from bodyexp import run
from bodyexp.model.words import GOAL, OUTCOMES, TIMEOUT
from helpers import settings

# distance in mm: a run that converges within 300 trials (the defaults need thousands)
GOLDEN = settings(**{"run.trials": 300, "world.width": 1200, "learning.distance_unit": 1.0})
SEED = 2


def fingerprint(result) -> str:
    h = hashlib.sha256(result.q.tobytes())
    for name in sorted(result.records.columns):
        h.update(result.records[name].tobytes())
    return h.hexdigest()


def test_golden_short_run():
    r = run(GOLDEN, SEED)
    assert r.trials_to_convergence == 190
    assert r.steps_at_convergence == 70.01
    assert r.records["steps"][:10].tolist() == [17, 17, 16, 31, 17, 20, 17, 29, 16, 37]
    assert r.records.outcome_counts() == {
        "goal": 101, "robot_collision": 6, "wall_collision": 83, "timeout": 0}  # fmt: skip
    assert hashlib.sha256(r.q.tobytes()).hexdigest().startswith("62e467ef5c49f3a9")


def test_convergence_measures_follow_their_definition():
    r = run(GOLDEN, SEED)
    k = r.trials_to_convergence
    out = r.records["outcome"]
    assert (out[k - 100 : k] == GOAL).all()
    # no earlier streak of 100
    run_len = 0
    for o in out[: k - 1]:
        run_len = run_len + 1 if o == GOAL else 0
        assert run_len < 100
    assert r.steps_at_convergence == pytest.approx(r.records["steps"][k - 100 : k].mean())
    assert r.trials_run == k  # stops at convergence by default
    longer = run(GOLDEN.replace(**{"run.stop_at_convergence": False}), SEED)
    assert longer.trials_run == 300 and longer.trials_to_convergence == k


def test_same_seed_same_numbers_other_seed_other_numbers():
    assert fingerprint(run(GOLDEN, SEED)) == fingerprint(run(GOLDEN, SEED))
    assert fingerprint(run(GOLDEN, SEED + 1)) != fingerprint(run(GOLDEN, SEED))


SCRIPT = """
import hashlib, sys
sys.path.insert(0, {tests!r})
from test_run import GOLDEN, SEED, fingerprint
from bodyexp import run
print(fingerprint(run(GOLDEN.replace(**{{"run.trials": {trials}}}), SEED)))
"""


def _in_new_process(trials: int, disable_jit: bool) -> str:
    env = dict(os.environ)
    if disable_jit:
        env["NUMBA_DISABLE_JIT"] = "1"
    code = SCRIPT.format(tests=os.path.dirname(__file__), trials=trials)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True)  # fmt: skip
    return out.stdout.strip().splitlines()[-1]


@pytest.mark.slow
def test_bit_identical_in_a_new_process():
    assert _in_new_process(300, False) == fingerprint(run(GOLDEN, SEED))


LOADS = """
from bodyexp import Settings, run
from bodyexp.model.loop.kernel import _LOOPS
run(Settings().replace(**{"run.trials": 5}), 0)
stats = _LOOPS[2].stats
print(sum(stats.cache_hits.values()), sum(stats.cache_misses.values()))
"""


def test_a_new_process_loads_the_trial_loop_from_the_cache_without_compiling():
    """Once compiled, the loop is loaded by every later process (none compiles it again,
    none adds an entry to the cache)."""
    run(settings(**{"run.trials": 5}), 0)  # compiled (and cached) by now
    out = subprocess.run([sys.executable, "-c", LOADS], capture_output=True, text=True,
                         check=True)  # fmt: skip
    hits, misses = map(int, out.stdout.split())
    assert (hits, misses) == (1, 0)


def test_each_variant_of_the_trial_loop_has_machine_code_names_of_its_own():
    """numba names machine code by qualified name, argument types and a number counted
    per process: two variants of one function under one name, cached by two processes,
    could be linked into each other in a process that loads both."""
    from bodyexp.model.loop.kernel import _LOOPS

    names = [f.py_func.__qualname__ for loop in _LOOPS.values()
             for f in (loop, loop.py_func.__globals__["_play_trial"])]  # fmt: skip
    assert len(set(names)) == len(names) == 2 * len(_LOOPS)


ORDER = """
import sys
sys.path.insert(0, {tests!r})
from test_run import GOLDEN, SEED, fingerprint
from bodyexp import run
many = GOLDEN.replace(**{{"world.name": "circle-6", "world.width": 1500, "run.trials": 20}})
for which in {order!r}:
    print(which, fingerprint(run(GOLDEN.replace(**{{"run.trials": 50}}) if which == 2 else many,
                                 SEED)))
"""


def test_the_two_loops_give_the_same_numbers_whichever_a_process_ran_first():
    def in_new_process(order):
        code = ORDER.format(tests=os.path.dirname(__file__), order=order)
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             check=True)  # fmt: skip
        return dict(line.split() for line in out.stdout.splitlines())

    # both loops compiled (and cached) here first: the new processes load them, as the
    # processes that meet the name clash do, instead of compiling them again
    run(GOLDEN.replace(**{"run.trials": 5}), SEED)
    run(GOLDEN.replace(**{"world.name": "circle-6", "world.width": 1500, "run.trials": 5}), SEED)
    # each loop's numbers as the first a process ran, and as the second
    assert in_new_process([2, 0]) == in_new_process([0, 2])


def test_the_loop_for_any_number_of_robots_gives_the_two_robot_loops_numbers(monkeypatch):
    """The two-robot loop is the loop for any number with the number a constant: the
    same numbers, bit for bit."""
    import bodyexp.model.loop.kernel as kernel

    want = fingerprint(run(GOLDEN, SEED))
    monkeypatch.setitem(kernel._LOOPS, 2, kernel._LOOPS[0])
    assert fingerprint(run(GOLDEN, SEED)) == want


def test_bit_identical_as_plain_python():
    """NUMBA_DISABLE_JIT=1 runs the very same functions as Python: same bits."""
    short = GOLDEN.replace(**{"run.trials": 40})
    assert _in_new_process(40, True) == fingerprint(run(short, SEED))


@pytest.mark.parametrize(
    ("changes", "outcome"),
    [
        ({"run.max_steps": 5}, "timeout"),
        ({"world.start_offset": 1320, "robot.turn_step": 180}, "robot_collision"),
        ({"world.width": 300, "robot.initial_speed": 10}, None),
    ],
)
def test_termination_reasons(changes, outcome):
    r = run(settings(**{"run.trials": 50, **changes}), 1)
    counts = r.records.outcome_counts()
    if outcome == "timeout":
        assert counts["timeout"] == 50 and (r.records["steps"] == 5).all()
    elif outcome == "robot_collision":
        # 360 mm apart, only 180-degree turns: they meet within two steps or turn away
        assert counts["robot_collision"] > 0
    else:
        # a road exactly one robot wide: any turn hits a wall at once
        assert counts["wall_collision"] > 0


def test_goal_outcome_and_reached_flags():
    r = run(settings(**{"run.trials": 50, "sensing.goal_tolerance": 1950}), 1)
    goal = r.records["outcome"] == GOAL
    assert goal.any()
    assert (r.records["reached_0"][goal] == 1).all() and (r.records["reached_1"][goal] == 1).all()
    assert (r.records["outcome"] != TIMEOUT).all()


def test_records_have_every_column_and_counts_add_up():
    r = run(GOLDEN, SEED)
    n = r.trials_run
    for name in ("outcome", "steps", "decisions_0", "requests_sent_1", "requests_accepted_0",
                 "requests_refused_1", "reached_0", "return_0", "return_1"):  # fmt: skip
        assert len(r.records[name]) == n
    assert sum(r.records.outcome_counts().values()) == n
    assert set(r.records.outcome_counts()) == set(OUTCOMES)
    for i in (0, 1):
        assert (r.records[f"requests_sent_{i}"] <= r.records[f"decisions_{i}"]).all()
        seen = r.records[f"requests_accepted_{i}"] + r.records[f"requests_refused_{i}"]
        assert (seen <= r.records[f"decisions_{i}"]).all()
    s = r.summary()
    json.dumps(s)
    assert s["env_steps"] == int(r.records["steps"].sum())


def test_request_types_add_up_to_the_records():
    r = run(GOLDEN, SEED)
    rt = r.summary()["request_types"]
    assert list(rt) == ["keep", "slower", "faster", "left", "right"]
    sent = sum(v["sent"] for v in rt.values())
    accepted = sum(v["accepted"] for v in rt.values())
    seen = sum(v["seen"] for v in rt.values())
    rec = r.records
    assert sent == rec["requests_sent_0"].sum() + rec["requests_sent_1"].sum()
    assert accepted == rec["requests_accepted_0"].sum() + rec["requests_accepted_1"].sum()
    assert seen == accepted + rec["requests_refused_0"].sum() + rec["requests_refused_1"].sum()


def test_case_c_sends_no_requests_and_b_accepts_none():
    for case in "BC":
        r = run(settings(**{"run.trials": 50, "case.name": case}), 2)
        assert r.records["requests_sent_0"].sum() == 0
        assert r.records["requests_accepted_1"].sum() == 0
        assert r.q.shape == (2, 4320 if case == "B" else 720, 5)


def test_never_rule_refuses_every_differing_request():
    r = run(settings(**{"run.trials": 100, "adjustment.rule": "never"}), 3)
    a = run(settings(**{"run.trials": 100, "adjustment.rule": "always"}), 3)
    assert r.records["requests_refused_0"].sum() > 0
    assert a.records["requests_refused_0"].sum() == 0
    assert a.records["requests_accepted_0"].sum() > 0


def test_trajectory_of_a_trial_matches_its_record():
    r = run(GOLDEN, SEED, trajectory_of=3)
    tr = r.trajectory
    steps = int(r.records["steps"][2])
    assert len(tr["x_0"]) == steps + 1
    assert tr["x_0"][0] == 500 and tr["x_1"][0] == 2500
    assert tr["decided_0"].sum() == r.records["decisions_0"][2]
    assert tr["reward_1"].sum() == pytest.approx(r.records["return_1"][2])
    # recording changes nothing
    assert fingerprint(r) == fingerprint(run(GOLDEN, SEED))


def test_save_writes_readable_files(tmp_path):
    r = run(GOLDEN, SEED)
    r.save(tmp_path / "out")
    files = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert files == ["qtables.npz", "settings.json", "summary.json", "trials.csv"]
    q = np.load(tmp_path / "out" / "qtables.npz", allow_pickle=False)["q"]
    np.testing.assert_array_equal(q, r.q)
    lines = (tmp_path / "out" / "trials.csv").read_text().splitlines()
    assert len(lines) == r.trials_run + 1 and lines[0].startswith("trial,outcome,steps")
    saved = json.loads((tmp_path / "out" / "settings.json").read_text())
    assert saved["settings_hash"] == GOLDEN.hash and saved["seed"] == SEED


#: Fingerprints of short runs of the paper's worlds: every case, both maps, default
#: settings. A change of the kernel that keeps the model must keep these bits.
MATRIX = {
    ("straightway", 800.0, "A"): "9b443e9f77d44922",
    ("straightway", 800.0, "B"): "da158b1deebc7ede",
    ("straightway", 800.0, "C"): "08170e71a2a7f91a",
    ("crossroad", 1000.0, "A"): "eecb7a2cec7cacd6",
    ("crossroad", 1000.0, "B"): "c5c188fea17e8741",
    ("crossroad", 1000.0, "C"): "13b26d2934922549",
    ("straightway", 800.0, "D"): "629d119fd1a34c60",
    ("crossroad", 1000.0, "D"): "c723a2b85ed18cc8",
    ("straightway", 800.0, "E"): "cd4e256e0642dba0",
    ("crossroad", 1000.0, "E"): "1c0395a2dfdf2b03",
    ("straightway", 800.0, "F"): "ff2f7f277b6eceac",
    ("crossroad", 1000.0, "F"): "4e8b6c974c333bb5",
}


def test_the_golden_matrix_holds_every_registered_scheme_in_both_maps():
    from bodyexp.model.schemes.registry import NAMES

    for world in ("straightway", "crossroad"):
        assert {c for w, _, c in MATRIX if w == world} == set(NAMES), world


@pytest.mark.parametrize(("world", "width", "case"), list(MATRIX))
def test_golden_matrix(world, width, case):
    s = settings(**{"world.name": world, "world.width": width, "case.name": case,
                    "run.trials": 400, "run.stop_at_convergence": False})  # fmt: skip
    assert fingerprint(run(s, 3))[:16] == MATRIX[(world, width, case)]


def test_a_run_stops_when_it_converges_on_the_last_trial_of_a_chunk(monkeypatch):
    from bodyexp.model.learners import tabular

    first = run(GOLDEN, SEED)
    assert first.converged and first.trials_run == first.trials_to_convergence
    # the loop runs in chunks of CHUNK trials: make the convergence the last of one
    monkeypatch.setattr(tabular, "CHUNK", first.trials_to_convergence)
    again = run(GOLDEN, SEED)
    assert again.trials_to_convergence == first.trials_to_convergence
    assert again.trials_run == first.trials_to_convergence  # not the whole budget
    np.testing.assert_array_equal(again.q, first.q)

"""Scenarios as files, and N robots: the paper's worlds as shipped scenarios, every kind
of bad scenario refused naming the problem, and hand-built situations of three and four
robots (who perceives whom, who sees which request, what ends a trial)."""

from __future__ import annotations

import numpy as np
import pytest

from bodyexp import Settings, SettingsError, World, run
from bodyexp.interfaces.cli import main
from bodyexp.model.loop.kernel import COLLIDED, NO_EVENT, REACHED, apply_action
from bodyexp.model.loop.layout import (
    ACTIVE,
    HEAD,
    PERCEIVED,
    SEEN,
    SENDER,
    SIGNAL,
    SPEED,
    X,
    Y,
)
from bodyexp.model.words import GOAL, ROBOT_COLLISION, RUNNING
from bodyexp.model.world import scenario
from helpers import Sim, settings


# --- the paper's worlds, as they were built before they were files ---------------------
def legacy_straightway(width: float, length: float = 3000.0, offset: float = 500.0) -> World:
    starts = np.array([[offset, width / 2], [length - offset, width / 2]])
    return World("straightway", (length, width), np.zeros((0, 4)),
                 np.array([(0.0, 0.0, length, 0.0), (length, 0.0, length, width),
                           (length, width, 0.0, width), (0.0, width, 0.0, 0.0)]),
                 starts, starts[::-1].copy(), np.array([0.0, 180.0]))  # fmt: skip


def legacy_crossroad(width: float, length: float = 3000.0, offset: float = 500.0) -> World:
    c = (length - width) / 2
    lo, hi = c, length - c
    if c > 0:
        blocks = [(0.0, 0.0, c, c), (length - c, 0.0, length, c), (0.0, length - c, c, length),
                  (length - c, length - c, length, length)]  # fmt: skip
        segs = [(0.0, lo, lo, lo), (lo, lo, lo, 0.0), (hi, 0.0, hi, lo), (hi, lo, length, lo),
                (0.0, hi, lo, hi), (lo, hi, lo, length), (hi, length, hi, hi),
                (hi, hi, length, hi), (0.0, lo, 0.0, hi), (length, lo, length, hi),
                (lo, 0.0, hi, 0.0), (lo, length, hi, length)]  # fmt: skip
    else:
        blocks = []
        segs = [(0.0, 0.0, length, 0.0), (length, 0.0, length, length),
                (length, length, 0.0, length), (0.0, length, 0.0, 0.0)]  # fmt: skip
    starts = np.array([[offset, length / 2], [length - offset, length / 2]])
    return World("crossroad", (length, length), np.array(blocks).reshape(-1, 4),
                 np.array(segs), starts, starts[::-1].copy(), np.array([0.0, 180.0]))  # fmt: skip


def edges(w: World) -> list:
    return sorted(tuple(sorted([(a, b), (c, d)])) for a, b, c, d in w.segments.tolist())


@pytest.mark.parametrize(
    ("name", "legacy", "width"),
    [("straightway", legacy_straightway, 800.0), ("straightway", legacy_straightway, 3000.0),
     ("crossroad", legacy_crossroad, 600.0), ("crossroad", legacy_crossroad, 1400.0),
     ("crossroad", legacy_crossroad, 3000.0)],
)  # fmt: skip
def test_the_paper_worlds_are_what_they_were(name, legacy, width):
    s = settings(**{"world.name": name, "world.width": width})
    new, old = s.build_world(), legacy(width)
    assert edges(new) == edges(old)
    for attr in ("starts", "goals", "headings"):
        np.testing.assert_array_equal(getattr(new, attr), getattr(old, attr))
    np.testing.assert_array_equal(new.blocks, old.blocks)
    # and the runs, record for record
    short = s.replace(**{"run.trials": 150, "run.stop_at_convergence": False})
    a, b = run(short, 4), run(short, 4, world=old)
    for col in a.records.columns:
        np.testing.assert_array_equal(a.records[col], b.records[col])
    np.testing.assert_array_equal(a.q, b.q)


@pytest.mark.parametrize("name", scenario.shipped())
def test_every_shipped_scenario_runs_and_draws(name, tmp_path):
    # the width only where the scenario uses it (else a run refuses it as unread)
    width = {"world.width": 1000} if "width" in scenario.parameters_used(name) else {}
    s = settings(**{"world.name": name, **width, "run.trials": 30})
    r = run(s, 0)
    assert r.trials_run == 30 and r.records.robots == s.build_world().robots
    assert r.q.shape[0] == r.records.robots  # one table per robot
    pytest.importorskip("matplotlib")
    assert (
        main(["scenario", "show", name, "--width", "1000", "--out", str(tmp_path / "s.png")]) == 0
    )
    assert (tmp_path / "s.png").read_bytes()[:4] == b"\x89PNG"


def test_a_shared_table_and_any_number_of_robots():
    s = settings(**{"world.name": "circle-6", "world.robots": 3, "run.trials": 20,
                    "learning.shared_table": True})  # fmt: skip
    r = run(s, 1)
    assert r.q.shape[0] == 1 and r.records.robots == 3
    assert {f"decisions_{i}" for i in range(3)} <= set(r.records.columns)


# --- bad scenarios ---------------------------------------------------------------------
GOOD = """
[scenario]
name = "room"
size = [3000, 1500]
[[robots]]
start = [500, 750]
goal = [2500, 750]
heading = "goal"
[[robots]]
start = [2500, 750]
goal = [500, 750]
heading = 180
"""


@pytest.mark.parametrize(
    ("text", "words"),
    [
        (GOOD.replace("start = [2500, 750]", "start = [600, 800]"), "overlap at the start"),
        (GOOD + "[[walls]]\nrectangle = [400, 600, 700, 900]\n", "start of robot 0"),
        (GOOD + "[[walls]]\nrectangle = [2400, 700, 2600, 800]\nfaces = []\n", "inside a wall"),
        (GOOD + "[[walls]]\npolygon = [[2300, 600], [2700, 600], [2500, 900]]\n",
         "inside a wall"),
        (GOOD.replace("start = [500, 750]", "start = [5000, 750]"), "outside the bounds"),
        (GOOD.replace("goal = [2500, 750]", "goal = [2500, 1450]"), "from a wall"),
        (GOOD.replace("goal = [2500, 750]", "goal = [2400, 750]"), "from the start of robot 1"),
        (GOOD.replace("goal = [500, 750]", "goal = [2500, 900]").replace(
            "goal = [2500, 750]", "goal = [2500, 1000]"), "goals of robots 0 and 1"),
        (GOOD.split("[[robots]]\nstart = [2500")[0], "1 robots is not allowed: 2 to 16"),
        ("[scenario]\nsize = [9000, 9000]\n[each_robot]\ncount = 17\nstart = ['300 + 500 * k', "
         "300]\ngoal = ['300 + 500 * k', 8000]\n", "2 to 16"),
        (GOOD.replace("heading = 180", "heading = 100"), "multiple of it"),
        (GOOD.replace('size = [3000, 1500]', 'size = ["3000 + nope", 1500]'), "unknown name"),
        (GOOD.replace('size = [3000, 1500]', 'size = ["__import__(1)", 1500]'), "only numbers"),
        (GOOD.replace('size = [3000, 1500]', 'size = ["1 +", 1500]'), "not a valid expression"),
        (GOOD + "[mystery]\n", "unknown section [mystery]"),
        (GOOD.replace("[scenario]\n", "[scenario]\nsizes = 3\n"), "scenario.sizes"),
        (GOOD + "[[walls]]\ncircle = [1, 2, 3]\n", "a wall is one of"),
        (GOOD.replace('size = [3000, 1500]\n', ''), "scenario.size is missing"),
        ("[scenario]\nsize = [1, 1]\n", "[[robots]] tables or as [each_robot]"),
        ("not toml [", "not valid TOML"),
        (GOOD.replace("heading = 180", "headng = 180"), "robots[1]: unknown key 'headng'"),
        (GOOD.replace("start = [500, 750]", "strat = [500, 750]"), "unknown key 'strat'"),
        (GOOD.replace("goal = [500, 750]\n", ""), "robots[1]: no goal"),
    ],
)  # fmt: skip
def test_bad_scenarios_are_refused_naming_the_problem(tmp_path, text, words):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(SettingsError) as e:
        Settings().replace(**{"world.name": str(f)})
    assert words in str(e.value)


def test_a_bad_scenario_on_the_cli_exits_2(tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text(GOOD.replace("start = [2500, 750]", "start = [600, 800]"))
    assert main(["run", "--scenario", str(f), "--trials", "3"]) == 2
    assert "overlap at the start" in capsys.readouterr().err
    assert main(["run", "--scenario", str(tmp_path / "none.toml")]) == 2
    assert "world.name" in capsys.readouterr().err


def test_a_scenario_file_is_part_of_a_runs_identity(tmp_path):
    f = tmp_path / "room.toml"
    f.write_text(GOOD)
    s = Settings().replace(**{"world.name": str(f)})
    h = s.hash
    f.write_text(GOOD.replace("[500, 750]", "[520, 750]"))
    scenario._read.cache_clear()
    assert Settings().replace(**{"world.name": str(f)}).hash != h


# --- three and four robots, by hand ----------------------------------------------------
FOUR = """
[scenario]
name = "four"
size = [4000, 4000]
[[robots]]
start = [1000, 1000]
goal = [3000, 3000]
heading = 0
[[robots]]
start = [1600, 1000]
goal = [3000, 1000]
heading = 0
[[robots]]
start = [1000, 1800]
goal = [1000, 3000]
heading = 90
[[robots]]
start = [400, 1000]
goal = [400, 3000]
heading = 180
"""


def _sim(tmp_path, text=FOUR, **changes):
    f = tmp_path / "four.toml"
    f.write_text(text)
    return Sim(settings(**{"world.name": str(f), **changes}))


def _place(sim, i, x, y, heading=None):
    sim.rf[i, X], sim.rf[i, Y] = x, y
    if heading is not None:
        sim.ri[i, HEAD] = heading


def test_each_robot_perceives_the_nearest_other(tmp_path):
    sim = _sim(tmp_path)
    for i in range(4):
        sim.observe(i)
    # robot 0: robot 1 and robot 3 are both 600 away, robot 2 800: the lower number wins
    assert sim.ri[0, PERCEIVED] == 1
    assert sim.ri[1, PERCEIVED] == 0 and sim.ri[3, PERCEIVED] == 0 and sim.ri[2, PERCEIVED] == 0
    _place(sim, 3, 700, 1000)  # now robot 3 is nearer to robot 0 (300 against 600)
    sim.observe(0)
    assert sim.ri[0, PERCEIVED] == 3


def test_nearest_ahead_looks_less_than_90_degrees_off_the_heading(tmp_path):
    sim = _sim(tmp_path, **{"sensing.perceive": "nearest-ahead"})
    _place(sim, 0, 1000, 1000, heading=2)  # heading +y: robot 2 (800 up) is ahead
    sim.observe(0)
    assert sim.ri[0, PERCEIVED] == 2  # robot 1 and 3 are nearer but straight to the sides
    _place(sim, 0, 1000, 1000, heading=6)  # heading -y: nobody ahead: the nearest
    sim.observe(0)
    assert sim.ri[0, PERCEIVED] == 1


def test_a_request_goes_to_the_perceived_robot_and_is_seen_by_it_only(tmp_path):
    sim = _sim(tmp_path, **{"case.name": "A"})
    for i in range(4):
        sim.observe(i)
    apply_action(3, 5 + 2, sim.rf, sim.ri, sim.p, sim.rng)  # robot 3 perceives robot 0: "faster"
    for i in range(4):
        sim.observe(i)
    assert (sim.ri[0, SEEN], sim.ri[0, SENDER]) == (2, 3)  # from a robot it does not perceive
    assert sim.ri[1, SEEN] == -1 and sim.ri[2, SEEN] == -1
    # robot 1, which robot 0 perceives, asks too: that request wins
    apply_action(1, 5 + 3, sim.rf, sim.ri, sim.p, sim.rng)
    sim.observe(0)
    assert (sim.ri[0, SEEN], sim.ri[0, SENDER]) == (3, 1)
    # two robots ask robot 2, which perceives neither: the nearer one's request
    _place(sim, 2, 1000, 3000)
    for i in range(4):
        sim.observe(i)
    sim.ri[1, SIGNAL], sim.ri[3, SIGNAL] = 1, 4
    from bodyexp.model.loop.layout import TARGET

    sim.ri[1, TARGET] = sim.ri[3, TARGET] = 2
    _place(sim, 0, 3900, 100)  # robot 0 out of the way: robot 2 perceives robot 1 or 3
    sim.observe(2)
    j = sim.ri[2, PERCEIVED]
    assert sim.ri[2, SENDER] == j and sim.ri[2, SEEN] == sim.ri[j, SIGNAL]


def test_case_b_shows_the_perceived_robots_latest_move(tmp_path):
    sim = _sim(tmp_path, **{"case.name": "B"})
    for i in range(4):
        sim.observe(i)
    apply_action(1, 4, sim.rf, sim.ri, sim.p, sim.rng)
    apply_action(3, 3, sim.rf, sim.ri, sim.p, sim.rng)
    sim.observe(0)
    assert sim.ri[0, PERCEIVED] == 1 and sim.ri[0, SEEN] == 4


def test_what_ends_a_trial_with_three_robots(tmp_path):
    three = FOUR.split("[[robots]]\nstart = [400, 1000]")[0]
    sim = _sim(tmp_path, three)
    # robots 1 and 2 touch: the trial ends, both collide, robot 0 is cut short
    _place(sim, 1, 1500, 1500)
    _place(sim, 2, 1500, 1790)
    sim.rf[:, SPEED] = 0.0
    assert sim.advance() == ROBOT_COLLISION
    assert sim.event.tolist() == [NO_EVENT, COLLIDED, COLLIDED]
    # one robot at its goal stops and stays; the trial goes on until all are there
    sim = _sim(tmp_path, three)
    sim.rf[:, SPEED] = 0.0
    _place(sim, 0, 3000, 3000)
    assert sim.advance() == RUNNING and sim.event[0] == REACHED and sim.ri[0, ACTIVE] == 0
    _place(sim, 1, 3000, 1000)
    _place(sim, 2, 1000, 3000)
    assert sim.advance() == GOAL
    assert sim.ri[:, ACTIVE].tolist() == [0, 0, 0]


@pytest.mark.parametrize(("name", "fixed"), [("crossroad-4", 4), ("corridor-3", 3),
                                             ("doorway", 2), ("crossroad", 2)])  # fmt: skip
def test_a_fixed_robot_count_refuses_another_naming_it(name, fixed, capsys):
    from bodyexp.interfaces.cli import main

    other = 3 if fixed != 3 else 4
    assert main(["run", "--scenario", name, "--robots", str(other), "--trials", "5"]) == 2
    err = capsys.readouterr().err
    assert f"world.robots = {other} is not allowed here" in err and f" {fixed} robots" in err
    assert scenario.robot_count(name) == f"{fixed} robots, fixed"
    assert main(["run", "--scenario", name, "--robots", str(fixed), "--trials", "5"]) == 0


@pytest.mark.parametrize(("name", "default"), [("circle-6", 6), ("straightway", 2)])
def test_a_scenario_of_any_number_of_robots_says_so(name, default, tmp_path, capsys):
    from bodyexp.interfaces.cli import main

    rule = scenario.robot_count(name)
    assert rule.startswith("any number of robots") and rule.endswith(f"default {default}")
    pytest.importorskip("matplotlib")
    assert main(["scenario", "show", name, "--robots", "5", "--out", str(tmp_path / "s.png")]) == 0
    out = capsys.readouterr().out
    assert "5 robots (any number of robots" in out
    assert main(["scenario", "list"]) == 0
    assert "Robots: any number of robots" in capsys.readouterr().out


def _doc_examples():
    import re
    from pathlib import Path

    text = (Path(__file__).parent.parent / "docs" / "scenarios.md").read_text()
    return re.findall(r"```toml\n# (\S+)\n(.*?)```", text, re.S)


@pytest.mark.parametrize(("name", "body"), _doc_examples())
def test_the_worked_examples_of_the_scenario_docs_build_and_run(tmp_path, name, body):
    from bodyexp import Settings, run

    path = tmp_path / name
    path.write_text(body)
    uses_width = "width" in scenario.parameters_used(str(path))
    for width in (400.0, 800.0) if uses_width else (None,):
        changes = {"world.width": width} if width else {}
        s = Settings().replace(**{"world.name": str(path), **changes, "run.trials": 20})
        world = s.build_world()
        assert world.robots >= 2 and len(world.segments) >= 1
        assert run(s, seed=0).records["outcome"].shape == (20,)


def test_the_scenario_docs_show_every_shipped_scenario_key():
    from pathlib import Path

    text = (Path(__file__).parent.parent / "docs" / "scenarios.md").read_text()
    keys = [*scenario.TOP_KEYS, *scenario.SCENARIO_KEYS, *scenario.WALL_KINDS, *scenario.FACES,
            "faces", "start", "goal", "heading", "count", *scenario._FUNCTIONS]  # fmt: skip
    missing = [k for k in keys if not any(f"{a}{k}" in text for a in ("`", '"', "`[", "`[["))]
    assert not missing, missing
    assert len(_doc_examples()) == 3


def test_the_format_is_printed_and_named_by_every_error_about_a_file(tmp_path, capsys):
    from bodyexp.interfaces.cli import main

    assert main(["scenario", "format"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("# Scenario files") and "## Expressions" in out
    bad = tmp_path / "bad.toml"
    for text in ("[scenario]\nsize = [1, 2]\nbogus = 1\n", "not toml [", "[scenario]\n"):
        bad.write_text(text)
        assert main(["run", "--scenario", str(bad), "--trials", "5"]) == 2
        assert scenario.FORMAT_HINT in capsys.readouterr().err
    assert main(["run", "--scenario", "no-such-scenario"]) == 2
    assert scenario.FORMAT_HINT in capsys.readouterr().err


def test_settings_read_a_scenario_file_once_per_version(tmp_path, monkeypatch):
    from pathlib import Path

    from bodyexp import Settings

    f = tmp_path / "mine.toml"
    f.write_text((scenario.SHIPPED / "doorway.toml").read_text())
    reads = []
    real = Path.read_bytes

    def counted(self):
        reads.append(self)
        return real(self)

    monkeypatch.setattr(Path, "read_bytes", counted)
    s = Settings().replace(**{"world.name": str(f)})
    hashes = {s.replace(**{"world.width": w}).hash for w in (1000.0, 1100.0, 1200.0) * 20}
    assert len(hashes) == 3 and reads.count(f) <= 1
    f.write_text(f.read_text() + "\n# another version\n")
    assert s.replace(**{"world.width": 1000.0}).hash not in hashes  # its text is in the hash
    assert reads.count(f) <= 2

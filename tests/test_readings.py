"""The readings of the paper that are settings: each changes behaviour as documented, in a
small hand-built situation, and the defaults keep today's runs."""

from __future__ import annotations

import pytest

from bodyexp import Settings, SettingsError, run
from bodyexp.experiments.analysis.points import solution_steps
from bodyexp.model.loop.kernel import apply_action
from bodyexp.model.loop.layout import ACTIVE, DSTATE, HEAD, SEEN, SENDER, SPEED
from bodyexp.model.words import FASTER, KEEP, LEFT, SLOWER
from helpers import Sim, settings

SPEAK = 5  # speech k = 5..9 asks "please do move k - 5"


def _both_observe(sim):
    for i in range(sim.model.robots):
        sim.observe(i)


@pytest.mark.parametrize("answer", ["each-decision", "once"])
def test_a_request_is_answered_at_each_decision_or_once(answer):
    sim = Sim(settings(**{"case.name": "A", "case.request_answer": answer}))
    _both_observe(sim)
    apply_action(0, SPEAK + LEFT, sim.rf, sim.ri, sim.p, sim.rng)  # robot 0 asks robot 1: "left"
    sim.observe(1)
    assert (sim.ri[1, SEEN], sim.ri[1, SENDER]) == (LEFT, 0)
    apply_action(1, LEFT, sim.rf, sim.ri, sim.p, sim.rng)  # robot 1 obeys at this decision
    sim.observe(1)
    if answer == "each-decision":  # the request stands: offered again at the next decision
        assert sim.ri[1, SEEN] == LEFT
        apply_action(1, KEEP, sim.rf, sim.ri, sim.p, sim.rng)
        sim.observe(1)
        assert sim.ri[1, SEEN] == LEFT
    else:  # answered: gone for robot 1, though robot 0 still holds it
        assert sim.ri[1, SEEN] == -1 and sim.ri[0, 2] == LEFT  # ri[0, SIGNAL]
        apply_action(0, SPEAK + LEFT, sim.rf, sim.ri, sim.p, sim.rng)  # asked again: a new request
        sim.observe(1)
        assert sim.ri[1, SEEN] == LEFT
        apply_action(1, KEEP, sim.rf, sim.ri, sim.p, sim.rng)  # refused: answered just the same
        sim.observe(1)
        assert sim.ri[1, SEEN] == -1


def test_an_answered_request_stays_answered_with_several_speakers(tmp_path):
    from test_scenario import FOUR

    f = tmp_path / "four.toml"
    f.write_text(FOUR)
    sim = Sim(settings(**{"world.name": str(f), "case.name": "A",
                          "case.request_answer": "once"}))  # fmt: skip
    for i in range(4):
        sim.observe(i)
    apply_action(3, SPEAK + FASTER, sim.rf, sim.ri, sim.p, sim.rng)  # robot 3 asks robot 0
    apply_action(1, SPEAK + SLOWER, sim.rf, sim.ri, sim.p, sim.rng)  # robot 1 asks robot 0 too
    sim.observe(0)
    assert (sim.ri[0, SEEN], sim.ri[0, SENDER]) == (SLOWER, 1)  # the one it perceives
    apply_action(0, KEEP, sim.rf, sim.ri, sim.p, sim.rng)
    sim.observe(0)
    assert (sim.ri[0, SEEN], sim.ri[0, SENDER]) == (FASTER, 3)  # then the other one
    apply_action(0, FASTER, sim.rf, sim.ri, sim.p, sim.rng)
    sim.observe(0)
    assert sim.ri[0, SEEN] == -1  # both answered; neither comes back


@pytest.mark.parametrize("change", ["once", "every-step"])
def test_a_speed_change_is_applied_once_or_at_every_step(change):
    sim = Sim(settings(**{"case.name": "C", "robot.speed_change": change}))
    _both_observe(sim)
    v0 = sim.rf[0, SPEED]
    apply_action(0, SLOWER, sim.rf, sim.ri, sim.p, sim.rng)
    speeds = []
    for _ in range(3):
        sim.advance()
        speeds.append(sim.rf[0, SPEED])
    if change == "once":
        assert speeds == [v0 - 2, v0 - 2, v0 - 2]
    else:
        assert speeds == [v0 - 2, v0 - 4, v0 - 6]
    apply_action(0, KEEP, sim.rf, sim.ri, sim.p, sim.rng)  # the next decision ends the acceleration
    sim.advance()
    assert sim.rf[0, SPEED] == speeds[-1]
    apply_action(0, FASTER, sim.rf, sim.ri, sim.p, sim.rng)  # faster: up to the limit, never beyond
    for _ in range(10):
        sim.advance()
    assert sim.rf[0, SPEED] == (speeds[-1] + 2 if change == "once" else 40.0)
    sim = Sim(settings(**{"case.name": "C", "robot.speed_change": change}))
    apply_action(
        1, SLOWER, sim.rf, sim.ri, sim.p, sim.rng
    )  # slower: down to the limit, never below
    for _ in range(16):
        sim.advance()
    assert sim.rf[1, SPEED] == (38.0 if change == "once" else 10.0)


@pytest.mark.parametrize("body", ["keep-motion", "last-move"])
def test_the_speakers_body_keeps_its_motion_or_its_last_move(body):
    sim = Sim(settings(**{"case.name": "A", "case.speaker_body": body}))
    _both_observe(sim)
    h0, v0 = sim.ri[0, HEAD], sim.rf[0, SPEED]
    apply_action(
        0, SPEAK + SLOWER, sim.rf, sim.ri, sim.p, sim.rng
    )  # no move yet: nothing to repeat
    assert (sim.ri[0, HEAD], sim.rf[0, SPEED]) == (h0, v0)
    apply_action(0, LEFT, sim.rf, sim.ri, sim.p, sim.rng)
    apply_action(0, SPEAK + SLOWER, sim.rf, sim.ri, sim.p, sim.rng)
    turns = 1 if body == "keep-motion" else 2
    assert sim.ri[0, HEAD] == (h0 + turns) % 8 and sim.rf[0, SPEED] == v0
    apply_action(0, SLOWER, sim.rf, sim.ri, sim.p, sim.rng)
    apply_action(0, SPEAK + KEEP, sim.rf, sim.ri, sim.p, sim.rng)
    assert sim.rf[0, SPEED] == (v0 - 2 if body == "keep-motion" else v0 - 4)


def test_the_crossroad_with_robots_on_two_arms():
    same = Settings().replace(**{"world.name": "crossroad", "world.width": 1000}).build_world()
    arms = Settings().replace(**{"world.name": "crossroad-arms",
                                 "world.width": 1000}).build_world()  # fmt: skip
    assert (arms.segments == same.segments).all()
    (a0, a1), (g0, g1) = arms.starts.tolist(), arms.goals.tolist()
    assert g0 == a1 and g1 == a0  # each one's goal is the other's start
    assert a0[1] == 1500 and a1[0] == 1500 and a0[0] != a1[0]  # west arm and south arm
    assert same.starts[0, 1] == same.starts[1, 1] == 1500  # today's: both on one road


def test_fig8_steps_are_the_streak_mean_or_every_step_until_convergence(tmp_path):
    from bodyexp.experiments.analysis.points import sweep_points
    from bodyexp.experiments.spec import parse_spec
    from bodyexp.experiments.storage.store import Store
    from bodyexp.experiments.sweeps.sweep import run_sweep

    sweep = {"name": "m", "world": "straightway", "widths": [2000], "cases": ["C"], "runs": 2,
             "trials": 30000}  # fmt: skip
    path = tmp_path / "m.db"
    spec = parse_spec({"sweep": sweep})
    with Store(path) as store:
        run_sweep(spec, store, workers=1, progress=False)
    all_steps = parse_spec({"sweep": sweep, "settings": {"run.steps_measure": "all-steps"}})
    assert all_steps.points()[0].hash == spec.points()[0].hash  # the same stored runs
    with Store(path, readonly=True) as store:
        (streak,) = sweep_points(store, spec)
        (total,) = sweep_points(store, all_steps)
        runs = store.runs()
        expect = [float(store.records(r["id"])["steps"][: r["trials_to_convergence"]].sum())
                  for r in runs if r["converged"]]  # fmt: skip
        assert [solution_steps(store, r, "all-steps") for r in runs if r["converged"]] == expect
    assert streak.converged == total.converged == len(expect) > 0
    assert total.steps == pytest.approx(sum(expect) / len(expect))
    assert total.steps > 10 * streak.steps
    # the first solution found: the steps of the first trial in which every robot arrived
    first = parse_spec({"sweep": sweep, "settings": {"run.steps_measure": "first-goal"}})
    assert first.points()[0].hash == spec.points()[0].hash
    with Store(path, readonly=True) as store:
        (found,) = sweep_points(store, first)
        want = []
        for r in store.runs():
            if r["converged"]:
                rec = store.records(r["id"])
                want.append(int(rec["steps"][list(rec["outcome"]).index(0)]))
    assert found.steps == pytest.approx(sum(want) / len(want))


def test_the_defaults_keep_todays_runs():
    # the key of the defaults is today's; any other value of a reading is a run of its own
    assert Settings().hash == "a1e25308ca0179a1"
    for key, value in (("case.request_answer", "once"), ("robot.speed_change", "every-step"),
                       ("case.speaker_body", "last-move"),
                       ("robot.decide", "every-cycle")):  # fmt: skip
        assert Settings().replace(**{key: value}).hash != Settings().hash
    a = run(Settings().replace(**{"run.trials": 300}), seed=3)
    b = run(Settings().replace(**{"run.trials": 300, "run.steps_measure": "all-steps"}), seed=3)
    assert (a.records["steps"] == b.records["steps"]).all()


@pytest.mark.parametrize("key", ["case.request_answer", "robot.speed_change",
                                 "case.speaker_body", "run.steps_measure",
                                 "robot.decide"])  # fmt: skip
def test_an_unknown_reading_is_refused_naming_it(key):
    with pytest.raises(SettingsError, match=key.replace(".", r"\.") + r".*one of"):
        Settings().replace(**{key: "sometimes"})


@pytest.mark.parametrize("decide", ["on-change", "every-cycle"])
def test_a_robot_decides_when_its_state_changes_or_at_every_cycle(decide):
    from bodyexp.model.loop.kernel import decides

    sim = Sim(settings(**{"case.name": "C", "robot.decide": decide}))
    state = sim.observe(0)
    sim.ri[0, DSTATE] = state  # it decided in this state at its previous decision
    assert decides(0, state, sim.ri, sim.p) == (decide == "every-cycle")
    assert decides(0, state + 1, sim.ri, sim.p)  # a new state: always a decision
    sim.ri[0, ACTIVE] = 0  # at its goal: never
    assert not decides(0, state + 1, sim.ri, sim.p)
    # over a run: every cycle of an active robot is a decision, or fewer on a change only
    r = run(settings(**{"case.name": "C", "robot.decide": decide, "run.trials": 200}), seed=1)
    per_step = r.records["decisions_0"] / r.records["steps"]
    if decide == "every-cycle":
        assert (r.records["decisions_0"] <= r.records["steps"]).all() and per_step.mean() > 0.99
    else:
        assert per_step.mean() < 0.9

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

from pettingzoo.test import parallel_api_test, parallel_seed_test

from bodyexp import run
from bodyexp.interfaces.agents import SMDPQLearners
from bodyexp.interfaces.env import parallel_env
from bodyexp.model.records import rec_float, rec_int
from bodyexp.model.schemes.registry import NAMES
from bodyexp.model.words import OUTCOMES
from helpers import settings, whole_draw


# Every registered scheme, each in one of the paper's worlds in turn, the flat observation
# every other one: a new scheme is tested here without editing the test.
@pytest.mark.parametrize(
    ("case", "world", "flat"),
    [(name, ("straightway", "crossroad")[k % 2], k % 2 == 0) for k, name in enumerate(NAMES)],
)
def test_pettingzoo_api(case, world, flat):
    s = settings(**{"case.name": case, "world.name": world, "world.width": 1000})
    parallel_api_test(parallel_env(s, flat_observation=flat), num_cycles=1000)


@pytest.mark.parametrize("case", NAMES)
def test_pettingzoo_seed(case):
    s = settings(**{"world.width": 900, "case.name": case})
    parallel_seed_test(lambda: parallel_env(s))


@pytest.mark.parametrize("name", ["t-junction", "doorway", "crossroad-4", "corridor-3",
                                  "circle-6", "crossroad-arms"])  # fmt: skip
def test_pettingzoo_api_with_more_robots_and_other_maps(name):
    s = settings(**{"case.name": "A", "world.name": name, "world.width": 1000})
    env = parallel_env(s)
    assert len(env.possible_agents) == s.build_world().robots
    parallel_api_test(env, num_cycles=300)
    parallel_seed_test(lambda: parallel_env(s))


def test_spaces_follow_the_case():
    env = parallel_env(settings(**{"case.name": "A"}))
    assert env.action_space("robot_0").n == 10
    assert list(env.observation_space("robot_1").nvec) == [2, 6, 6, 5, 6, 2]
    env = parallel_env(settings(**{"case.name": "C"}), flat_observation=True)
    assert env.action_space("robot_0").n == 5 and env.observation_space("robot_0").n == 720


def drive(s, seed, trials):
    """bodyexp's own learners through the env API only; records like run()'s."""
    env = parallel_env(s)
    learners = SMDPQLearners(s, seed)
    rows = []
    for _ in range(trials):
        obs, infos = env.reset()
        learners.start_trial()
        n = len(env.possible_agents)
        rec = dict.fromkeys((*rec_int(n), *rec_float(n)), 0)
        outcome = None
        while env.agents:
            actions, choices = learners.act(obs, infos)
            for agent, (a, _selfish, seen) in choices.items():
                i = int(agent.split("_")[1])
                rec[f"decisions_{i}"] += 1
                rec[f"requests_sent_{i}"] += a >= 5
                if seen >= 0:
                    rec[f"requests_accepted_{i}" if a == seen else f"requests_refused_{i}"] += 1
            obs, rewards, terms, truncs, infos = env.step(actions)
            learners.learn(obs, rewards, terms, truncs)
            rec["steps"] += 1
            for agent, r in rewards.items():
                i = int(agent.split("_")[1])
                rec[f"return_{i}"] += r
                if infos[agent]["event"] == "goal":
                    rec[f"reached_{i}"] = 1
                outcome = infos[agent]["outcome"] or outcome
        rec["outcome"] = OUTCOMES.index(outcome)
        rows.append(rec)
    return rows, learners.q


@pytest.mark.parametrize(
    ("case", "world", "shared"),
    [("A", "straightway", False), ("B", "crossroad", False), ("C", "straightway", False),
     ("A", "t-junction", False), ("A", "crossroad-4", True), ("B", "corridor-3", True),
     ("D", "straightway", False), ("D", "crossroad-4", True)],
)  # fmt: skip
def test_env_driven_learners_reproduce_run_exactly(case, world, shared):
    s = settings(**{"case.name": case, "world.name": world, "world.width": 1200,
                    "run.trials": 25, "learning.shared_table": shared})  # fmt: skip
    rows, q = drive(s, 4, 25)
    ref = run(s, 4)
    n = ref.records.robots
    for name in rec_int(n):
        assert [r[name] for r in rows] == ref.records[name].tolist(), name
    for name in rec_float(n):
        np.testing.assert_allclose([r[name] for r in rows], ref.records[name], rtol=1e-12)
    np.testing.assert_array_equal(q, ref.q)


@pytest.mark.parametrize("world", ["straightway", "crossroad-4"])
def test_env_and_kernel_agree_under_the_other_readings(world):
    # the readings are in the step functions both call: one implementation
    readings = {
        "case.request_answer": "once",
        "robot.speed_change": "every-step",
        "case.speaker_body": "last-move",
        "robot.decide": "every-cycle",
    }
    s = settings(**{"case.name": "A", "world.name": world, "world.width": 1200,
                    "run.trials": 25, **readings})  # fmt: skip
    rows, q = drive(s, 2, 25)
    ref = run(s, 2)
    for name in rec_int(ref.records.robots):
        assert [r[name] for r in rows] == ref.records[name].tolist(), name
    np.testing.assert_array_equal(q, ref.q)
    assert (
        ref.records["steps"].tolist()
        != run(
            settings(
                **{"case.name": "A", "world.name": world, "world.width": 1200, "run.trials": 25}
            ),
            2,
        )
        .records["steps"]
        .tolist()
    )  # and the readings do change the run


@pytest.mark.parametrize(("case", "world", "rule"), [("A", "straightway", "joint"),
                                               ("D", "crossroad-4", "joint"),
                                               ("A", "crossroad", "both")])  # fmt: skip
def test_env_and_kernel_agree_with_the_answers_that_carry_a_value(case, world, rule):
    s = settings(**{"case.name": case, "world.name": world, "world.width": 1200,
                    "run.trials": 25, "adjustment.rule": rule,
                    "learning.selection": "move-or-speak"})  # fmt: skip
    rows, q = drive(s, 2, 25)
    ref = run(s, 2)
    for name in rec_int(ref.records.robots):
        assert [r[name] for r in rows] == ref.records[name].tolist(), name
    np.testing.assert_array_equal(q, ref.q)
    plain = run(s.replace(**{"adjustment.rule": "boltzmann"}), 2)
    assert plain.records["steps"].tolist() != ref.records["steps"].tolist()


def test_infos_report_decisions_and_requests():
    env = parallel_env(settings(**{"case.name": "A"}))
    obs, infos = env.reset(seed=1)
    assert infos["robot_0"]["decision"] and infos["robot_0"]["request"] == -1
    obs, rewards, _, _, infos = env.step({"robot_0": 7, "robot_1": 0})  # 0 asks +2
    assert infos["robot_0"]["executed"] == 7
    assert infos["robot_1"]["request"] == 2 and infos["robot_1"]["decision"]
    assert obs["robot_1"][4] == 2  # the request is in the observation
    obs, rewards, _, _, infos = env.step({"robot_0": 0, "robot_1": 2})
    assert infos["robot_1"]["executed"] == 2 and infos["robot_1"]["accepted"] is True
    assert rewards["robot_0"] == pytest.approx(0.4)  # 0.1 per cm of progress
    assert not infos["robot_0"]["decision"]  # its state did not change
    _, _, _, _, infos = env.step({"robot_0": 3, "robot_1": 0})
    assert infos["robot_0"]["executed"] == -1  # ignored: not a decision point


def test_invalid_actions_are_refused():
    env = parallel_env(settings(**{"case.name": "B"}))
    env.reset()
    with pytest.raises(ValueError, match=r"0\.\.4"):
        env.step({"robot_0": 7, "robot_1": 0})
    with pytest.raises(ValueError, match="no action for robot_1"):
        env.step({"robot_0": 0})


def test_truncation_at_the_step_limit():
    env = parallel_env(settings(**{"run.max_steps": 3}))
    env.reset()
    for _ in range(3):
        _, _, terms, truncs, infos = env.step({"robot_0": 0, "robot_1": 0})
    assert truncs == {"robot_0": True, "robot_1": True} and not any(terms.values())
    assert infos["robot_0"]["outcome"] == "timeout" and env.agents == []


def test_render_rgb_array():
    pytest.importorskip("matplotlib")
    env = parallel_env(settings(**{"world.name": "crossroad", "world.width": 1000}),
                       render_mode="rgb_array")  # fmt: skip
    env.reset()
    env.step({"robot_0": 8, "robot_1": 0})
    frame = env.render()
    assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8
    assert frame.std() > 0
    assert parallel_env().render() is None
    # each frame is the whole figure as a draw of all of it gives (the robots moved, a
    # request drawn, the step in the text)
    for actions in ({"robot_0": 1, "robot_1": 6}, {"robot_0": 0, "robot_1": 0}):
        env.step(actions)
        frame = env.render()
        assert (frame == whole_draw(env._fig)[..., :3]).all()


@pytest.mark.slow
def test_example_trains_through_the_env(monkeypatch, capsys):
    import runpy
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "examples" / "train_env.py"
    argv = ["train_env.py", "--width", "1500", "--seed", "1", "--trials", "4000"]
    monkeypatch.setattr("sys.argv", argv)
    runpy.run_path(str(script), run_name="__main__")
    ref = run(settings(**{"world.width": 1500, "run.trials": 4000}), 1)
    expect = (f"converged at trial {ref.trials_to_convergence} (100 goal trials in a row)"
              if ref.converged else "did not converge in 4000 trials")  # fmt: skip
    assert capsys.readouterr().out.strip() == expect

"""The deep learner: SMDP targets by hand, determinism, learning a trivial scene, and its
runs as sweep runs (the results database, export)."""

import math

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchrl")

from bodyexp import Settings, run  # noqa: E402
from bodyexp.model.learners.dqn import Options, smdp_target  # noqa: E402
from bodyexp.model.loop.layout import pack  # noqa: E402
from bodyexp.testing import LANES  # noqa: E402

#: No rich observation: an empty row per robot.
NONE = np.zeros((1, 0))


def test_an_option_of_three_steps_has_the_smdp_target_computed_by_hand():
    s = Settings()
    p = pack(s, 2)
    g = s.learning.gamma
    opt = Options(1)
    yes, no = np.array([True]), np.array([False])
    assert opt.begin(yes, np.array([5]), np.array([2]), NONE) is None  # nothing pending yet
    for r in (1.0, -0.5, 2.0):  # three steps of one option
        assert opt.credit(yes, np.array([r]), no, no, np.array([6]), p, NONE) is None
    tr = opt.begin(yes, np.array([7]), np.array([0]), NONE)  # the next decision ends it
    reward_sum = 1.0 + g * -0.5 + g * g * 2.0
    assert tr["state"][0] == 5 and tr["action"][0] == 2 and tr["next"][0] == 7
    assert tr["reward_sum"][0] == pytest.approx(reward_sum, abs=1e-15)
    assert tr["gamma_n"][0] == pytest.approx(g**3, abs=1e-15) and not tr["ended"][0]
    q_next = torch.tensor([3.0], dtype=torch.float64)
    y = smdp_target(torch.tensor(tr["reward_sum"]), torch.tensor(tr["gamma_n"]), q_next,
                    torch.tensor(tr["ended"]))  # fmt: skip
    assert y.item() == pytest.approx(reward_sum + g**3 * 3.0, abs=1e-12)
    # an option that ends with the robot's own goal or collision: no bootstrap term
    opt.credit(yes, np.array([-5.0]), yes, no, np.array([9]), p, NONE)
    tr = opt.begin(yes, np.array([9]), np.array([1]), NONE)
    assert tr is None  # it was closed by the terminal step, not by this decision
    ended = Options(1)
    ended.begin(yes, np.array([1]), np.array([3]), NONE)
    tr = ended.credit(yes, np.array([-5.0]), yes, no, np.array([9]), p, NONE)
    big = torch.tensor([100.0], dtype=torch.float64)
    y = smdp_target(torch.tensor(tr["reward_sum"]), torch.tensor(tr["gamma_n"]), big,
                    torch.tensor(tr["ended"]))  # fmt: skip
    assert tr["ended"][0] and y.item() == -5.0


def test_a_transition_carries_the_rich_observations_of_its_option_s_start_and_end():
    p = pack(Settings(), 2)
    opt = Options(2, width=3)
    yes, no = np.array([True, True]), np.array([False, False])
    first = np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]])
    opt.begin(yes, np.array([5, 6]), np.array([1, 2]), first)
    mid = np.full((2, 3), 9.0)
    opt.credit(yes, np.array([0.5, 0.5]), no, no, np.array([7, 8]), p, mid)
    later = np.array([[7.0, 8.0, 9.0], [0.0, -1.0, -2.0]])
    # robot 1 decides again: its option (begun with `first[1]`) ends where it is now
    tr = opt.begin(np.array([False, True]), np.array([7, 3]), np.array([0, 4]), later)
    assert tr["state"].tolist() == [6] and tr["next"].tolist() == [3]
    assert tr["obs"].tolist() == [[4.0, 5.0, 6.0]] and tr["next_obs"].tolist() == [[0, -1, -2]]
    # robot 0 reaches its goal: the option it began with `first[0]` ends, terminal
    tr = opt.credit(yes, np.array([1.0, 0.0]), np.array([True, False]), no, np.array([2, 3]),
                    p, mid)  # fmt: skip
    assert tr["obs"].tolist() == [[1.0, 2.0, 3.0]] and tr["next_obs"].tolist() == [[9, 9, 9]]
    assert tr["ended"].tolist() == [True]


def _small(**changes):
    return Settings().replace(**{"learning.learner": "dqn", "world.width": 2400,
                                 "run.trials": 300, "deep.worlds": 8, "deep.warmup": 200,
                                 **changes})  # fmt: skip


@pytest.mark.slow  # it compiles the batched world's step
def test_a_fixed_seed_gives_the_same_numbers_twice_on_the_cpu():
    a, b = run(_small(), 3), run(_small(), 3)
    for name in a.records.columns:
        np.testing.assert_array_equal(a.records[name], b.records[name], err_msg=name)
    for x, y in zip(a.network.parameters(), b.network.parameters(), strict=True):
        assert torch.equal(x, y)
    # its Q-values of every state, as one shared Q-table
    assert a.q.shape == (1, 4320, 10) and np.array_equal(a.q, b.q)
    c = run(_small(), 4)
    assert not np.array_equal(a.records["steps"], c.records["steps"])


@pytest.mark.slow
def test_the_learner_reaches_the_goals_of_a_trivial_scene(tmp_path):
    f = tmp_path / "lanes.toml"
    f.write_text(LANES)
    s = Settings().replace(**{"learning.learner": "dqn", "world.name": str(f),
                              "run.trials": 4000})  # fmt: skip
    r = run(s, 0)
    assert r.trials_to_convergence is not None  # 100 trials in a row with every goal
    assert r.steps_at_convergence < 60  # the straight line at full speed is about 47
    assert math.isfinite(r.records["return_0"][-100:].mean())


@pytest.mark.slow
def test_the_rich_observation_learns_a_trivial_scene_and_its_greedy_policy_is_evaluated(
        tmp_path):  # fmt: skip
    f = tmp_path / "lanes.toml"
    f.write_text(LANES)
    s = Settings().replace(**{"learning.learner": "dqn", "world.name": str(f),
                              "run.trials": 3000, "deep.observation": "rich",
                              "run.evaluation_trials": 40})  # fmt: skip
    r = run(s, 0)
    assert r.q.shape[1] == 0  # its values depend on more than Table 2's state: no table
    ev = r.evaluation
    assert ev.trials == 40 and ev.goals >= 36  # the greedy policy drives to both goals
    assert ev.steps < 60
    again = run(s, 0)
    assert again.evaluation == ev and np.array_equal(again.records["steps"], r.records["steps"])


@pytest.mark.slow
def test_its_runs_are_sweep_runs(tmp_path, capsys):
    pytest.importorskip("pyarrow")
    from bodyexp.interfaces.cli import main

    sweep = tmp_path / "deep.toml"
    sweep.write_text("""
[sweep]
name = "deep-tiny"
world = "straightway"
widths = [2400]
cases = ["A", "D"]
runs = 2
trials = 120

[settings]
"learning.learner" = "dqn"
"deep.worlds" = 4
"deep.warmup" = 50
""")
    db = tmp_path / "r.db"
    assert main(["sweep", str(sweep), "--db", str(db), "--workers", "1", "--no-progress"]) == 0
    assert main(["export", str(db), "--out", str(tmp_path / "x"), "--format", "csv"]) == 0
    import csv

    rows = list(csv.DictReader((tmp_path / "x" / "runs.csv").read_text().splitlines()))
    assert len(rows) == 4 and {r["learner"] for r in rows} == {"dqn"}
    assert {r["case_name"] for r in rows} == {"A", "D"}
    # its learning curves are drawn like any run's; it has no replay, and says so
    pytest.importorskip("matplotlib")
    assert main(["plot", "--db", str(db), "--run", "1", "--out", str(tmp_path / "p")]) == 0
    capsys.readouterr()
    gif = tmp_path / "a.gif"
    assert main(["animate", "--db", str(db), "--run", "1", "--out", str(gif)]) == 2
    assert "the dqn learner has no replay" in capsys.readouterr().err and not gif.exists()


def test_a_missing_cuda_device_is_named():
    if torch.cuda.is_available():
        pytest.skip("a CUDA device is present")
    from bodyexp.model.config import SettingsError

    with pytest.raises(SettingsError, match=r"deep\.device = 'cuda'"):
        run(_small(**{"deep.device": "cuda"}), 0)


def test_the_network_input_is_the_environments_one_hot_encoding():
    """One encoding of Table 2's state: the network learners' Encoder writes the batched
    world's own one-hot (the TorchRL env's ``("robot", "onehot")``)."""
    from bodyexp.model.learners.networks import Encoder
    from bodyexp.model.loop.batch import BatchedWorld
    from bodyexp.model.loop.spaces import state_shape

    s = Settings().replace(**{"case.name": "A", "world.name": "crossroad-4"})
    world = BatchedWorld(s, 6)
    rng = np.random.default_rng(0)
    for _ in range(5):
        world.step(rng.integers(0, world.n_actions, (6, world.robots)))
    out, _ = world.outputs(reward=False, onehot=True)
    hot = out[8].reshape(6 * world.robots, -1)
    enc = Encoder(state_shape(s), 0, torch.device("cpu"))
    assert np.array_equal(enc(world.state.reshape(-1)).numpy(), hot)
    assert (hot.sum(axis=1) == len(state_shape(s))).all()

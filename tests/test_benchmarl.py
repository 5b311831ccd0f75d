"""bodyexp's scenarios as BenchMARL tasks, run by BenchMARL's own experiments.

BenchMARL pins an older TorchRL than the extra ``deep``, so these tests run in an
environment of their own (``pip install -e '.[benchmarl,test]'``; ``.ci/run`` makes it) and
are skipped where BenchMARL is not installed."""

import pytest

pytest.importorskip("benchmarl")
torch = pytest.importorskip("torch")

from bodyexp.model.config import SettingsError  # noqa: E402
from bodyexp.testing import LANES  # noqa: E402

# BenchMARL's and its dependencies' own warnings (hydra, torchrl's deprecations) are not
# bodyexp's
pytestmark = [pytest.mark.filterwarnings("ignore::DeprecationWarning"),
              pytest.mark.filterwarnings("ignore::FutureWarning"),
              pytest.mark.filterwarnings("ignore::UserWarning")]  # fmt: skip


def _experiment(task, algorithm: str, tmp_path, frames: int, seed: int = 0):
    from benchmarl.algorithms import IppoConfig, IqlConfig, MappoConfig, QmixConfig, VdnConfig
    from benchmarl.experiment import Experiment
    from benchmarl.models.mlp import MlpConfig

    from bodyexp.interfaces.benchmarl_task import experiment_config

    algorithms = {"mappo": MappoConfig, "ippo": IppoConfig, "qmix": QmixConfig,
                  "vdn": VdnConfig, "iql": IqlConfig}  # fmt: skip
    return Experiment(task=task, algorithm_config=algorithms[algorithm].get_from_yaml(),
                      model_config=MlpConfig.get_from_yaml(),
                      critic_model_config=MlpConfig.get_from_yaml(), seed=seed,
                      config=experiment_config(frames, str(tmp_path)))  # fmt: skip


def test_every_shipped_scenario_is_a_task_whose_env_benchmarl_reads():
    from bodyexp.interfaces.benchmarl_task import FILE, BodyexpTask
    from bodyexp.model.world import scenario

    assert {t.name for t in BodyexpTask} == {*(n.upper().replace("-", "_")
                                               for n in scenario.shipped()), FILE}  # fmt: skip
    for member in BodyexpTask:
        if member.name == FILE:
            continue
        task = member.get_task({"case.name": "A", "steps": "epoch"})
        env = task.get_env_fun(3, False, 0, "cpu")()
        assert task.settings.world.name == member.name.lower().replace("_", "-")
        n = env.robots
        assert task.group_map(env) == {"robot": [f"robot_{i}" for i in range(n)]}
        obs = task.observation_spec(env)
        assert list(obs.keys(True, True)) == [("robot", "onehot")]
        hot = obs["robot", "onehot"]
        assert hot.shape[0] == n and hot.dtype == torch.float32
        mask = task.action_mask_spec(env)
        assert list(mask.keys(True, True)) == [("robot", "action_mask")]
        assert mask["robot", "action_mask"].shape == (n, env.world.n_actions)
        assert task.action_spec(env)["robot", "action"].shape == (n,)
        assert task.max_steps(env) == task.settings.run.max_steps
    rich = BodyexpTask.STRAIGHTWAY.get_task({"observation": "features"})
    env = rich.get_env_fun(2, False, None, "cpu")()
    assert list(rich.observation_spec(env).keys(True, True)) == [("robot", "features")]


@pytest.mark.parametrize(("member", "config", "named"), [
    ("STRAIGHTWAY", {"steps": "option"}, "steps = 'option'"),
    ("STRAIGHTWAY", {"observation": "pixels"}, "observation = 'pixels'"),
    ("STRAIGHTWAY", {"world.width": -1}, "world.width"),
    ("STRAIGHTWAY", {"case.name": "Z"}, "case.name"),
    ("STRAIGHTWAY", {"no.such": 1}, "no.such"),
    ("STRAIGHTWAY", {"world.name": "crossroad"}, "world.name"),
    ("FILE", {}, "world.name"),
])  # fmt: skip
def test_a_bad_task_config_is_refused_naming_the_setting(member, config, named):
    from bodyexp.interfaces.benchmarl_task import BodyexpTask

    with pytest.raises(SettingsError, match=named.replace(".", r"\.")):
        BodyexpTask[member].get_task(config)


def test_a_task_refuses_continuous_actions():
    from bodyexp.interfaces.benchmarl_task import BodyexpTask

    task = BodyexpTask.STRAIGHTWAY.get_task({})
    assert not task.supports_continuous_actions() and task.supports_discrete_actions()
    with pytest.raises(SettingsError, match="discrete"):
        task.get_env_fun(2, True, 0, "cpu")


@pytest.mark.parametrize(("algorithm", "steps"), [("mappo", "cycle"), ("qmix", "epoch")])
def test_benchmarl_learns_both_goals_of_lanes_that_never_meet(algorithm, steps, tmp_path):
    """BenchMARL's MAPPO (a policy gradient) and QMIX (value factorisation), 60,000
    frames: the greedy policy drives both robots to their goals in every test world, near
    the straight line's 47 steps (cycles) or epochs."""
    from bodyexp.interfaces.benchmarl_task import BodyexpTask, greedy

    f = tmp_path / "lanes.toml"
    f.write_text(LANES)
    task = BodyexpTask.FILE.get_task({"world.name": str(f), "case.name": "C", "steps": steps})
    exp = _experiment(task, algorithm, tmp_path, frames=60_000)
    exp.run()
    assert exp.total_frames == 60_000
    goals, taken = greedy(exp, 300)
    assert goals.all(), goals
    assert taken < 70


@pytest.mark.parametrize("algorithm", ["ippo", "vdn", "iql"])
def test_other_benchmarl_algorithms_run_on_a_task_with_requests(algorithm, tmp_path):
    """Case A (requests among the actions) on the decision epochs: one iteration of each,
    and the task's own log of the batch counts what the batch holds."""
    from bodyexp.interfaces.benchmarl_task import BodyexpTask, BodyexpTaskClass

    task = BodyexpTask.STRAIGHTWAY.get_task({"case.name": "A", "steps": "epoch"})
    exp = _experiment(task, algorithm, tmp_path, frames=6000)
    exp.run()
    assert exp.n_iters_performed == 1 and exp.total_frames == 6000
    env = task.get_env_fun(4, False, 0, "cpu")()
    batch = env.rollout(200, break_when_any_done=False)
    log = BodyexpTaskClass.log_info(batch)
    assert log["bodyexp/trials"] == batch["next", "done"].sum().item() > 0
    collided = (batch["next", "robot", "event"] == 1).any(-1)
    goals = batch["next", "terminated"][..., 0] & ~collided
    assert log["bodyexp/goal_share"] == goals.sum().item() / log["bodyexp/trials"]


def test_a_seed_gives_the_same_policy_twice(tmp_path):
    from bodyexp.interfaces.benchmarl_task import BodyexpTask

    def trained(seed, k):
        task = BodyexpTask.CROSSROAD.get_task({"case.name": "A"})
        folder = tmp_path / f"run{k}"
        folder.mkdir()
        exp = _experiment(task, "mappo", folder, frames=6000, seed=seed)
        exp.run()
        return torch.cat([p.detach().reshape(-1) for p in exp.policy.parameters()])

    a, b, c = trained(1, 0), trained(1, 1), trained(2, 2)
    assert torch.equal(a, b)
    assert not torch.equal(a, c)


def test_a_task_reads_its_config_from_a_yaml_file(tmp_path):
    from bodyexp.interfaces.benchmarl_task import BodyexpTask

    f = tmp_path / "task.yaml"
    f.write_text('"world.width": 900\n"case.name": B\nsteps: epoch\n')
    task = BodyexpTask.STRAIGHTWAY.get_from_yaml(str(f))
    assert (task.settings.world.width, task.settings.case.name, task.steps) == (900, "B", "epoch")
    assert BodyexpTask.STRAIGHTWAY.get_task().settings.world.width == 1500  # the defaults
    f.write_text("- 1\n- 2\n")
    with pytest.raises(SettingsError, match="mapping"):
        BodyexpTask.STRAIGHTWAY.get_from_yaml(str(f))

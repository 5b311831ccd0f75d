"""bodyexp's worlds as BenchMARL tasks: MAPPO, IPPO, QMIX, VDN, IQL, ... of BenchMARL on
the batched world (:class:`~bodyexp.interfaces.torchrl_env.BatchedRobotEnv`).

BenchMARL (``pip install 'bodyexp[benchmarl]'``) pins an older TorchRL (``torchrl < 0.12``
for BenchMARL 1.5.2) than bodyexp's own network learners (extra ``deep``, TorchRL 0.15):
the two extras do not install into one environment; this module needs only the one, in
an environment of its own.

One task per shipped scenario (``bodyexp scenario list``): :class:`BodyexpTask` has a
member for each, named in capitals with ``_`` for ``-`` (``BodyexpTask.STRAIGHTWAY``,
``BodyexpTask.CROSSROAD_4``, ...), and ``BodyexpTask.FILE`` for a scenario file (its
config's ``world.name``, the file's path). A task's config is bodyexp's settings (their dotted
keys, as ``bodyexp settings`` lists them: ``{"world.width": 800, "case.name": "C"}``; the
member sets ``world.name``), and two keys of the task's own:

- ``steps``: ``"cycle"`` (a step is one cycle dt; the default) or ``"epoch"`` (one SMDP
  decision epoch, with each robot's option reward; see the env's doc);
- ``observation``: what the robots' networks see, ``"onehot"`` (Table 2's state one-hot
  per component; the default) or ``"features"`` (that and the rich observation).

The group is ``"robot"``; the action mask is the env's (where a robot's option goes on,
action 0 alone), so a masked policy spends no choice, log-probability or entropy where its
action is not read. A task is checked when it is made: a bad key or value raises
:class:`~bodyexp.model.config.SettingsError` naming it.

Example::

    from benchmarl.algorithms import MappoConfig
    from benchmarl.experiment import Experiment, ExperimentConfig
    from benchmarl.models.mlp import MlpConfig
    from bodyexp.interfaces.benchmarl_task import BodyexpTask

    task = BodyexpTask.STRAIGHTWAY.get_task({"world.width": 1500, "case.name": "A"})
    Experiment(task=task, algorithm_config=MappoConfig.get_from_yaml(),
               model_config=MlpConfig.get_from_yaml(), seed=0,
               config=ExperimentConfig.get_from_yaml()).run()
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

try:
    import yaml  # BenchMARL's configs are YAML (its own dependency)
    from benchmarl.environments.common import Task, TaskClass
except ImportError as e:  # pragma: no cover - depends on the extra
    raise ImportError("bodyexp's BenchMARL tasks need the extra, in an environment of their "
                      "own: pip install 'bodyexp[benchmarl]'") from e  # fmt: skip

from ..model.config import Settings, SettingsError
from ..model.world import scenario
from .torchrl_env import STEPS, BatchedRobotEnv

#: What the robots' networks may see: the env's keys.
OBSERVATIONS = ("onehot", "features")

#: The task's own config keys, beside bodyexp's settings.
OWN = {"steps": STEPS, "observation": OBSERVATIONS}


def member_name(name: str) -> str:
    """A scenario's name as the member of :class:`BodyexpTask` (``crossroad-4`` ->
    ``CROSSROAD_4``)."""
    return name.upper().replace("-", "_")


#: The member whose scenario is the config's ``world.name`` (a scenario file, or any
#: shipped scenario by its name).
FILE = "FILE"

#: The shipped scenario of each member (and :data:`FILE`, whose config names it).
SCENARIOS = {**{member_name(n): n for n in scenario.shipped()}, FILE: None}


def settings_of(name: str, config: dict[str, Any]) -> tuple[Settings, str, str]:
    """The settings of the task ``name`` (a member's name) with ``config``, and its
    ``steps`` and ``observation``; a bad key or value raises ``SettingsError``."""
    if name not in SCENARIOS:
        raise SettingsError(f"task {name!r} is not one of bodyexp's: "
                            f"{', '.join(sorted(SCENARIOS))}")  # fmt: skip
    own = {k: config.get(k, OWN[k][0]) for k in OWN}
    for key, value in own.items():
        if value not in OWN[key]:
            raise SettingsError(f"{key} = {value!r} is not allowed in a bodyexp task: one of "
                                f"{', '.join(OWN[key])}")  # fmt: skip
    changes = {k: v for k, v in config.items() if k not in OWN}
    world = changes.get("world.name", SCENARIOS[name])
    if name == FILE and world is None:
        raise SettingsError("the task FILE needs world.name in its config: a scenario file "
                            "(.toml) or a shipped scenario's name")  # fmt: skip
    if name != FILE and world != SCENARIOS[name]:
        raise SettingsError(f"world.name = {world!r} is not the task's scenario, "
                            f"{SCENARIOS[name]!r}: choose the task by its member, "
                            "or FILE")  # fmt: skip
    settings = Settings().replace(**{**changes, "world.name": world})
    return settings, own["steps"], own["observation"]


def every_goal(step):
    """Of a step's results (the ``"next"`` entries, any batch shape): whether the trial
    ended there with every robot at its goal (terminated, and no robot collided)."""
    collided = (step.get(("robot", "event")) == 1).any(-1)
    return step.get("terminated")[..., 0] & ~collided


def experiment_config(frames: int, folder: str, fast: bool = True):
    """A BenchMARL ``ExperimentConfig`` for a short run on a laptop: ``frames`` frames in
    batches of 6,000 from 60 worlds, no loggers, rendering or evaluation, outputs in
    ``folder``; with ``fast`` (the tests' settings) 4 passes of minibatches of 2,000 for
    the on-policy algorithms, 60 optimiser steps of 256 for the off-policy ones, lr 3e-4,
    and otherwise BenchMARL's own defaults (``base_experiment.yaml``)."""
    from benchmarl.experiment import ExperimentConfig

    cfg = ExperimentConfig.get_from_yaml()
    cfg.loggers, cfg.render, cfg.evaluation = [], False, False
    cfg.checkpoint_at_end, cfg.create_json = False, False
    cfg.save_folder = folder
    cfg.max_n_frames = frames
    cfg.on_policy_collected_frames_per_batch = cfg.off_policy_collected_frames_per_batch = 6000
    cfg.on_policy_n_envs_per_worker = cfg.off_policy_n_envs_per_worker = 60
    if fast:
        cfg.on_policy_n_minibatch_iters, cfg.on_policy_minibatch_size = 4, 2000
        cfg.off_policy_n_optimizer_steps, cfg.off_policy_train_batch_size = 60, 256
        cfg.lr = 3e-4
    return cfg


def greedy(experiment, steps: int):
    """The experiment's learned policy played deterministically in its test env (up to
    ``steps`` steps, until a world's trial ends): whether each test world's trial ended
    with every goal, and the steps taken."""
    import torch
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    with set_exploration_type(ExplorationType.DETERMINISTIC), torch.no_grad():
        td = experiment.test_env.rollout(steps, policy=experiment.policy,
                                         break_when_any_done=True)  # fmt: skip
    return every_goal(td["next"][:, -1]), td.shape[1]


class BodyexpTaskClass(TaskClass):
    """A bodyexp scenario as BenchMARL's task: the batched world of its settings, one group
    ``"robot"``, discrete actions (Table 1's moves and the scheme's speech acts)."""

    def __init__(self, name: str, config: dict[str, Any] | None):
        super().__init__(name, config)
        self.settings, self.steps, self.observation = settings_of(name, self.config)

    def get_env_fun(self, num_envs: int, continuous_actions: bool, seed: int | None,
                    device) -> Callable[[], BatchedRobotEnv]:  # fmt: skip
        if continuous_actions:
            raise SettingsError("bodyexp's tasks have discrete actions only "
                                "(continuous_actions = False)")  # fmt: skip
        settings, steps, features = self.settings, self.steps, self.observation == "features"

        def make() -> BatchedRobotEnv:
            env = BatchedRobotEnv(settings, batch=num_envs, device=device, steps=steps,
                                  features=features)  # fmt: skip
            if seed is not None:
                env.set_seed(seed)
            return env

        return make

    def supports_continuous_actions(self) -> bool:
        return False

    def supports_discrete_actions(self) -> bool:
        return True

    def has_render(self, env) -> bool:
        return False

    def max_steps(self, env) -> int:
        """A trial's step limit (``run.max_steps`` cycles; an epoch is at least one)."""
        return self.settings.run.max_steps

    def group_map(self, env) -> dict[str, list[str]]:
        return env.group_map

    def _only(self, env, key: str):
        """The unbatched observation spec with ``("robot", key)`` alone."""
        spec = env.full_observation_spec_unbatched.clone()
        for other in list(spec["robot"].keys()):
            if other != key:
                del spec["robot", other]
        return spec

    def observation_spec(self, env):
        return self._only(env, self.observation)

    def action_mask_spec(self, env):
        return self._only(env, "action_mask")

    def info_spec(self, env):
        return None

    def state_spec(self, env):
        return None

    def action_spec(self, env):
        return env.full_action_spec_unbatched

    @staticmethod
    def env_name() -> str:
        return "bodyexp"

    @staticmethod
    def log_info(batch) -> dict[str, float]:
        """The collected batch's trials: how many ended, and the share of them that
        ended with every robot at its goal (``bodyexp/goal_share``)."""
        nxt = batch.get("next")
        trials = int(nxt.get("done").sum())
        goals = int(every_goal(nxt).sum())
        return {"bodyexp/trials": float(trials),
                "bodyexp/goal_share": goals / trials if trials else 0.0}  # fmt: skip


class _Tasks(Task):
    """The members' behaviour (an Enum with members cannot be subclassed: the members are
    made below, one per shipped scenario)."""

    @staticmethod
    def associated_class():
        return BodyexpTaskClass

    def get_from_yaml(self, path: str | None = None) -> BodyexpTaskClass:
        """The task with bodyexp's defaults, or with the config of a YAML file of
        bodyexp's settings keys (and ``steps``, ``observation``)."""
        if path is None:
            return BodyexpTaskClass(self.name, {})
        with open(path, encoding="utf-8") as f:
            config = yaml.safe_load(f) or {}
        if not isinstance(config, dict):
            raise SettingsError(f"{path}: a bodyexp task's YAML file is a mapping of settings "
                                "keys to values")  # fmt: skip
        return BodyexpTaskClass(self.name, config)


#: One task per shipped scenario: ``BodyexpTask.STRAIGHTWAY``, ``BodyexpTask.CROSSROAD``, ...
BodyexpTask = _Tasks("BodyexpTask", {member: None for member in SCENARIOS})

"""TorchRL's multi-agent PPO recipe, as its tutorial writes it, runs on the batched world:
MultiAgentMLP policy and critic over the float observation, a masked categorical policy,
TorchRL's collector, GAE and ClipPPOLoss, one iteration of collecting and learning, in
both views of the world (a step a cycle, a step a decision epoch)."""

import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchrl")

from bodyexp import Settings  # noqa: E402

# compiles the batched world's step (tens of seconds with an empty cache); TorchRL's
# collectors module warns of a deprecation of its own as it is imported
pytestmark = [pytest.mark.slow, pytest.mark.filterwarnings(
    "ignore:Creating .* inherits from WeightUpdaterBase:DeprecationWarning")]  # fmt: skip


@pytest.mark.parametrize(("steps", "case", "observation"),
                         [("cycle", "A", "onehot"), ("epoch", "C", "features")])  # fmt: skip
def test_the_multi_agent_ppo_recipe_runs_an_iteration(steps, case, observation):
    from tensordict.nn import TensorDictModule
    from torchrl.collectors import Collector
    from torchrl.data import LazyTensorStorage, ReplayBuffer, SamplerWithoutReplacement
    from torchrl.envs import RewardSum, StepCounter, TransformedEnv
    from torchrl.envs.utils import check_env_specs
    from torchrl.modules import MaskedCategorical, MultiAgentMLP, ProbabilisticActor
    from torchrl.objectives import ClipPPOLoss, ValueEstimators

    from bodyexp.interfaces.torchrl_env import BatchedRobotEnv

    torch.manual_seed(0)
    s = Settings().replace(**{"case.name": case, "world.width": 1500})
    base = BatchedRobotEnv(s, batch=16, steps=steps, features=observation == "features")
    env = TransformedEnv(base, RewardSum(in_keys=[base.reward_key],
                                         out_keys=[("robot", "episode_reward")]))  # fmt: skip
    env.append_transform(StepCounter())
    check_env_specs(env)
    n = base.robots
    assert list(base.group_map) == ["robot"] and len(base.group_map["robot"]) == n
    obs_key = ("robot", observation)
    width = env.observation_spec[obs_key].shape[-1]
    n_act = env.full_action_spec[base.action_key].space.n

    policy_net = MultiAgentMLP(n_agent_inputs=width, n_agent_outputs=n_act, n_agents=n,
                               centralized=False, share_params=True, depth=2, num_cells=32,
                               activation_class=torch.nn.Tanh)  # fmt: skip
    policy_module = TensorDictModule(policy_net, in_keys=[obs_key],
                                     out_keys=[("robot", "logits")])  # fmt: skip
    policy = ProbabilisticActor(
        module=policy_module,
        spec=env.full_action_spec[base.action_key],
        in_keys={"logits": ("robot", "logits"), "mask": ("robot", "action_mask")},
        out_keys=[base.action_key],
        distribution_class=MaskedCategorical,
        return_log_prob=True,
    )
    critic_net = MultiAgentMLP(n_agent_inputs=width, n_agent_outputs=1, n_agents=n,
                               centralized=True, share_params=True, depth=2, num_cells=32,
                               activation_class=torch.nn.Tanh)  # fmt: skip
    critic = TensorDictModule(critic_net, in_keys=[obs_key], out_keys=[("robot", "state_value")])

    frames = 16 * 20
    collector = Collector(env, policy, frames_per_batch=frames, total_frames=frames,
                          auto_register_policy_transforms=False)  # fmt: skip
    buffer = ReplayBuffer(storage=LazyTensorStorage(frames), sampler=SamplerWithoutReplacement(),
                          batch_size=64)  # fmt: skip
    loss = ClipPPOLoss(actor_network=policy, critic_network=critic, clip_epsilon=0.2,
                       entropy_coeff=1e-3, normalize_advantage=False)  # fmt: skip
    loss.set_keys(reward=base.reward_key, action=base.action_key, value=("robot", "state_value"),
                  done=("robot", "done"), terminated=("robot", "terminated"))  # fmt: skip
    loss.make_value_estimator(ValueEstimators.GAE, gamma=0.9, lmbda=0.9)
    optim = torch.optim.Adam(loss.parameters(), 3e-4)

    iterations = 0
    for data in collector:
        # the tutorial's step: the done flags expanded to the robots' shape
        for key in ("done", "terminated"):
            data.set(("next", "robot", key), data.get(("next", key)).unsqueeze(-1).expand(
                data.get_item_shape(("next", base.reward_key))))  # fmt: skip
        with torch.no_grad():
            loss.value_estimator(data, params=loss.critic_network_params,
                                 target_params=loss.target_critic_network_params)  # fmt: skip
        buffer.extend(data.reshape(-1))
        before = [p.detach().clone() for p in loss.parameters()]
        for _ in range(frames // 64):
            parts = loss(buffer.sample())
            total = parts["loss_objective"] + parts["loss_critic"] + parts["loss_entropy"]
            optim.zero_grad()
            total.backward()
            optim.step()
            assert torch.isfinite(total)
        assert any((p != q).any() for p, q in zip(loss.parameters(), before, strict=True))
        iterations += 1
        # where a robot does not decide its action is not read: the mask leaves it none
        # but action 0, with log-probability 0
        mask = data["robot", "action_mask"]
        quiet = ~mask[..., 1:].any(-1)
        assert (data[base.action_key][quiet] == 0).all()
        assert torch.allclose(data["robot", "action_log_prob"][quiet], torch.tensor(0.0))
        assert quiet.any() and (~quiet).any()
    collector.shutdown()
    assert iterations == 1

"""The value-factorisation learner: its TD target is the SMDP's (gamma to the power of a
decision epoch's cycles), requests are answered by the action adjustment function over
the network's values, and settings it cannot honour are refused."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchrl")

from bodyexp import Settings, run  # noqa: E402
from bodyexp.model.errors import SettingsError  # noqa: E402


def _joint_step(cycles: int, terminated: bool, n: int = 2, width: int = 3, n_act: int = 4):
    from tensordict import TensorDict

    obs = torch.zeros(1, n, width)
    mask = torch.ones(1, n, n_act, dtype=torch.bool)
    return TensorDict({
        "agents": TensorDict({"observation": obs, "action_mask": mask,
                              "action": torch.zeros(1, n, dtype=torch.int64)}, [1, n]),
        "steps_to_next_obs": torch.tensor([[float(cycles)]]),
        "next": {"agents": TensorDict({"observation": obs, "action_mask": mask}, [1, n]),
                 "reward": torch.tensor([[0.3]]), "done": torch.tensor([[terminated]]),
                 "terminated": torch.tensor([[terminated]])},
    }, [1])  # fmt: skip


@pytest.mark.parametrize(("cycles", "terminated"), [(3, False), (1, False), (5, True)])
def test_the_team_target_discounts_by_gamma_to_the_epochs_cycles(cycles, terminated):
    """With every robot's value c everywhere, the team's value is n c, and the loss is
    Huber(n c - (R + gamma^N n c)), or Huber(n c - R) where the trial ended: N the
    epoch's cycles, read from ``steps_to_next_obs``."""
    from torchrl.objectives import HardUpdate, QMixerLoss, ValueEstimators

    from bodyexp.model.learners.vdn import Team

    n, c, gamma, reward = 2, 0.2, 0.9, 0.3
    team = Team(3, 8, 4, n, torch.device("cpu"))
    with torch.no_grad():
        for layer in team.net.modules():
            if isinstance(layer, torch.nn.Linear):
                layer.weight.zero_()
                layer.bias.zero_()
        team.net[-1].bias.fill_(c)
    loss = QMixerLoss(team.local, team.mixer, delay_value=True, loss_function="smooth_l1",
                      action_space="categorical")  # fmt: skip
    loss.make_value_estimator(ValueEstimators.TD0, gamma=gamma)
    HardUpdate(loss, value_network_update_interval=10)  # as the learner's
    got = loss(_joint_step(cycles, terminated))["loss"].item()
    target = reward + (0 if terminated else gamma**cycles * n * c)
    diff = abs(n * c - target)
    want = 0.5 * diff**2 if diff < 1 else diff - 0.5
    assert got == pytest.approx(want, rel=1e-5)


def _short(**changes):
    s = {"learning.learner": "vdn", "case.name": "A", "run.trials": 150, "vdn.worlds": 8,
         "vdn.warmup": 64, "vdn.batch": 32, "world.width": 1500}  # fmt: skip
    return Settings().replace(**{**s, **changes})


@pytest.mark.parametrize("rule", ["always", "never"])
def test_requests_are_answered_by_the_adjustment_function(rule):
    """Under ``adjustment.rule = always`` every request a robot answers is obeyed; under
    ``never`` requests are refused (a request counts as accepted wherever the robot's
    action is the requested move, its own choice too, as the trial loop counts it): the
    learner answers through the paper's adjustment function."""
    r = run(_short(**{"adjustment.rule": rule}), 0)
    rec = r.records
    accepted = sum(int(rec[f"requests_accepted_{i}"].sum()) for i in range(2))
    refused = sum(int(rec[f"requests_refused_{i}"].sum()) for i in range(2))
    assert accepted + refused > 0
    assert (refused == 0) if rule == "always" else (refused > 0)


def test_a_request_carrying_a_value_is_refused_naming_the_rules_it_takes():
    with pytest.raises(SettingsError, match=r"adjustment\.rule = 'joint' .* boltzmann, greedy"):
        run(_short(**{"adjustment.rule": "joint"}), 0)


def test_a_missing_cuda_device_is_named():
    if torch.cuda.is_available():
        pytest.skip("a CUDA device is present")
    with pytest.raises(SettingsError, match=r"vdn\.device = 'cuda'"):
        run(_short(**{"vdn.device": "cuda"}), 0)


def test_the_learned_network_is_one_q_table_of_every_state():
    """``RunResult.q`` is the network's values of every Table 2 state, the table the
    evaluation plays."""
    from bodyexp.model.learners.networks import Encoder
    from bodyexp.model.loop.spaces import n_states, state_shape

    s = _short()
    r = run(s, 0)
    assert r.q.shape == (1, n_states(s), 10)
    with torch.no_grad():
        q = r.network(Encoder(state_shape(s), 0, torch.device("cpu"))(np.arange(n_states(s))))
    assert np.allclose(r.q[0], q.double().numpy())

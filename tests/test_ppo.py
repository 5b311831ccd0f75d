"""The PPO learner: its advantages use the decision epochs' own discounts (gamma to the
power of each epoch's cycles), its device setting is refused where it cannot be used and
used where it can."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchrl")

from bodyexp import Settings, run  # noqa: E402


def test_gae_with_the_epochs_discounts_gives_the_smdp_return():
    """With lambda = 1 and a zero critic, TorchRL's GAE (as the learner calls it) gives at
    each epoch the discounted return of the rest of the trial, each epoch's rewards
    discounted by gamma to the cycles before it: Eq. 1 over the whole trial."""
    from torchrl.objectives.value.functional import vec_generalized_advantage_estimate

    gamma = 0.9
    cycles = np.array([3, 1, 5, 2])  # an epoch's length in cycles
    gained = np.array([0.5, -0.2, 1.0, 0.3])  # its rewards discounted to its start
    g = torch.tensor(gamma**cycles, dtype=torch.float64).reshape(1, 4, 1)
    r = torch.tensor(gained).reshape(1, 4, 1)
    zero = torch.zeros(1, 4, 1, dtype=torch.float64)
    done = torch.tensor([False, False, False, True]).reshape(1, 4, 1)
    adv, target = vec_generalized_advantage_estimate(g, 1.0, zero, zero, r, done, done)
    start = np.concatenate([[0], np.cumsum(cycles)[:-1]])
    for k in range(4):
        want = sum(gained[j] * gamma ** (start[j] - start[k]) for j in range(k, 4))
        assert adv[0, k, 0].item() == pytest.approx(want, rel=1e-12)
        assert target[0, k, 0].item() == pytest.approx(want, rel=1e-12)  # the value's 0


def test_a_missing_cuda_device_is_named():
    if torch.cuda.is_available():
        pytest.skip("a CUDA device is present")
    from bodyexp.model.config import SettingsError

    s = Settings().replace(**{"learning.learner": "ppo", "ppo.device": "cuda",
                              "run.trials": 20})  # fmt: skip
    with pytest.raises(SettingsError, match=r"ppo\.device = 'cuda'"):
        run(s, 0)


@pytest.mark.skipif(not torch.cuda.is_available(), reason="no CUDA device here")
@pytest.mark.parametrize("learner", ["dqn", "ppo"])
def test_the_networks_train_on_a_cuda_device(learner):
    key = "deep.device" if learner == "dqn" else "ppo.device"
    s = Settings().replace(**{"learning.learner": learner, key: "cuda", "run.trials": 200,
                              "world.width": 2400})  # fmt: skip
    r = run(s, 0)
    assert len(r.records) == 200


@pytest.mark.parametrize("activation", ["tanh", "relu"])
def test_the_activation_setting_is_the_networks(activation):
    """``ppo.activation`` is the activation of both hidden layers of the policy and of
    the critic, and a run with either learns its runs' numbers the same way twice."""
    s = Settings().replace(**{"learning.learner": "ppo", "ppo.activation": activation,
                              "ppo.worlds": 8, "run.trials": 16, "run.max_steps": 200,
                              "world.width": 2400})  # fmt: skip
    r = run(s, 0)
    kind = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}[activation]
    for net in (r.policy.actor.module[0].module, r.policy.critic.module):
        acts = [m for m in net.modules() if isinstance(m, (torch.nn.Tanh, torch.nn.ReLU))]
        assert len(acts) == 2 and all(isinstance(m, kind) for m in acts)
    again = run(s, 0)
    assert np.array_equal(r.records["steps"], again.records["steps"])


def test_a_policy_is_scored_both_ways_and_both_are_stored(tmp_path):
    """A policy learner's run is evaluated with its most probable actions ("greedy") and
    with its own draws ("sampled"); a sweep stores both plays, a table's run one."""
    from bodyexp.experiments.spec import parse_spec
    from bodyexp.experiments.storage.store import Store
    from bodyexp.experiments.sweeps.sweep import run_sweep

    s = Settings().replace(**{"learning.learner": "ppo", "ppo.worlds": 8, "run.trials": 16,
                              "run.max_steps": 200, "world.width": 2400,
                              "run.evaluation_trials": 12})  # fmt: skip
    r = run(s, 0)
    assert r.evaluation.trials == r.sampled.trials == 12
    assert run(s, 0).sampled == r.sampled  # its draws are seeded
    table = run(Settings().replace(**{"run.trials": 16, "run.evaluation_trials": 12}), 0)
    assert table.evaluation.trials == 12 and table.sampled is None
    spec = parse_spec({"sweep": {"name": "both", "world": "straightway", "widths": [2400],
                                 "cases": ["C"], "runs": 1, "trials": 16,
                                 "axes": {"learning.learner": ["q-table", "ppo"]}},
                       "settings": {"run.evaluation_trials": 12, "run.max_steps": 200,
                                    "ppo.worlds": 8}})  # fmt: skip
    with Store(tmp_path / "x.db") as st:
        run_sweep(spec, st, workers=1, progress=False)
        rows = {r.settings["learning"]["learner"]: r for r in st.runs()}
        plays = dict(
            st.db.execute(
                "SELECT r.case_name || ' ' || e.play, count(*) FROM "
                "evaluations e JOIN runs r ON r.id = e.run_id GROUP BY 1"
            )
        )
    assert rows["ppo"]["eval_trials"] == rows["ppo"]["eval_sampled_trials"] == 12
    assert rows["q-table"]["eval_trials"] == 12 and rows["q-table"]["eval_sampled_trials"] is None
    assert plays == {"C greedy": 2, "C sampled": 1}

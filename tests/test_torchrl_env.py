"""The batched world as a TorchRL env: TorchRL's own spec check, and equality with B
single PettingZoo envs world by world and step by step (through TorchRL's step and
partial reset)."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")
pytest.importorskip("torchrl")
pytest.importorskip("pettingzoo")

from bodyexp import Settings  # noqa: E402

# each test compiles the batched world's step (tens of seconds with an empty cache)
pytestmark = pytest.mark.slow


def _env(settings, batch, **kwargs):
    from bodyexp.interfaces.torchrl_env import BatchedRobotEnv

    return BatchedRobotEnv(settings, batch=batch, **kwargs)


@pytest.mark.parametrize(("case", "scenario", "robots", "steps"),
                         [("A", "straightway", 0, "cycle"), ("D", "crossroad-4", 0, "epoch"),
                          ("B", "circle-6", 3, "cycle"),
                          ("C", "circle-6", 4, "epoch")])  # fmt: skip
def test_torchrl_checks_the_env_specs(case, scenario, robots, steps):
    from torchrl.envs.utils import check_env_specs

    s = Settings().replace(**{"case.name": case, "world.name": scenario, "world.width": 1200,
                              "world.robots": robots})  # fmt: skip
    env = _env(s, 5, steps=steps, features=True)
    check_env_specs(env)
    td = env.rollout(40, break_when_any_done=False)
    assert td["next", "robot", "observation"].shape == (5, 40, env.robots)
    assert td["next", "robot", "reward"].shape == (5, 40, env.robots, 1)
    assert td["next", "robot", "reward"].dtype == torch.float32
    # the one-hot state is the flat index's components
    from bodyexp.model.loop.spaces import state_shape

    shape = state_shape(env.settings)
    idx = td["robot", "observation"].reshape(-1).numpy()
    comps = np.stack(np.unravel_index(idx, shape), 1) + np.cumsum((0, *shape[:-1]))
    hot = td["robot", "onehot"].reshape(idx.size, -1).numpy()
    assert (hot.sum(1) == len(shape)).all()
    assert (np.take_along_axis(hot, comps, 1) == 1).all()
    assert (td["robot", "features"][..., : hot.shape[1]] == td["robot", "onehot"]).all()
    # every action where the robot decides, action 0 alone where it does not
    mask, decision = td["robot", "action_mask"], td["robot", "decision"]
    assert (mask[..., 0]).all() and (mask[..., 1:].all(-1) == decision).all()
    assert (mask[..., 1:].any(-1) == decision).all()
    if steps == "epoch":  # options' rewards only where an option ended
        ended = td["next", "robot", "option_ended"]
        assert (td["next", "robot", "reward"][..., 0][~ended] == 0).all()
        assert (td["next", "robot", "duration"][ended] >= 1).all()


@pytest.mark.parametrize("steps", ["cycle", "epoch"])
def test_every_spec_indexes_to_one_world_and_one_robot(steps):
    """The specs are TorchRL's batched specs of a [B] env with a [B, n] group: indexing
    them to one world (``*_spec_unbatched``, as BenchMARL and the collectors read them)
    and to one robot keeps every entry's per-robot shape, and one world's rollout is in
    the unbatched specs."""
    env = _env(Settings().replace(**{"case.name": "A"}), 3, steps=steps, features=True)
    one = env.full_observation_spec_unbatched
    td = env.rollout(5, break_when_any_done=False)
    for key, spec in env.full_observation_spec["robot"].items():
        assert one["robot", key].shape == spec.shape[1:], key
        assert spec[0][0].shape == spec.shape[2:], key  # robot 0 of world 0
        assert one["robot", key].is_in(td[0, 0]["robot", key]), key
    for spec in (env.full_action_spec_unbatched, env.full_reward_spec_unbatched,
                 env.full_done_spec_unbatched):  # fmt: skip
        for key, leaf in spec.items(True, True):
            assert leaf.is_in(td[0, 0]["next"][key] if key != ("robot", "action")
                              else td[0, 0][key]), key  # fmt: skip


@pytest.mark.parametrize("steps", ["cycle", "epoch"])
def test_a_finished_world_stepped_without_a_reset_stays_done_with_no_reward(steps):
    env = _env(Settings().replace(**{"world.width": 800}), 3, steps=steps)
    td = env.reset()
    td["robot", "action"] = torch.zeros((3, env.robots), dtype=torch.int64)
    for _ in range(400):  # straight at each other: each world's trial ends in a collision
        td = env.step(td)
        if td["next", "done"].all():
            break
        td = td["next"].clone()
        td["robot", "action"] = torch.zeros((3, env.robots), dtype=torch.int64)
    assert td["next", "done"].all()
    again = td["next"].clone()
    again["robot", "action"] = torch.zeros((3, env.robots), dtype=torch.int64)
    out = env.step(again)["next"]
    assert out["done"].all() and out["terminated"].all()
    assert (out["robot", "reward"] == 0).all()


@pytest.mark.parametrize("case", ["A", "D"])
def test_the_torchrl_env_equals_single_envs_with_resets(case):
    from bodyexp.interfaces.env import parallel_env

    s = Settings().replace(**{"case.name": case, "world.width": 900})
    nb = 4
    env = _env(s, nb)
    singles = [parallel_env(s, flat_observation=True) for _ in range(nb)]
    names = singles[0].possible_agents
    td = env.reset()
    obs = [e.reset(seed=b)[0] for b, e in enumerate(singles)]
    rng = np.random.default_rng(3)
    resets = 0
    for _ in range(600):
        for b in range(nb):
            assert td["robot", "observation"][b].tolist() == [obs[b][a] for a in names]
        actions = rng.integers(0, env.world.n_actions, size=(nb, env.robots))
        td["robot", "action"] = torch.from_numpy(actions)
        out, td = env.step_and_maybe_reset(td)
        nxt = out["next"]
        for b, e in enumerate(singles):
            o, r, _, _, _ = e.step({a: int(actions[b, i]) for i, a in enumerate(names)
                                           if a in e.agents})  # fmt: skip
            for i, a in enumerate(names):
                if a in o:
                    assert nxt["robot", "observation"][b, i].item() == o[a]
                    assert nxt["robot", "reward"][b, i, 0].item() == np.float32(r[a])
            assert bool(nxt["done"][b, 0]) == (not e.agents)
            if not e.agents:  # TorchRL reset this world alone; so does the single env
                obs[b] = e.reset()[0]
                resets += 1
            else:
                obs[b] = {a: (o[a] if a in o else obs[b][a]) for a in names}
    assert resets >= 2  # worlds ended and were reset on their own


def test_a_partial_reset_resets_the_flagged_worlds_only():
    from tensordict import TensorDict

    env = _env(Settings(), 3)
    env.reset()
    for _ in range(5):
        env.world.step(np.zeros((3, 2), dtype=np.int64))
    moved = env.world.rf.copy()
    flags = torch.tensor([[True], [False], [False]])
    env.reset(TensorDict({"_reset": flags}, batch_size=[3]))
    assert (env.world.steps == [0, 5, 5]).all()
    assert (env.world.rf[1:] == moved[1:]).all() and (env.world.rf[0] != moved[0]).any()


@pytest.mark.parametrize("case", ["A", "B"])
def test_the_env_s_partial_reset_equals_torchrl_s_generic_one(case):
    """``BatchedRobotEnv.maybe_reset`` (the reset's output replaces the input whole) gives
    what TorchRL's ``EnvBase.maybe_reset`` (the entries merged under the reset mask) gives,
    step after step of a rollout in which worlds end at different steps."""
    from tensordict import assert_close
    from torchrl.envs import EnvBase
    from torchrl.envs.utils import step_mdp

    s = Settings().replace(**{"case.name": case, "world.width": 900})
    ours, generic = _env(s, 6), _env(s, 6)
    a, b = ours.reset(), generic.reset()
    rng = np.random.default_rng(1)
    resets = 0
    for _ in range(300):
        actions = torch.from_numpy(rng.integers(0, ours.world.n_actions, size=(6, ours.robots)))
        a["robot", "action"] = actions
        b["robot", "action"] = actions.clone()
        a = step_mdp(ours.step(a))
        b = step_mdp(generic.step(b))
        resets += int(a["done"].sum())
        a = ours.maybe_reset(a)
        b = EnvBase.maybe_reset(generic, b)
        # entries the reset does not write (the step's action and reward) stay in the
        # input; TorchRL's merge zeroes them where it reset
        stale = (("robot", "action"), ("robot", "reward"))
        assert_close(a.exclude(*stale), b.exclude(*stale))
        assert not a["done"].any()
    assert resets >= 6


@pytest.mark.parametrize(("case", "steps"), [("A", "cycle"), ("C", "cycle"), ("A", "epoch")])
def test_the_env_s_step_and_reset_in_one_equals_torchrl_s_generic_one(case, steps):
    """``BatchedRobotEnv.step_and_maybe_reset`` (one pass over the world's results, the next
    root built from them) gives both results TorchRL's ``EnvBase.step_and_maybe_reset``
    (``step``, ``step_mdp``, ``maybe_reset``) gives, entries of the policy's own included,
    step after step of a rollout in which worlds end at different steps; and an input it
    does not cover (a partial step) takes TorchRL's path."""
    from tensordict import assert_close
    from torchrl.envs import EnvBase

    s = Settings().replace(**{"case.name": case, "world.width": 900})
    ours, generic = _env(s, 6, steps=steps), _env(s, 6, steps=steps)
    a, b = ours.reset(), generic.reset()
    rng = np.random.default_rng(2)
    resets = 0
    for k in range(300):
        actions = torch.from_numpy(rng.integers(0, ours.world.n_actions, size=(6, ours.robots)))
        for td in (a, b):
            td["robot", "action"] = actions.clone()
            td["robot", "logits"] = torch.full((6, ours.robots), float(k))
            td["policy_step"] = torch.full((6,), k)
        out_a, a = ours.step_and_maybe_reset(a)
        out_b, b = EnvBase.step_and_maybe_reset(generic, b)
        resets += int(out_a["next", "done"].sum())
        assert_close(out_a, out_b)
        assert set(a.keys(True, True)) == set(b.keys(True, True))
        # the action stays where a world was reset; TorchRL's merge zeroes it there
        assert_close(a.exclude(("robot", "action")), b.exclude(("robot", "action")))
        assert not a["done"].any()
    assert resets >= 6
    for td in (a, b):
        td["_step"] = torch.tensor([True, False, True, True, True, True])
    out_a, a = ours.step_and_maybe_reset(a)
    out_b, b = EnvBase.step_and_maybe_reset(generic, b)
    assert_close(out_a, out_b)
    assert_close(a, b)

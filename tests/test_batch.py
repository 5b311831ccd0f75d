"""The batched world equals B single environments, world by world and step by step."""

import numpy as np
import pytest

from bodyexp import Settings
from bodyexp.model.loop.batch import BatchedWorld
from bodyexp.model.loop.kernel import NO_EVENT
from bodyexp.model.schemes.registry import NAMES
from bodyexp.model.words import RUNNING

pytest.importorskip("pettingzoo")


# Every registered scheme, each in one of these scenes in turn (a new scheme is tested
# without editing the test), and requests among more robots.
SCENES = [("straightway", 800, 0), ("crossroad", 1200, 0), ("straightway", 1500, 0),
          ("circle-6", 1500, 4)]  # fmt: skip


@pytest.mark.parametrize(("case", "scenario", "width", "robots"),
                         [(name, *SCENES[k % len(SCENES)]) for k, name in enumerate(NAMES)]
                         + [("A", "circle-6", 1500, 4)])  # fmt: skip
@pytest.mark.slow
def test_the_batched_world_equals_single_envs(case, scenario, width, robots):
    from bodyexp.interfaces.env import parallel_env

    s = Settings().replace(**{"case.name": case, "world.name": scenario, "world.width": width,
                              "world.robots": robots})  # fmt: skip
    nb = 6
    batch = BatchedWorld(s, nb)
    envs = [parallel_env(s) for _ in range(nb)]
    obs = [env.reset(seed=b)[0] for b, env in enumerate(envs)]
    names = envs[0].possible_agents
    for b, env in enumerate(envs):
        assert [int(np.ravel_multi_index(obs[b][a], env._shape)) for a in names] == list(
            batch.state[b])  # fmt: skip
    rng = np.random.default_rng(7)
    done = np.zeros(nb, dtype=bool)
    steps = 0
    while not done.all() and steps < 400:
        actions = rng.integers(0, batch.n_actions, size=(nb, batch.robots))
        decision = batch.decision.copy()
        batch.step(actions)
        steps += 1
        for b, env in enumerate(envs):
            if done[b]:
                continue
            o, r, term, trunc, info = env.step(
                {a: int(actions[b, i]) for i, a in enumerate(names) if a in env.agents}
            )
            for i, a in enumerate(names):
                if a not in o:
                    continue
                assert info[a]["executed"] == (int(actions[b, i]) if decision[b, i] else -1)
                assert int(np.ravel_multi_index(o[a], env._shape)) == batch.state[b, i]
                assert r[a] == batch.reward[b, i]
                assert term[a] == (batch.event[b, i] != NO_EVENT)
                # the trial ended for another reason than its own event: cut short
                assert trunc[a] == (batch.status[b] != RUNNING and batch.event[b, i] == NO_EVENT)
            ended = not env.agents
            assert ended == (batch.status[b] != RUNNING), (b, steps)
            assert (env.rf == batch.rf[b]).all() and (env.ri == batch.ri[b]).all()
            done[b] = ended
    assert done.any()
    # a finished world is not stepped until it is reset
    before = batch.rf[done].copy()
    batch.step(np.zeros((nb, batch.robots), dtype=np.int64))
    assert (batch.rf[done] == before).all()
    batch.reset(done)
    assert (batch.status[done] == RUNNING).all() and (batch.steps[done] == 0).all()


@pytest.mark.slow
def test_bad_batches_and_actions_are_refused():
    s = Settings()
    with pytest.raises(ValueError, match="batch = 0"):
        BatchedWorld(s, 0)
    w = BatchedWorld(s, 3)
    with pytest.raises(ValueError, match=r"\(3, 2\)"):
        w.step(np.zeros((2, 2)))
    with pytest.raises(ValueError, match=r"0\.\.9"):
        w.step(np.full((3, 2), 10))

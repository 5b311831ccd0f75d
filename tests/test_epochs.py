"""The decision-epoch view equals the per-cycle world summed over each option: the same
options (reward discounted as Eq. 1, duration, event, state at the end), world by world,
with the same actions at the same decisions."""

import numpy as np
import pytest

from bodyexp import Settings
from bodyexp.model.loop.batch import BatchedWorld
from bodyexp.model.loop.epochs import EpochWorld
from bodyexp.model.loop.kernel import NO_EVENT
from bodyexp.model.words import RUNNING

# compiles the batched world's step and the epoch's (tens of seconds with an empty cache)
pytestmark = pytest.mark.slow


def _options_by_cycles(s, nb, table, trials):
    """Each robot's options, summed here from the per-cycle world's rewards."""
    w = BatchedWorld(s, nb)
    gamma = s.learning.gamma
    n = w.robots
    k = np.zeros((nb, n), np.int64)
    open_ = np.zeros((nb, n), bool)
    acc = np.zeros((nb, n))
    g = np.ones((nb, n))
    dur = np.zeros((nb, n), np.int64)
    out = [[[] for _ in range(n)] for _ in range(nb)]
    done = np.zeros(nb, np.int64)
    ret, t = np.zeros((nb, n)), np.zeros(nb, np.int64)
    returns = [[] for _ in range(nb)]  # each trial's discounted return per robot
    while (done < trials).any():
        dec = w.decision
        actions = np.zeros((nb, n), np.int64)
        for b, i in zip(*np.nonzero(dec), strict=True):
            actions[b, i] = table[b, i, k[b, i] % table.shape[2]]
            k[b, i] += 1
            open_[b, i], acc[b, i], g[b, i], dur[b, i] = True, 0.0, 1.0, 0
        w.step(actions)
        ret += gamma ** t[:, None] * w.reward
        t += 1
        now = w.decision
        for b in range(nb):
            if done[b] >= trials:
                continue
            for i in range(n):
                if not open_[b, i]:
                    continue
                acc[b, i] += g[b, i] * w.reward[b, i]
                g[b, i] *= gamma
                dur[b, i] += 1
                ev = w.event[b, i]
                if ev != NO_EVENT or w.status[b] != RUNNING or now[b, i]:
                    out[b][i].append((acc[b, i], dur[b, i], g[b, i], ev, w.state[b, i],
                                      int(w.steps[b])))  # fmt: skip
                    open_[b, i] = False
        ended = w.status != RUNNING
        for b in np.flatnonzero(ended):
            returns[b].append(ret[b].copy())
        ret[ended], t[ended] = 0.0, 0
        done += ended
        w.reset(ended)
        open_[ended] = False
    return out, returns


def _options_by_epochs(s, nb, table, trials):
    e = EpochWorld(s, nb)
    n = e.robots
    k = np.zeros((nb, n), np.int64)
    out = [[[] for _ in range(n)] for _ in range(nb)]
    done = np.zeros(nb, np.int64)
    epochs = cycles = 0
    ret, disc = np.zeros((nb, n)), np.ones(nb)
    returns = [[] for _ in range(nb)]
    while (done < trials).any():
        dec = e.decision
        actions = np.zeros((nb, n), np.int64)
        for b, i in zip(*np.nonzero(dec), strict=True):
            actions[b, i] = table[b, i, k[b, i] % table.shape[2]]
            k[b, i] += 1
        taken = e.step(actions)
        ret += disc[:, None] * e.gained  # Eq. 1 over the epochs, by their discounts
        disc *= e.passed
        epochs += 1
        cycles += int(e.cycles.sum())
        assert taken >= e.cycles.sum()  # robot-steps: at least one robot per cycle
        for b in range(nb):
            if done[b] >= trials:
                continue
            assert e.cycles[b] >= 1
            # an epoch ends where some robot's option ends; elsewhere no reward
            assert e.ended[b].any()
            assert (e.reward[b][~e.ended[b]] == 0).all() and (e.duration[b][~e.ended[b]] == 0).all()
            for i in np.flatnonzero(e.ended[b]):
                out[b][i].append((e.reward[b, i], e.duration[b, i], e.discount[b, i],
                                  e.event[b, i], e.state[b, i], int(e.world.steps[b])))  # fmt: skip
        ended = e.status != RUNNING
        for b in np.flatnonzero(ended):
            returns[b].append(ret[b].copy())
        ret[ended], disc[ended] = 0.0, 1.0
        done += ended
        e.reset(ended)
    return out, returns, epochs, cycles


@pytest.mark.parametrize(("case", "scenario", "width", "robots"),
                         [("A", "straightway", 900, 0), ("C", "crossroad", 1200, 0),
                          ("D", "circle-6", 1500, 3)])  # fmt: skip
def test_the_epoch_view_equals_the_cycles_summed_over_each_option(case, scenario, width, robots):
    s = Settings().replace(**{"case.name": case, "world.name": scenario, "world.width": width,
                              "world.robots": robots})  # fmt: skip
    nb, trials = 5, 4
    n_act = BatchedWorld(s, 1).n_actions
    # mostly keep (long options), some turns and requests: each robot's k-th decision
    weights = [0.6] + [0.4 / (n_act - 1)] * (n_act - 1)
    table = np.random.default_rng(11).choice(n_act, size=(nb, 8, 64), p=weights)
    by_cycles, ret_cycles = _options_by_cycles(s, nb, table, trials)
    by_epochs, ret_epochs, epochs, cycles = _options_by_epochs(s, nb, table, trials)
    # each trial's discounted return, from the cycles and from the epochs' sums
    for b in range(nb):
        n_trials = min(len(ret_cycles[b]), len(ret_epochs[b]))
        assert n_trials >= trials
        np.testing.assert_allclose(ret_epochs[b][:n_trials], ret_cycles[b][:n_trials],
                                   rtol=1e-12, atol=1e-12)  # fmt: skip
    options = 0
    for b in range(nb):
        for i in range(len(by_cycles[b])):
            a, e = by_cycles[b][i], by_epochs[b][i]
            assert len(a) == len(e), (b, i)
            for x, y in zip(a, e, strict=True):
                assert x[0] == pytest.approx(y[0], rel=1e-12, abs=1e-12)
                assert x[1:] == pytest.approx(y[1:], rel=1e-12)
            options += len(a)
    longer = [o for w in by_epochs for r in w for o in r if o[1] > 1]
    assert options > 50 and longer  # options of several cycles were summed
    assert epochs < cycles  # an epoch is several cycles


def test_a_finished_world_stepped_again_yields_nothing():
    s = Settings().replace(**{"world.width": 800})
    for world in (BatchedWorld(s, 3), EpochWorld(s, 3)):
        zeros = np.zeros((3, 2), np.int64)
        while (world.status == RUNNING).all():
            world.step(zeros)  # straight at each other: a collision ends every world
        status = world.status.copy()
        world.step(zeros)
        ended = status != RUNNING
        assert (world.status == status).all()
        assert (world.reward[ended] == 0).all() and (world.event[ended] == NO_EVENT).all()

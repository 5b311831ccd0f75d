"""The rich observation of the deep learner, by hand: vectors in the robot's own frame,
the nearest robots and walls first, zeros where there are fewer."""

import numpy as np
import pytest

from bodyexp.model.config import from_dict
from bodyexp.model.loop.batch import BatchedWorld
from bodyexp.model.loop.features import batch_features, feature_size
from bodyexp.model.loop.layout import HEAD, SPEED

pytestmark = pytest.mark.slow  # it compiles the batched world


def _features(world, neighbours=2, walls=2):
    m = world.model
    out = np.full((world.batch, world.robots, feature_size(neighbours, walls)), np.nan)
    batch_features(world.rf, world.ri, m.world.goals, m.world.segments, m.cos_t, m.sin_t,
                   m.p, neighbours, walls, out)  # fmt: skip
    return out[0]


def test_the_straightway_at_the_start_seen_by_each_robot():
    # robots at (500, 750) heading east and (2500, 750) heading west, 40 mm/s, each going
    # to the other's start; walls: the road's sides y = 0 and 1500 and its ends x = 0, 3000
    w = BatchedWorld(from_dict({"world": {"width": 1500}}), 1)
    f = _features(w)
    # goal 2000 mm ahead; full speed; the other robot 2000 mm ahead closing at 80 mm/s;
    # no third robot; the end wall 500 mm behind, then of the two sides 750 mm away the
    # one to the left (the first counterclockwise from ahead)
    want = [2, 0, 1, 2, 0, -2, 0, 1, 0, 0, 0, 0, 0, -0.5, 0, 1, 0, 0.75, 1]
    np.testing.assert_allclose(f[0], want, atol=1e-12)
    # the other robot's situation is the mirror image (turned by 180 degrees): the same
    # numbers, its left-hand side being the other wall
    np.testing.assert_allclose(f[1], want, atol=1e-12)


def test_a_turned_robot_sees_the_same_world_turned():
    w = BatchedWorld(from_dict({"world": {"width": 1500}}), 1)
    w.ri[0, 0, HEAD] = 2  # robot 0 heads north (90 degrees)
    w.rf[0, 1, SPEED] = 0.0  # robot 1 stands still
    f = _features(w, neighbours=1, walls=1)
    # the goal and the other robot 2000 mm to its right; its own 40 mm/s north is the
    # other's relative velocity of 40 mm/s backwards; the end wall x = 0 to its left
    np.testing.assert_allclose(f[0], [0, -2, 1, 0, -2, -1, 0, 1, 0, 0.5, 1], atol=1e-12)
    assert f.shape == (2, feature_size(1, 1)) == (2, 11)


def test_more_robots_are_taken_nearest_first():
    s = from_dict({"world": {"width": 1500, "robots": 4}})
    w = BatchedWorld(s, 1)
    f = _features(w, neighbours=3, walls=0)
    rel = w.rf[0, :, :2] - w.rf[0, 0, :2]
    d = np.hypot(*rel[1:].T)
    got = np.hypot(f[0, 3::5], f[0, 4::5]) * 1000.0
    np.testing.assert_allclose(got, np.sort(d), rtol=1e-12)
    assert (f[0, 7::5] == 1).all()

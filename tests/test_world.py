import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bodyexp import SettingsError, crossroad, straightway
from bodyexp.model.loop.layout import pack
from bodyexp.model.loop.sensing import sense_wall
from bodyexp.model.world.geometry import wall_distance
from helpers import settings as model_settings


def brute_force_wall_distance(world, x, y, n=4001):
    best = math.inf
    for ax, ay, bx, by in world.segments:
        t = np.linspace(0, 1, n)
        px, py = ax + t * (bx - ax), ay + t * (by - ay)
        best = min(best, float(np.min(np.hypot(px - x, py - y))))
    return best


def test_straightway_layout():
    w = straightway(1200)
    assert w.size == (3000.0, 1200.0)
    assert w.starts.tolist() == [[500, 600], [2500, 600]]
    assert w.goals.tolist() == [[2500, 600], [500, 600]]
    assert w.headings.tolist() == [0, 180]
    assert len(w.segments) == 4 and len(w.blocks) == 0


def test_crossroad_layout():
    w = crossroad(1000)
    assert w.size == (3000.0, 3000.0)
    assert len(w.blocks) == 4
    assert w.blocks[0].tolist() == [0, 0, 1000, 1000]
    assert w.starts.tolist() == [[500, 1500], [2500, 1500]]
    # open square at full width: the same walls as a 3000-wide straightway
    open_sq = crossroad(3000)
    assert len(open_sq.blocks) == 0

    def edges(w):  # segments as undirected edges
        return sorted(tuple(sorted([(a, b), (c, d)])) for a, b, c, d in w.segments.tolist())

    assert edges(open_sq) == edges(straightway(3000))


def test_narrow_roads_are_refused():
    with pytest.raises(SettingsError, match=r"world\.width = 250 .*robot\.diameter"):
        straightway(250)
    with pytest.raises(SettingsError, match=r"world\.width"):
        crossroad(3200)
    with pytest.raises(SettingsError, match=r"world\.start_offset = 1400"):
        straightway(1000, start_offset=1400)


@settings(max_examples=60, deadline=None)
@given(
    width=st.sampled_from([600, 800, 1400, 2200, 3000]),
    fx=st.floats(0.02, 0.98),
    fy=st.floats(0.02, 0.98),
)
def test_nearest_wall_matches_brute_force_in_crossroads(width, fx, fy):
    w = crossroad(width)
    c = (3000 - width) / 2
    # a point on the horizontal road
    x, y = 3000 * fx, c + width * fy
    d = wall_distance(x, y, w.segments)
    assert d == pytest.approx(brute_force_wall_distance(w, x, y), abs=2.0)
    p = pack(model_settings(**{"world.name": "crossroad", "world.width": width}))
    d2, wp, wq, wr, ws = sense_wall(x, y, 0, w.segments, p)
    assert d2 == d and math.hypot(wp - wq, wr - ws) == pytest.approx(d)  # the offset itself


@settings(max_examples=60, deadline=None)
@given(width=st.floats(300, 3000), fx=st.floats(0, 1), fy=st.floats(0, 1))
def test_nearest_wall_in_straightway_is_the_nearest_side(width, fx, fy):
    w = straightway(width)
    x, y = 3000 * fx, width * fy
    d = wall_distance(x, y, w.segments)
    assert d == min(x, 3000 - x, y, width - y)  # exact: |difference| of an axis-aligned wall


def test_a_map_of_ones_own_runs_without_kernel_changes():
    from bodyexp import World, run
    from helpers import settings

    base = straightway(1500)
    pillar = np.array([[1400.0, 600.0, 1600.0, 900.0]])  # a block in the middle of the road
    edges = [(1400, 600, 1600, 600), (1600, 600, 1600, 900), (1600, 900, 1400, 900),
             (1400, 900, 1400, 600)]  # fmt: skip
    segs = np.vstack([base.segments, edges])
    world = World("pillar", base.size, pillar, segs, base.starts, base.goals, base.headings)
    # a non-contiguous copy of the same walls gives the same run
    strided = np.zeros((len(segs), 8))
    strided[:, ::2] = segs
    same = World("pillar", base.size, pillar, strided[:, ::2], base.starts, base.goals,
                 base.headings)  # fmt: skip
    s = settings(**{"run.trials": 200, "run.max_steps": 200, "run.stop_at_convergence": False})
    with_pillar = run(s, 0, world=world)
    without = run(s, 0)
    assert with_pillar.records.outcome_counts() != without.records.outcome_counts()
    np.testing.assert_array_equal(run(s, 0, world=same).q, with_pillar.q)
    # the pillar is a wall like any other: no robot ever gets into it (a collision is seen
    # at most one step of 40 mm after the centre comes within 150 mm)
    pillar_only = np.array(edges, dtype=float)
    for trial in (1, 50, 200):
        tr = run(s, 0, world=world, trajectory_of=trial).trajectory
        for i in (0, 1):
            for x, y in zip(tr[f"x_{i}"], tr[f"y_{i}"], strict=True):
                assert wall_distance(float(x), float(y), pillar_only) > 150 - 40 - 1e-9
    blocked = World("blocked", base.size, pillar, world.segments, np.array([[1500.0, 750.0],
                    [2500.0, 750.0]]), base.goals, base.headings)  # fmt: skip
    with pytest.raises(SettingsError, match=r"inside a wall|from a wall"):
        run(s, 0, world=blocked)

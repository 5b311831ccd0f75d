import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import settings as hsettings
from hypothesis import strategies as st

from bodyexp.layout import HEAD, SIGNAL, SPEED, sector_table, state_shape
from bodyexp.sensing import decode, encode, sector
from conftest import settings


def reference_sector(dx, dy, heading_deg, n, centred=True):
    """The sector by the definition, in degrees: sector k covers
    [k w - w/2, (k+1) w - w/2) counter-clockwise from the heading."""
    w = 360 / n
    rel = (math.degrees(math.atan2(dy, dx)) - heading_deg) % 360
    if centred:
        rel = (rel + w / 2) % 360
    return int(rel // w) % n


@hsettings(deadline=None)  # the first example compiles
@given(
    ang=st.floats(0, 360, exclude_max=True),
    heading=st.integers(0, 7),
    n=st.sampled_from([4, 6, 8]),
)
def test_sector_matches_the_definition_away_from_boundaries(ang, heading, n):
    w = 360 / n
    rel = (ang - 45 * heading + w / 2) % w
    if min(rel, w - rel) < 1e-6:
        return  # on a boundary rounding decides; see the boundary test
    dx, dy = math.cos(math.radians(ang)), math.sin(math.radians(ang))
    h = math.radians(45 * heading)
    got = sector(dx, dy, math.cos(h), math.sin(h), sector_table(n, True), 0, n)
    assert got == reference_sector(dx, dy, 45 * heading, n)


def test_sector_boundaries_and_orientation():
    c, s = 1.0, 0.0  # heading +x
    t6, t4, u6 = sector_table(6, True), sector_table(4, True), sector_table(6, False)
    assert sector(1, 0, c, s, t6, 0, 6) == 0  # straight ahead
    assert sector(-0.01, 1, c, s, t6, 0, 6) == 2  # left (counter-clockwise) past +90
    assert sector(0.01, 1, c, s, t6, 0, 6) == 1
    # exactly on a boundary: the sector that starts there (half-open, exact)
    assert sector(0, 1, c, s, t6, 0, 6) == 2 and sector(0, -1, c, s, t6, 0, 6) == 5
    assert sector(1, 1, c, s, t4, 0, 4) == 1 and sector(0, 0, c, s, t6, 0, 6) == 0
    assert sector(-1, 0, c, s, t6, 0, 6) == 3  # behind
    assert sector(-0.01, -1, c, s, t6, 0, 6) == 4  # right, past -90
    assert sector(1, math.tan(math.radians(29.9)), c, s, t6, 0, 6) == 0
    assert sector(1, math.tan(math.radians(30.1)), c, s, t6, 0, 6) == 1
    assert sector(1, -math.tan(math.radians(29.9)), c, s, t6, 0, 6) == 0
    assert sector(1, -math.tan(math.radians(30.1)), c, s, t6, 0, 6) == 5
    # walls: front / left / back / right, 90 each, front centred
    assert [sector(x, y, c, s, t4, 0, 4) for x, y in ((1, 0.9), (0.9, 1), (-1, 0), (0, -1))] == [
        0, 1, 2, 3]  # fmt: skip
    # uncentred: sector 0 starts at the heading
    assert sector(1, -0.01, c, s, u6, 0, 6) == 5 and sector(1, 0.01, c, s, u6, 0, 6) == 0


@pytest.mark.parametrize("case", ["A", "B", "C"])
def test_encode_decode_round_trip_covers_every_state(case):
    s = settings(**{"case.name": case})
    from bodyexp.layout import pack

    p = pack(s)
    shape = state_shape(s)
    out = np.zeros(6, dtype=np.int64)
    seen = set()
    for comps in np.ndindex(*shape):
        idx = encode(*comps, p)
        decode(idx, p, out)
        assert tuple(out) == comps
        seen.add(idx)
    assert seen == set(range(math.prod(shape)))
    assert len(seen) == {"A": 4320, "B": 4320, "C": 720}[case]


def components(sim, i):
    out = np.zeros(6, dtype=np.int64)
    decode(sim.observe(i), sim.p, out)
    return dict(zip(("size", "other", "goal", "wall", "comm", "fast"), out.tolist(), strict=True))


def test_observation_at_the_start_of_a_straightway(sim_factory):
    sim = sim_factory(**{"world.width": 1500})
    for i in range(2):
        c = components(sim, i)
        # face to face, 2000 apart: other robot small, ahead; goal ahead; the road's end
        # is exactly 500 behind (within range); no message; fast (40 mm/s)
        assert c == {"size": 0, "other": 0, "goal": 0, "wall": 2, "comm": 5, "fast": 1}


def test_observation_thresholds(sim_factory):
    sim = sim_factory(**{"world.width": 1500})
    sim.place(0, 1500, 750)
    sim.place(1, 2499, 750)  # 999 mm apart: large
    assert components(sim, 0)["size"] == 1
    sim.place(1, 2500, 750)  # 1000 mm: not below the threshold
    assert components(sim, 0)["size"] == 0
    assert components(sim, 0)["wall"] == 4  # nothing within 500
    sim.place(0, 1500, 1000)  # 500 from the upper wall, on its left
    assert components(sim, 0)["wall"] == 1
    sim.rf[0, SPEED] = 24.9
    assert components(sim, 0)["fast"] == 0
    sim.rf[0, SPEED] = 25.0
    assert components(sim, 0)["fast"] == 1
    sim.ri[0, HEAD] = 2  # now heading +y: the wall is in front, the goal to the right
    c = components(sim, 0)
    assert c["wall"] == 0 and c["goal"] == 4


def test_message_component_per_case(sim_factory):
    for case, expect_none in (("A", 5), ("B", 5), ("C", 0)):
        sim = sim_factory(**{"case.name": case})
        assert components(sim, 1)["comm"] == expect_none
        if case != "C":
            sim.ri[0, SIGNAL] = 3
            assert components(sim, 1)["comm"] == 3

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import settings as hsettings
from hypothesis import strategies as st

from bodyexp.model.loop.layout import HEAD, SIGNAL, SPEED, TARGET, boundary_table
from bodyexp.model.loop.sensing import decode, encode, sector, sector_from
from bodyexp.model.loop.spaces import state_shape
from helpers import settings


def reference_sector(dx, dy, heading_deg, n, centred=True):
    """The sector by the definition, in degrees: sector k covers
    [k w - w/2, (k+1) w - w/2) counter-clockwise from the heading."""
    w = 360 / n
    rel = (math.degrees(math.atan2(dy, dx)) - heading_deg) % 360
    if centred:
        rel = (rel + w / 2) % 360
    return int(rel // w) % n


def sec(dx, dy, n, heading=0, centred=True):
    """The kernel's sector of (dx, dy) from heading index ``heading`` (45 degrees each)."""
    return sector(dx, 0.0, dy, 0.0, heading, boundary_table(n, centred, 8), 0, n)


@hsettings(deadline=None)  # the first example compiles
@given(
    ang=st.floats(0, 360, exclude_max=True),
    heading=st.integers(0, 7),
    n=st.sampled_from([1, 2, 3, 4, 6, 8, 12]),
    centred=st.booleans(),
)
def test_sector_matches_the_definition_away_from_boundaries(ang, heading, n, centred):
    w = 360 / n
    rel = (ang - 45 * heading + (w / 2 if centred else 0)) % w
    if min(rel, w - rel) < 1e-6:
        return  # on a boundary; see the boundary tests and the exact oracle
    dx, dy = math.cos(math.radians(ang)), math.sin(math.radians(ang))
    assert sec(dx, dy, n, heading, centred) == reference_sector(dx, dy, 45 * heading, n, centred)


def test_sector_boundaries_and_orientation():
    # heading +x
    assert sec(1, 0, 6) == 0  # straight ahead
    assert sec(-0.01, 1, 6) == 2  # left (counter-clockwise) past +90
    assert sec(0.01, 1, 6) == 1
    # exactly on a boundary: the sector that starts there (half-open)
    assert sec(0, 1, 6) == 2 and sec(0, -1, 6) == 5
    assert sec(1, 1, 4) == 1 and sec(0, 0, 6) == 0
    assert sec(-1, 0, 6) == 3  # behind
    assert sec(-0.01, -1, 6) == 4  # right, past -90
    assert sec(1, math.tan(math.radians(29.9)), 6) == 0
    assert sec(1, math.tan(math.radians(30.1)), 6) == 1
    assert sec(1, -math.tan(math.radians(29.9)), 6) == 0
    assert sec(1, -math.tan(math.radians(30.1)), 6) == 5
    # walls: front / left / back / right, 90 each, front centred
    assert [sec(x, y, 4) for x, y in ((1, 0.9), (0.9, 1), (-1, 0), (0, -1))] == [0, 1, 2, 3]
    # uncentred: sector 0 starts at the heading
    assert sec(1, -0.01, 6, centred=False) == 5 and sec(1, 0.01, 6, centred=False) == 0
    # two sectors: left half-plane 0, right 1; on the boundary line, ahead is 0, behind 1
    assert sec(0, 1, 2, centred=False) == 0 and sec(0, -1, 2, centred=False) == 1
    assert sec(1, 0, 2, centred=False) == 0 and sec(-1, 0, 2, centred=False) == 1


@hsettings(deadline=None)
@given(
    dx=st.floats(-2, 2) | st.sampled_from([0.0, 1.0, -1.0, 1e-17, 0.5]),
    dy=st.floats(-2, 2) | st.sampled_from([0.0, 1.0, -1.0, 1e-17, 0.5]),
    heading=st.integers(0, 7),
    n=st.sampled_from([1, 2, 3, 4, 6, 8, 12]),
    centred=st.booleans(),
)
def test_the_guessed_sector_is_only_a_hint(dx, dy, heading, n, centred):
    """The sector found testing a guessed one first is the sector, whatever the guess:
    on boundaries, within rounding of them, and for the zero vector too."""
    table = boundary_table(n, centred, 8)
    want = sector(dx, 0.0, dy, 0.0, heading, table, 0, n)
    for guess in range(n):
        assert sector_from(dx, 0.0, dy, 0.0, heading, table, 0, n, guess) == want
    # a difference of two points that rounds onto a diagonal
    for q, s in ((0.0, 1e-17), (1e-17, 0.0)):
        want = sector(1.0, q, 1.0, s, heading, table, 0, n)
        assert [sector_from(1.0, q, 1.0, s, heading, table, 0, n, g) for g in range(n)] == \
            [want] * n  # fmt: skip


def test_diagonal_headings_put_axis_aligned_directions_on_boundaries():
    """Heading 45: straight up is at +45 relative, the start of 'left'; straight down is
    at -135 = 225, the start of 'right'. Heading 135: straight down is at 135, 'back'."""
    assert sec(0, 1, 4, heading=1) == 1 and sec(0, -1, 4, heading=1) == 3
    assert sec(0, -1, 4, heading=3) == 2 and sec(1, 0, 4, heading=3) == 3
    # a vector (1 - 0, 1 - 1e-17) is just below the diagonal, although both differences
    # round to 1.0: eight sectors of 45 from the heading, it is in sector 0, not 1
    table = boundary_table(8, False, 8)
    assert sector(1.0, 0.0, 1.0, 1e-17, 0, table, 0, 8) == 0
    assert sector(1.0, 1e-17, 1.0, 0.0, 0, table, 0, 8) == 1
    assert sector(1.0, 0.0, 1.0, 0.0, 0, table, 0, 8) == 1  # exactly on it


@pytest.mark.parametrize("case", ["A", "B", "C"])
def test_encode_decode_round_trip_covers_every_state(case):
    s = settings(**{"case.name": case})
    from bodyexp.model.loop.layout import pack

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
            sim.ri[0, TARGET] = 1  # a request is addressed; a move is broadcast
            assert components(sim, 1)["comm"] == 3

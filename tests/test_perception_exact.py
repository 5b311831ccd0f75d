"""Perception against an independent exact oracle (``perception_oracle.py``): zero
mismatches on random and boundary states of both maps."""

from __future__ import annotations

import numpy as np
import pytest

import perception_oracle as oracle
from bodyexp.model.loop.kernel import _sense_wall
from bodyexp.model.loop.layout import HEAD, N_RF, N_RI, SIGNAL, SPEED, X, Y
from bodyexp.model.loop.model import Model
from bodyexp.model.loop.sensing import decode, observe
from helpers import settings

COMPONENTS = ("size", "other", "goal", "wall", "comm", "fast")


class Kernel:
    """The kernel's perception of a placed pair of robots."""

    def __init__(self, s):
        self.model = Model.build(s)
        self.rf = np.zeros((2, N_RF))
        self.ri = np.zeros((2, N_RI), dtype=np.int64)
        self.out = np.zeros(6, dtype=np.int64)

    def components(self, pos, heads, speeds, signals=(-1, -1)):
        m = self.model
        for k in range(2):
            self.rf[k, X], self.rf[k, Y] = pos[k]
            self.rf[k, SPEED] = speeds[k]
            self.ri[k, HEAD] = heads[k]
            self.ri[k, SIGNAL] = signals[k]
        for k in range(2):
            _sense_wall(k, self.rf, self.ri, m.world.segments, m.p)
        res = []
        for k in range(2):
            decode(observe(k, self.rf, self.ri, m.world.goals, m.p), m.p, self.out)
            res.append(tuple(int(v) for v in self.out))
        return res


def mismatches(s, states, signals=(-1, -1)):
    """(state, robot, kernel, oracle) for every disagreement."""
    k = Kernel(s)
    world = k.model.world
    cfg = oracle.Perception(
        near=s.sensing.near_distance, wall_range=s.sensing.wall_range,
        fast=s.sensing.fast_speed, other_sectors=s.sensing.other_sectors,
        goal_sectors=s.sensing.goal_sectors, wall_sectors=s.sensing.wall_sectors,
        centred=s.sensing.sectors_centred, turn_step=s.robot.turn_step,
    )  # fmt: skip
    bad = []
    for pos, heads, speeds in states:
        got = k.components(pos, heads, speeds, signals)
        for i in range(2):
            want = oracle.state(i, pos, heads, speeds, world.goals, world.segments,
                                signals[1 - i], s.case.name, cfg)  # fmt: skip
            if got[i] != want:
                bad.append(((pos.tolist(), heads.tolist()), i, got[i], want))
    return bad


MAPS = [("straightway", 800), ("straightway", 1500), ("straightway", 3000),
        ("crossroad", 600), ("crossroad", 1400), ("crossroad", 2200)]  # fmt: skip


@pytest.mark.parametrize(("world", "width"), MAPS)
def test_perception_equals_the_exact_oracle(world, width):
    s = settings(**{"world.name": world, "world.width": width})
    w = Model.build(s).world
    rng = np.random.default_rng(width + (world == "crossroad"))
    states = oracle.random_states(w, 600, rng) + oracle.boundary_states(w, width)
    states += oracle.near_boundary_states(w, width, 600, rng)
    bad = mismatches(s, states)
    assert not bad, f"{len(bad)} of {2 * len(states)} differ, e.g. {bad[:3]}"


@pytest.mark.parametrize(
    "changes",
    [
        {"sensing.sectors_centred": False},
        {"sensing.other_sectors": 12, "sensing.goal_sectors": 4, "sensing.wall_sectors": 12},
        {"sensing.sectors_centred": False, "sensing.other_sectors": 8, "sensing.wall_sectors": 8},
        {"sensing.other_sectors": 4, "sensing.wall_sectors": 6, "robot.turn_step": 15.0},
        {"sensing.wall_range": 800.0, "sensing.near_distance": 600.0},
    ],
)
def test_perception_equals_the_oracle_for_other_sector_settings(changes):
    s = settings(**{"world.width": 900, **changes})
    w = Model.build(s).world
    rng = np.random.default_rng(7)
    heads = 360 // int(s.robot.turn_step)
    states = [(p, h % heads, v) for p, h, v in oracle.random_states(w, 300, rng)]
    states += [(p, h * heads // 8, v) for p, h, v in oracle.boundary_states(w, 900)]
    bad = mismatches(s, states)
    assert not bad, f"{len(bad)} of {2 * len(states)} differ, e.g. {bad[:3]}"


def test_the_boundary_states_do_lie_on_boundaries():
    """The boundary states exercise the half-open rule: many put the nearest wall point,
    or the other robot, exactly on a sector boundary (else the oracle test above would
    prove little)."""
    s = settings(**{"world.width": 800})
    w = Model.build(s).world
    states = oracle.boundary_states(w, 800)
    wall_on = other_on = 0
    for pos, heads, _ in states:
        x, y = pos[0]
        d2, offsets = oracle.nearest_wall_points(x, y, w.segments)
        rel = [(np.degrees(np.arctan2(float(oy), float(ox))) - 45 * heads[0]) % 90
               for ox, oy in offsets]  # fmt: skip
        wall_on += d2 <= 500**2 and any(abs(r - 45) < 1e-9 for r in rel)
        ox, oy = pos[1] - pos[0]
        # 6 centred sectors: boundaries at +-90 degrees relative to the heading
        other_on += abs((np.degrees(np.arctan2(oy, ox)) - 45 * heads[0]) % 180 - 90) < 1e-9
    assert wall_on > len(states) / 8 and other_on > len(states) / 16


def test_mirror_images_see_the_wall_alike():
    """Robot 0 and robot 1 on the centre line of a narrow road, facing each other: the
    two walls are equally near; both robots see the wall on the same side."""
    k = Kernel(settings(**{"world.width": 800}))
    pos = np.array([[1000.0, 400.0], [2000.0, 400.0]])
    a, b = k.components(pos, np.array([0, 4]), np.array([40.0, 40.0]))
    assert a[3] == b[3] == 1  # both: left (the lower sector of left and right)


def test_a_diagonal_heading_towards_a_wall_follows_the_half_open_rule():
    """The issue's example: straightway 800, heading 135, the wall point straight below
    at exactly 135 degrees relative: 'back', not 'left'."""
    k = Kernel(settings(**{"world.width": 800}))
    pos = np.array([[450.6070231881024, 174.343], [2500.0, 400.0]])
    a, _ = k.components(pos, np.array([3, 4]), np.array([40.0, 40.0]))
    assert COMPONENTS[3] == "wall" and a[3] == 2

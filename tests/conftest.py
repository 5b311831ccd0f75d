"""Shared fixtures: small settings and the state arrays of the compiled step functions."""

from __future__ import annotations

import numpy as np
import pytest

from bodyexp import Settings
from bodyexp.model.layout import N_LF, N_LI, N_RF, N_RI
from bodyexp.model.run import Model


def settings(**changes) -> Settings:
    """Default settings with dotted-key changes."""
    return Settings().replace(**changes)


class Sim:
    """The arrays of one trial, reset, for driving the compiled step functions."""

    def __init__(self, s: Settings):
        from bodyexp.model.kernel import reset

        self.model = Model.build(s)
        n = self.model.robots
        self.rf = np.zeros((n, N_RF))
        self.ri = np.zeros((n, N_RI), dtype=np.int64)
        self.li = np.zeros((n, N_LI), dtype=np.int64)
        self.lf = np.zeros((n, N_LF))
        self.reward = np.zeros(n)
        self.event = np.zeros(n, dtype=np.int64)
        w = self.model.world
        reset(
            self.rf,
            self.ri,
            w.segments,
            w.starts,
            w.goals,
            self.model.head0,
            self.model.p,
        )

    @property
    def p(self):
        return self.model.p

    def place(self, i: int, x: float, y: float) -> None:
        from bodyexp.model.kernel import _sense_wall

        self.rf[i, 0] = x
        self.rf[i, 1] = y
        _sense_wall(i, self.rf, self.ri, self.model.world.segments, self.model.p)

    def observe(self, i: int) -> int:
        from bodyexp.model.sensing import observe

        m = self.model
        return observe(i, self.rf, self.ri, m.world.goals, m.p)

    def advance(self) -> int:
        from bodyexp.model.kernel import advance

        m = self.model
        return advance(self.rf, self.ri, m.world.segments, m.world.goals, m.p, m.cos_t,
                       m.sin_t, self.reward, self.event, self.model.robots)  # fmt: skip


@pytest.fixture
def sim_factory():
    return lambda **changes: Sim(settings(**changes))

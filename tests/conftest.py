"""Shared fixtures: small settings and the state arrays of the compiled step functions."""

from __future__ import annotations

import pytest

from bodyexp import Settings
from bodyexp.model.loop.model import Model


def whole_draw(fig):
    """The figure drawn whole, as an animation writer grabs it (savefig to raw RGBA), as
    an (height, width, 4) uint8 array."""
    import io

    import numpy as np

    buf = io.BytesIO()
    fig.savefig(buf, format="rgba", dpi=fig.dpi)
    w, h = fig.canvas.get_width_height()
    return np.frombuffer(buf.getvalue(), np.uint8).reshape(h, w, 4)


def settings(**changes) -> Settings:
    """Default settings with dotted-key changes."""
    return Settings().replace(**changes)


class Sim:
    """The arrays of one trial, reset, for driving the compiled step functions."""

    def __init__(self, s: Settings):
        from bodyexp.model.loop.kernel import reset, trial_arrays
        from bodyexp.model.loop.layout import n_actions

        self.model = Model.build(s)
        n = self.model.robots
        arrays = trial_arrays(n, n_actions(self.model.settings))
        self.rf, self.ri, self.li, self.lf, self.reward, self.event = arrays[:6]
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
        from bodyexp.model.loop.kernel import _sense_wall

        self.rf[i, 0] = x
        self.rf[i, 1] = y
        _sense_wall(i, self.rf, self.ri, self.model.world.segments, self.model.p)

    def observe(self, i: int) -> int:
        from bodyexp.model.loop.sensing import observe

        m = self.model
        return observe(i, self.rf, self.ri, m.world.goals, m.p)

    def advance(self) -> int:
        from bodyexp.model.loop.kernel import advance

        m = self.model
        return advance(self.rf, self.ri, m.world.segments, m.world.goals, m.p, m.cos_t,
                       m.sin_t, self.reward, self.event, self.model.robots)  # fmt: skip


@pytest.fixture
def sim_factory():
    return lambda **changes: Sim(settings(**changes))


#: Modules whose tests take longest (a fresh venv built from a wheel; a property test of
#: 200 commands): they are collected first, so that under pytest-xdist (``-n``, set in
#: pyproject.toml) they start at once and the workers finish together.
FIRST = ("test_install.py", "test_hostile_db.py")


def pytest_collection_modifyitems(session, config, items):
    def rank(item):
        name = item.path.name
        if name in FIRST:
            return FIRST.index(name)
        return len(FIRST) + (0 if item.get_closest_marker("slow") else 1)

    items.sort(key=rank)  # stable: the order within a rank is the files' own

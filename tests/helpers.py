"""Helpers of the tests: small settings, the state arrays of the compiled step functions,
a figure drawn whole, a results database made by a short sweep."""

from __future__ import annotations

import sqlite3
from pathlib import Path

from bodyexp import Settings
from bodyexp.model.loop.model import Model
from bodyexp.model.loop.rng import seed_state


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
        from bodyexp.model.loop.spaces import n_actions

        self.model = Model.build(s)
        n = self.model.robots
        arrays = trial_arrays(n, n_actions(self.model.settings))
        self.rf, self.ri, self.li, self.lf, self.reward, self.event = arrays[:6]
        self.rng = seed_state(0)  # the channel's draws (none on the paper's perfect channel)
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


def swept(text: str, folder: Path) -> Path:
    """A results database made by the sweep file ``text`` run through the command line
    (one worker) in ``folder``, as one file (no write-ahead log beside it, so that a copy
    of it is whole)."""
    from bodyexp.interfaces.cli import main

    f = folder / "sweep.toml"
    f.write_text(text)
    db = folder / "swept.db"
    assert main(["sweep", str(f), "--db", str(db), "--workers", "1", "--no-progress"]) == 0
    with sqlite3.connect(db) as con:
        con.execute("PRAGMA journal_mode=DELETE")
    return db

"""The model of one setting: everything the compiled loop reads, built once."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..config import Settings
from ..world.world import World
from .layout import heading_index, heading_tables, pack
from .spaces import n_actions, n_states, n_tables


@dataclass
class Model:
    """Everything the compiled loop reads for one setting, built once."""

    settings: Settings
    world: World
    p: np.ndarray
    cos_t: np.ndarray
    sin_t: np.ndarray
    head0: np.ndarray

    @classmethod
    def build(cls, settings: Settings, world: World | None = None) -> Model:
        """The model for ``settings``; ``world`` replaces the named map (world.name,
        world.width) with any map of straight walls."""
        if not isinstance(settings, Settings):
            raise TypeError(
                f"settings must be a bodyexp.Settings (e.g. Settings().replace(**changes) or "
                f"bodyexp.from_dict({{...}})), not {type(settings).__name__}"
            )
        if world is not None and not isinstance(world, World):
            raise TypeError(f"world must be a bodyexp.World, not {type(world).__name__}")
        settings = settings.validate(world=world is None)  # a given world: no file opened
        r = settings.robot.diameter / 2
        if world is None:
            world = settings.build_world()
        else:
            # the compiled loop reads plain C-contiguous float arrays
            world = dataclasses.replace(world, **{
                k: np.ascontiguousarray(getattr(world, k), dtype=np.float64)
                for k in ("blocks", "segments", "starts", "goals", "headings")
            }).check(r)  # fmt: skip
        cos_t, sin_t = heading_tables(settings)
        head0 = np.array([heading_index(h, settings) for h in world.headings], dtype=np.int64)
        return cls(settings, world, pack(settings, world.robots), cos_t, sin_t, head0)

    @property
    def robots(self) -> int:
        return self.world.robots

    def new_q(self) -> np.ndarray:
        s = self.settings
        shape = (n_tables(s, self.robots), n_states(s), n_actions(s))
        return np.full(shape, s.learning.q_init, dtype=np.float64)

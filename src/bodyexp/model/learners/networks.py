"""What the network learners share: a robot's input to a network (Table 2's state one-hot
per component, from its sizes, by the compiled encoding the environments use; then a rich
observation where the learner asks for one), the rich observations of a batched world,
and the two-hidden-layer network."""

from __future__ import annotations

import numpy as np

try:
    import torch
except ImportError as e:  # pragma: no cover - the extra is checked by the learner registry
    raise ImportError(
        "bodyexp's network learners need the extra: pip install 'bodyexp[deep]'"
    ) from e

from ..loop.batch import BatchedWorld, onehot_rows
from ..loop.features import batch_features


class Encoder:
    """A robot's input to a network: Table 2's flat state index as one-hot features per
    component (components of sizes ``shape``), then ``features`` numbers of its rich
    observation (:mod:`bodyexp.model.loop.features`; 0: none)."""

    def __init__(self, shape, features: int, device):
        self.shape = tuple(int(x) for x in shape)
        self.sizes = np.asarray(self.shape, dtype=np.int64)
        self.onehot = int(sum(self.shape))
        self.features = int(features)
        self.size = self.onehot + self.features
        self.device = device

    def __call__(self, states: np.ndarray, feats: np.ndarray | None = None) -> torch.Tensor:
        states = np.ascontiguousarray(states, dtype=np.int64).reshape(-1)
        out = np.zeros((len(states), self.size), dtype=np.float32)
        onehot_rows(states, self.sizes, out[:, : self.onehot])
        if self.features:
            out[:, self.onehot :] = feats
        return torch.from_numpy(out).to(self.device)


class Observer:
    """The rich observations of every robot of a batched world, kept up to date (none,
    an array of width 0, for Table 2's state alone); ``k`` other robots and ``walls``
    walls, nearest first."""

    def __init__(self, world: BatchedWorld, enc: Encoder, k: int, walls: int):
        self.world = world
        self.k, self.walls = k, walls
        self.feats = np.zeros((world.batch, world.robots, enc.features))

    def update(self) -> np.ndarray:
        """The observations now, flat (B * n, size); a new array."""
        if self.feats.shape[2]:
            w, m = self.world, self.world.model
            batch_features(w.rf, w.ri, m.world.goals, m.world.segments, m.cos_t, m.sin_t, m.p,
                           self.k, self.walls, self.feats)  # fmt: skip
        w = self.world
        return self.feats.reshape(w.batch * w.robots, self.feats.shape[2]).copy()


def network(inputs: int, hidden: int, actions: int) -> torch.nn.Module:
    """Two hidden layers of ``hidden`` units with ReLU between them."""
    return torch.nn.Sequential(
        torch.nn.Linear(inputs, hidden), torch.nn.ReLU(),
        torch.nn.Linear(hidden, hidden), torch.nn.ReLU(),
        torch.nn.Linear(hidden, actions),
    )  # fmt: skip

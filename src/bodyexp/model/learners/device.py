"""Where a network learner trains: the device its setting names, refused where it cannot
be used (imported by the learners whose extra brings PyTorch)."""

from __future__ import annotations

import torch

from ..errors import SettingsError


def device(key: str, name: str) -> torch.device:
    """The device of setting ``key`` (``deep.device``, ...) = ``name``; SettingsError
    naming the setting where no CUDA device is present for 'cuda'."""
    if name == "cuda" and not torch.cuda.is_available():
        raise SettingsError(f"{key} = 'cuda' is not allowed here: no CUDA device is present "
                            "(use 'cpu')")  # fmt: skip
    return torch.device(name)

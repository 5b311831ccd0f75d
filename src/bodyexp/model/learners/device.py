"""Where a network learner trains: the device its setting names, refused where it cannot
be used, and on one CPU thread (imported by the learners whose extra brings PyTorch)."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import torch

from ..errors import SettingsError


def device(key: str, name: str) -> torch.device:
    """The device of setting ``key`` (``deep.device``, ...) = ``name``; SettingsError
    naming the setting where no CUDA device is present for 'cuda'."""
    if name == "cuda" and not torch.cuda.is_available():
        raise SettingsError(f"{key} = 'cuda' is not allowed here: no CUDA device is present "
                            "(use 'cpu')")  # fmt: skip
    return torch.device(name)


@contextmanager
def one_thread() -> Iterator[None]:
    """PyTorch on one CPU thread while inside (the networks are small, and a run is one
    task of a sweep's pool); the thread count as it was afterwards."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(threads)

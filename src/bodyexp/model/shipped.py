"""The data files the package ships (scenarios, experiment and study files), found
through :mod:`importlib.resources`, so that an installed wheel finds them as a checkout
does."""

from __future__ import annotations

import atexit
import contextlib
from functools import cache
from importlib import resources
from pathlib import Path


@cache
def folder(package: str, name: str) -> Path:
    """The folder ``name`` of the package ``package`` as a path on disk.

    A package installed as files (a wheel, an sdist, a checkout) has it on disk already;
    one imported from an archive has it extracted once for the life of the process.
    """
    ref = resources.files(package).joinpath(name)
    if isinstance(ref, Path):
        return ref
    stack = contextlib.ExitStack()
    atexit.register(stack.close)
    return Path(stack.enter_context(resources.as_file(ref)))

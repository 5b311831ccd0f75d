"""The one decorator for compiled code, and where numba keeps its cache.

numba's on-disk cache does not notice when a function that a cached function calls
lives in another module and changes. The cache therefore lives in a folder named from
a hash of every module that holds compiled code, so an edit anywhere in them starts a
fresh cache instead of loading stale machine code.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba

#: Modules whose functions are compiled; their text keys the cache folder.
COMPILED_MODULES = (
    "jit.py", "layout.py", "rng.py", "geometry.py", "sensing.py", "learning.py", "kernel.py",
)  # fmt: skip


def _cache_dir() -> str:
    here = Path(__file__).parent
    h = hashlib.sha256()
    for name in COMPILED_MODULES:
        h.update((here / name).read_bytes())
    base = os.environ.get("BODYEXP_CACHE_DIR") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.join(Path.home(), ".cache"), "bodyexp"
    )
    return os.path.join(base, f"numba-{numba.__version__}-{h.hexdigest()[:12]}")


if not os.environ.get("NUMBA_CACHE_DIR"):
    numba.config.CACHE_DIR = _cache_dir()


def jit(fn):
    """Compile ``fn`` in nopython mode, cached on disk, releasing the GIL (for Dask)."""
    return numba.njit(cache=True, nogil=True, error_model="numpy")(fn)

"""The one decorator for compiled code, and where numba keeps its cache.

numba's on-disk cache does not notice when a function that a cached function calls
lives in another module and changes. The cache therefore lives in a folder named from
a hash of every module that holds compiled code, so an edit anywhere in them starts a
fresh cache instead of loading stale machine code.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
import time
from pathlib import Path

import numba

#: Modules whose functions are compiled (paths in bodyexp/model); their text keys the
#: cache folder.
COMPILED_MODULES = (
    "jit.py", "loop/layout.py", "loop/rng.py", "world/predicates.py",
    "world/geometry.py", "loop/sensing.py", "loop/learning.py", "loop/kernel.py",
    "loop/batch.py",
)  # fmt: skip


def _cache_dir() -> str:
    """``$BODYEXP_CACHE_DIR`` or ``~/.cache/bodyexp`` (``$XDG_CACHE_HOME`` respected),
    then a folder per numba version and code hash; a temporary folder when that cannot
    be written (a user without a home, a read-only home)."""
    here = Path(__file__).parent
    h = hashlib.sha256()
    for name in COMPILED_MODULES:
        h.update((here / name).read_bytes())
    leaf = f"numba-{numba.__version__}-{h.hexdigest()[:12]}"
    home = os.environ.get("XDG_CACHE_HOME") or os.path.join(Path.home(), ".cache")
    bases = [os.environ.get("BODYEXP_CACHE_DIR") or os.path.join(home, "bodyexp"),
             os.path.join(tempfile.gettempdir(), f"bodyexp-{os.getuid()}")]  # fmt: skip
    for base in bases:
        path = os.path.join(base, leaf)
        try:
            os.makedirs(path, exist_ok=True)
        except OSError:
            continue
        if os.access(path, os.W_OK | os.X_OK):
            return path
    return os.path.join(bases[-1], leaf)


if not os.environ.get("NUMBA_CACHE_DIR"):
    numba.config.CACHE_DIR = _cache_dir()


def jit(fn):
    """Compile ``fn`` in nopython mode, cached on disk, releasing the GIL (for Dask)."""
    return numba.njit(cache=True, nogil=True, error_model="numpy")(fn)


def jit_inline(fn):
    """As :func:`jit`, and inlined into compiled callers: a small function called per
    step. (A call that is not inlined costs atomic reference-count updates for every
    array it is passed, which would dominate the trial loop.)"""
    return numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")(fn)


_announced: set[str] = set()

#: Where this installation of the package lives, hashed: numba keeps the machine code of
#: each source location apart (two installs of one version compile each for itself), so
#: the markers of what is compiled are kept per location too.
LOCATION = hashlib.sha256(str(Path(__file__).resolve().parent).encode()).hexdigest()[:10]


def _marker(key: str) -> str:
    return os.path.join(numba.config.CACHE_DIR, f"{key}-{LOCATION}")


def announce_compile(key: str, what: str, seconds: int) -> None:
    """Say on stderr that ``what`` is being compiled, when this machine's cache does not
    hold it yet for this installation (a marker file beside numba's cache, written by
    :func:`compiled`): once per process, and once among the processes of a sweep's pool
    that start together (the first to create the ``.compiling`` marker says it)."""
    if numba.config.DISABLE_JIT or key in _announced:
        return
    _announced.add(key)
    base = _marker(key)
    if os.path.exists(f"{base}.ready"):
        return
    try:
        if time.time() - os.stat(f"{base}.compiling").st_mtime > 600:
            os.unlink(f"{base}.compiling")  # left by a process that died compiling
    except OSError:
        pass
    try:
        os.close(os.open(f"{base}.compiling", os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644))
    except FileExistsError:
        return  # another process is compiling it and has said so
    except OSError:
        pass  # a cache folder that cannot be written: say it here
    import sys

    print(f"bodyexp: compiling {what}, once per installation and version of bodyexp (about "
          f"{seconds} s on an idle 2-core machine, several times that on a busy one; cached "
          f"in {numba.config.CACHE_DIR})",
          file=sys.stderr, flush=True)  # fmt: skip


def compiled(key: str) -> None:
    """Mark ``key`` as compiled and cached (see :func:`announce_compile`)."""
    if numba.config.DISABLE_JIT:
        return
    path = f"{_marker(key)}.ready"
    if not os.path.exists(path):
        try:
            with open(path, "w"):
                pass
        except OSError:  # a cache folder that cannot be written: announce again next time
            pass


if numba.config.DISABLE_JIT:

    def unmanaged(a):
        """Plain Python: the array itself."""
        return a

else:
    from numba import carray, types
    from numba.extending import intrinsic

    @intrinsic
    def _data_pointer(typingctx, arr):
        sig = types.CPointer(arr.dtype)(arr)

        def codegen(context, builder, signature, args):
            return context.make_array(signature.args[0])(context, builder, args[0]).data

        return sig, codegen

    @jit_inline
    def unmanaged(a):
        """A view of C-contiguous ``a`` that numba does not reference-count.

        Passing arrays between the small inlined functions of the trial loop otherwise
        costs an atomic increment and decrement per array per call, more than the
        physics itself. The caller must keep ``a`` alive while the view is used.
        """
        if not a.flags.c_contiguous:
            raise ValueError("unmanaged: the array must be C-contiguous")
        return carray(_data_pointer(a), a.shape)

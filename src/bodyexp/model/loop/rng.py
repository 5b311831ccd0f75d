"""The random number generator of the compiled code: MRG32k3a (L'Ecuyer, 1999).

Written in 64-bit integer arithmetic that never overflows, so it gives the same
numbers compiled and as plain Python (``NUMBA_DISABLE_JIT=1``), on any machine.
The state is six integers in an ``int64`` array, seeded from one integer by
SplitMix64 (in plain Python, where integers do not overflow).
"""

from __future__ import annotations

import numpy as np

from ..errors import SettingsError
from ..jit import jit_inline

M1 = 4294967087
M2 = 4294944443
A12 = 1403580
A13N = 810728
A21 = 527612
A23N = 1370589
NORM = 1.0 / (M1 + 1)


#: Seeds are integers in [0, MAX_SEED): they are stored as signed 64-bit integers.
MAX_SEED = 2**63


def seed_state(seed: int) -> np.ndarray:
    """A fresh generator state for ``seed``, an integer in [0, 2**63).

    Raises:
        TypeError: ``seed`` is not an integer.
        SettingsError: ``seed`` is out of range.
    """
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, (bool, np.bool_)):
        raise TypeError(f"seed must be an integer in [0, 2**63), not {seed!r}")
    if not 0 <= int(seed) < MAX_SEED:
        raise SettingsError(f"seed = {seed!r} is not allowed: an integer in [0, 2**63)")
    mask = (1 << 64) - 1
    x = int(seed) & mask
    out = []
    for k in range(6):
        x = (x + 0x9E3779B97F4A7C15) & mask
        z = x
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & mask
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & mask
        z ^= z >> 31
        out.append(z % (M1 if k < 3 else M2))
    if out[0] == out[1] == out[2] == 0:
        out[0] = 1
    if out[3] == out[4] == out[5] == 0:
        out[3] = 1
    return np.array(out, dtype=np.int64)


@jit_inline
def uniform(st):
    """Next number in (0, 1); advances ``st`` in place."""
    p1 = (A12 * st[1] - A13N * st[0]) % M1
    st[0] = st[1]
    st[1] = st[2]
    st[2] = p1
    p2 = (A21 * st[5] - A23N * st[3]) % M2
    st[3] = st[4]
    st[4] = st[5]
    st[5] = p2
    z = (p1 - p2) % M1
    if z == 0:
        z = M1
    return z * NORM

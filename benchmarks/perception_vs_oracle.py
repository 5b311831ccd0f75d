"""Perception of the kernel against the exact oracle of the test suite, at scale.

    python benchmarks/perception_vs_oracle.py            # 100,000 states per map
    python benchmarks/perception_vs_oracle.py --states 5000

For each map (straightway, crossroad) the states are spread over three road widths:
random positions (half of them on a 10 mm grid or on the centre line), states built on
sector boundaries, and states within a few rounding units of one. Prints the number of
robot states compared and the mismatches per component; exits 1 on any mismatch.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import perception_oracle as oracle
from bodyexp import Settings
from bodyexp.model.loop.model import Model
from test_perception_exact import COMPONENTS, mismatches

WIDTHS = {"straightway": (800.0, 1500.0, 3000.0), "crossroad": (600.0, 1400.0, 2200.0)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--states", type=int, default=100_000, help="states per map")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    failed = 0
    for world, widths in WIDTHS.items():
        t0 = time.perf_counter()
        n_states, bad = 0, []
        per_width = args.states // len(widths)
        for width in widths:
            s = Settings().replace(**{"world.name": world, "world.width": width})
            w = Model.build(s).world
            states = oracle.boundary_states(w, width)[: per_width // 3]
            states += oracle.near_boundary_states(w, width, per_width // 3, rng)
            states += oracle.random_states(w, per_width - len(states), rng)
            n_states += len(states)
            bad += mismatches(s, states)
        counts = {c: sum(g[k] != o[k] for _, _, g, o in bad) for k, c in enumerate(COMPONENTS)}
        print(f"{world}: {n_states} states ({2 * n_states} robot states), widths "
              f"{', '.join(f'{v:g}' for v in widths)}: {len(bad)} mismatches "
              f"{counts} in {time.perf_counter() - t0:.0f} s")  # fmt: skip
        for example in bad[:5]:
            print("   ", example)
        failed += len(bad)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())

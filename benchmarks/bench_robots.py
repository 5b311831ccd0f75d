"""Speed of the kernel with N robots: against an earlier kernel at N = 2, and N = 8
against N = 2 per robot-step.

    git worktree add /tmp/bodyexp-before <commit>       # the kernel to compare against
    python benchmarks/bench_robots.py --before /tmp/bodyexp-before

The earlier package is imported from its folder under another module name, in this
process, with its own compiled cache; both kernels then run the same learning run
(straightway 1500, case A, 30,000 trials, convergence ignored) in turns, and the medians
of steps and decisions per second are compared; then the same for 8 robots in the
circle. Without --before only the N = 8 / N = 2 comparison is made (the circle scenario,
same settings).
"""

from __future__ import annotations

import argparse
import importlib
import importlib.util
import statistics
import sys
import time
from pathlib import Path

from bodyexp import Settings, run


def load_package(folder: Path, name: str = "_bodyexp_before"):
    """The bodyexp package of an earlier checkout (its ``src/bodyexp``), as ``name``."""
    root = folder / "src" / "bodyexp"
    spec = importlib.util.spec_from_file_location(
        name, root / "__init__.py", submodule_search_locations=[str(root)]
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    # its shipped scenarios are its own files, wherever that version kept them (package
    # data is found by the package's name, which here is the current version's)
    for sub in ("model.scenario", "model.world.scenario"):
        try:
            scen = importlib.import_module(f"{name}.{sub}")
        except ImportError:
            continue
        scen.SHIPPED = Path(scen.__file__).parent / "scenarios"
    return module


#: Decisions weigh this many steps in the work rate (a decision's cost in steps, measured
#: on the paper's run), which compares kernels whose runs take different paths.
DECISION_WEIGHT = 7.7


def rates(run_fn, settings, seed: int = 0) -> tuple[float, float, float, float]:
    """Steps per second, decisions per second, seconds per robot-step and the work rate
    (steps + DECISION_WEIGHT decisions per second) of one run."""
    result = run_fn(settings, seed)
    sm = result.summary()
    robots = sm.get("robots", 2)
    return (sm["env_steps"] / result.seconds, sm["decisions"] / result.seconds,
            result.seconds / (sm["env_steps"] * robots),
            (sm["env_steps"] + DECISION_WEIGHT * sm["decisions"]) / result.seconds)  # fmt: skip


def pair(now, before, k: int):
    """(now(), before()), run in turns: now first in even repeats, before first in odd ones,
    so that what the second run of a pair gains from the first (memory it freed, caches it
    warmed) falls on both kernels alike."""
    if k % 2 == 0:
        a = now()
        return a, before()
    b = before()
    return now(), b


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--before", type=Path, help="a checkout of the kernel to compare against")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--trials", type=int, default=30000)
    args = ap.parse_args()
    base = {"run.trials": args.trials, "run.stop_at_convergence": False}
    if args.before is not None:
        old = load_package(args.before)
        s_new = Settings().replace(**base)
        s_old = old.Settings().replace(**base)
        old_run = old.run
        new, before = [], []
        rates(run, s_new.replace(**{"run.trials": 5}))  # compile or load both kernels
        rates(old_run, s_old.replace(**{"run.trials": 5}))
        for k in range(args.repeats):
            a, b = pair(lambda: rates(run, s_new), lambda: rates(old_run, s_old), k)
            new.append(a)
            before.append(b)
        for k, what in ((0, "steps/s"), (1, "decisions/s"), (3, "work rate")):
            a = statistics.median(r[k] for r in new)
            b = statistics.median(r[k] for r in before)
            # each pair ran back to back: the median of their ratios is the least noisy
            ratio = statistics.median(x[k] / y[k] for x, y in zip(new, before, strict=True))
            print(
                f"N = 2 {what}: now {a / 1e6:.2f} M, before {b / 1e6:.2f} M (medians of "
                f"{args.repeats}); ratio {ratio:.3f} (median of the pairs' ratios)"
            )
    circle = {"world.name": "circle-6", **base, "run.trials": max(1000, args.trials // 10)}
    if args.before is not None:
        s_new = Settings().replace(**{**circle, "world.robots": 8})
        try:
            s_old = old.Settings().replace(**{**circle, "world.robots": 8})
        except Exception as e:  # a version before N robots refuses the setting
            print(f"circle, N = 8: not compared (the earlier version: {e})")
            args.before = None
    if args.before is not None:
        rates(run, s_new.replace(**{"run.trials": 5}))
        rates(old_run, s_old.replace(**{"run.trials": 5}))
        pairs = [pair(lambda: rates(run, s_new)[0], lambda: rates(old_run, s_old)[0], k)
                 for k in range(args.repeats)]  # fmt: skip
        ratio = statistics.median(x / y for x, y in pairs)
        print(
            f"circle, N = 8 steps/s: now {statistics.median(x for x, _ in pairs) / 1e6:.3f} M, "
            f"before {statistics.median(y for _, y in pairs) / 1e6:.3f} M; ratio {ratio:.3f}"
        )
    per = {}
    for n in (2, 8):
        s = Settings().replace(**{**circle, "world.robots": n})
        rates(run, s.replace(**{"run.trials": 5}))
        t0 = time.perf_counter()
        per[n] = statistics.median(rates(run, s)[2] for _ in range(args.repeats))
        print(f"circle, N = {n}: {per[n] * 1e9:.1f} ns per robot-step "
              f"({time.perf_counter() - t0:.1f} s)")  # fmt: skip
    print(f"cost per robot-step, N = 8 / N = 2: {per[8] / per[2]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

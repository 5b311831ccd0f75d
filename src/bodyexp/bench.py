"""Speed of the compiled trial loop against the same code as plain Python."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

from .config import Settings
from .run import run


def measure(settings: Settings, trials: int, seed: int) -> dict:
    """One learning run of ``trials`` trials (convergence ignored): its rates."""
    s = settings.replace(**{"run.trials": trials, "run.stop_at_convergence": False})
    result = run(s, seed)
    sm = result.summary()
    return {
        "trials": result.trials_run,
        "env_steps": sm["env_steps"],
        "decisions": sm["decisions"],
        "seconds": result.seconds,
        "steps_per_s": sm["env_steps"] / result.seconds,
        "decisions_per_s": sm["decisions"] / result.seconds,
    }


def benchmark(settings: Settings, trials: int = 30000, python_trials: int = 200,
              seed: int = 0) -> dict:  # fmt: skip
    """Compiled rates in this process; plain-Python rates in a child process that runs
    the same code with ``NUMBA_DISABLE_JIT=1``."""
    t0 = time.perf_counter()
    measure(settings, 1, seed)  # loads (or compiles, once per machine) the kernel
    load = time.perf_counter() - t0
    fast = measure(settings, trials, seed)
    code = (
        "import json, sys; from bodyexp.bench import measure; from bodyexp.config import "
        "from_dict; s = from_dict(json.loads(sys.argv[1])); "
        "print(json.dumps(measure(s, int(sys.argv[2]), int(sys.argv[3]))))"
    )
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    proc = subprocess.run(
        [sys.executable, "-c", code, settings.to_json(), str(python_trials), str(seed)],
        env=env, capture_output=True, text=True, check=True,
    )  # fmt: skip
    slow = json.loads(proc.stdout.strip().splitlines()[-1])
    return {
        "steps_per_s": round(fast["steps_per_s"]),
        "decisions_per_s": round(fast["decisions_per_s"]),
        "python_steps_per_s": round(slow["steps_per_s"]),
        "python_decisions_per_s": round(slow["decisions_per_s"]),
        "speedup": round(fast["steps_per_s"] / slow["steps_per_s"], 1),
        "env_steps": fast["env_steps"],
        "trials": fast["trials"],
        "seconds": round(fast["seconds"], 3),
        "python_env_steps": slow["env_steps"],
        "python_seconds": round(slow["seconds"], 3),
        "kernel_load_seconds": round(load, 3),
        "world": settings.world.name,
        "width": settings.world.width,
        "case": settings.case.name,
        "settings_hash": settings.hash,
    }

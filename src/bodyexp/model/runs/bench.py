"""Speed of the compiled trial loop against the same code as plain Python, in one process."""

from __future__ import annotations

import sys
import time

import numpy as np

from ..config import Settings
from .run import run


def measure(settings: Settings, trials: int, seed: int, run_fn=run) -> dict:
    """One learning run of ``trials`` trials (convergence ignored): its rates, and the
    run itself under "result". ``run_fn`` is the run function of the package to time."""
    s = settings.replace(**{"run.trials": trials, "run.stop_at_convergence": False})
    result = run_fn(s, seed)
    sm = result.summary()
    return {
        "result": result,
        "trials": result.trials_run,
        "env_steps": sm["env_steps"],
        "decisions": sm["decisions"],
        "seconds": result.seconds,
        "steps_per_s": sm["env_steps"] / result.seconds,
        "decisions_per_s": sm["decisions"] / result.seconds,
    }


def plain_python_package():
    """A second copy of bodyexp in this process whose compiled functions stay Python.

    The copy is imported with numba's ``DISABLE_JIT`` switched on for the duration of
    the import: the very same source, run by the interpreter (what
    ``NUMBA_DISABLE_JIT=1`` gives a whole process).
    """
    import importlib
    import importlib.util
    from pathlib import Path

    import numba

    name = "_bodyexp_plain_python"
    if name in sys.modules:
        return sys.modules[name]
    here = Path(__file__).parents[2]  # the package's root folder
    spec = importlib.util.spec_from_file_location(
        name, here / "__init__.py", submodule_search_locations=[str(here)])  # fmt: skip
    module = importlib.util.module_from_spec(spec)
    before = numba.config.DISABLE_JIT
    numba.config.DISABLE_JIT = True
    try:
        sys.modules[name] = module
        spec.loader.exec_module(module)
        for sub in ("model.loop.kernel", "model.runs.run", "model.runs.bench"):
            importlib.import_module(f"{name}.{sub}")
    except BaseException:
        sys.modules.pop(name, None)
        raise
    finally:
        numba.config.DISABLE_JIT = before
    return module


def benchmark(settings: Settings, trials: int = 30000, python_trials: int = 200,
              seed: int = 0) -> dict:  # fmt: skip
    """Rates of one compiled learning run and of a shorter plain-Python run of the same
    code, both in this process; and whether the two agree on the shorter run."""
    t0 = time.perf_counter()
    measure(settings, 1, seed)  # loads (or compiles, once per machine) the kernel
    load = time.perf_counter() - t0
    fast = measure(settings, trials, seed)
    plain = plain_python_package()
    plain_settings = plain.model.config.from_dict(settings.to_dict())
    slow = measure(plain_settings, python_trials, seed, run_fn=plain.model.runs.run.run)
    a = measure(settings, python_trials, seed)["result"]
    b = slow["result"]
    identical = bool(np.array_equal(a.q, b.q)) and all(
        np.array_equal(a.records[c], b.records[c]) for c in a.records.columns)  # fmt: skip
    return {
        "steps_per_s": round(fast["steps_per_s"]),
        "decisions_per_s": round(fast["decisions_per_s"]),
        "python_steps_per_s": round(slow["steps_per_s"]),
        "python_decisions_per_s": round(slow["decisions_per_s"]),
        "speedup": round(fast["steps_per_s"] / slow["steps_per_s"], 1),
        "python_identical": identical,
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

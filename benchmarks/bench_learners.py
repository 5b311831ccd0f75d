"""Learning throughput: agent-steps per second of each learner *with its learning*, side
by side with the batched world alone (random actions, the same number of worlds), on one
core: the paper's straightway at 1500 mm, case A by default.

An agent-step is one robot moving one cycle in a running trial. A learner's figure is
its run's robot-steps (the trials' steps times the robots) over its run's seconds, which
include every decision, transition and gradient step (``RunResult.seconds``; the compile
of the trial loop and the batched world is done before the timing).

Usage: python benchmarks/bench_learners.py [--trials 3000] [--case A] [--width 1500]
       [--learners q-table,dqn,ppo,vdn] [--worlds N] [--set KEY=VALUE ...]
Prints one JSON object.
"""

import argparse
import json
import os
import time

import numpy as np

from bodyexp import Settings, run
from bodyexp.model.loop.batch import BatchedWorld
from bodyexp.model.words import RUNNING

#: Where each learner keeps its number of worlds.
WORLDS = {"dqn": "deep.worlds", "ppo": "ppo.worlds", "vdn": "vdn.worlds"}


def env_alone(settings: Settings, batch: int, steps: int = 2000) -> float:
    world = BatchedWorld(settings, batch)
    rng = np.random.default_rng(0)
    actions = rng.integers(0, world.n_actions, size=(steps, batch, world.robots))
    world.step(actions[0])
    world.reset()
    taken = 0
    t0 = time.perf_counter()
    for k in range(steps):
        taken += world.step(actions[k])
        world.reset(world.status != RUNNING)
    return taken / (time.perf_counter() - t0)


def learner(settings: Settings, name: str, trials: int) -> dict:
    s = settings.replace(**{"learning.learner": name, "run.trials": trials,
                            "run.stop_at_convergence": False})  # fmt: skip
    run(s.replace(**{"run.trials": 20}), 0)  # compiles (or loads) outside the timing
    r = run(s, 0)
    robots = r.records.robots
    agent_steps = int(r.records["steps"].sum()) * robots
    out = {"trials": len(r.records), "agent_steps": agent_steps, "seconds": r.seconds,
           "agent_steps_per_s": agent_steps / r.seconds}  # fmt: skip
    if name in WORLDS:
        batch = getattr(getattr(s, WORLDS[name].split(".")[0]), WORLDS[name].split(".")[1])
        out["worlds"] = batch
        out["env_alone_agent_steps_per_s"] = env_alone(s, batch)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=3000)
    ap.add_argument("--case", default="A")
    ap.add_argument("--width", type=float, default=1500.0)
    ap.add_argument("--learners", default="q-table,dqn,ppo,vdn")
    ap.add_argument("--worlds", type=int, default=None, help="worlds of dqn, ppo and vdn")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    changes = {"world.width": args.width, "case.name": args.case}
    for kv in args.set:
        key, _, value = kv.partition("=")
        changes[key] = json.loads(value) if value[:1] in '0123456789-[{tf"' else value
    s = Settings().replace(**changes)
    out = {"case": args.case, "width": args.width, "trials": args.trials, "learners": {}}
    for name in args.learners.split(","):
        t = s if args.worlds is None or name not in WORLDS else s.replace(
            **{WORLDS[name]: args.worlds})  # fmt: skip
        out["learners"][name] = learner(t, name, args.trials)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()

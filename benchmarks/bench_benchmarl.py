"""BenchMARL's algorithms on a bodyexp task: frames and agent-steps per second of its own
``Experiment`` (collection and training), and the greedy policy's trials at the end.

Runs in the environment of the extra ``benchmarl`` (README, "BenchMARL"). A frame is one
step of one world (a cycle, or a decision epoch with ``--steps epoch``); an agent-step is
a frame times the robots. ``--fast`` sets what the tests set (4 minibatch passes of 2,000
frames for on-policy algorithms, 60 optimiser steps of 256 for off-policy ones, lr 3e-4);
without it BenchMARL's own defaults (``base_experiment.yaml``) are used but for the
frames, batch, worlds and logging.

Usage: python benchmarks/bench_benchmarl.py [--algorithm mappo] [--task STRAIGHTWAY]
       [--set KEY=VALUE ...] [--steps cycle|epoch] [--frames 60000] [--fast] [--seed 0]
Prints one JSON object.
"""

import argparse
import json
import logging
import os
import tempfile
import time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--algorithm", default="mappo",
                    choices=["mappo", "ippo", "qmix", "vdn", "iql"])  # fmt: skip
    ap.add_argument("--task", default="STRAIGHTWAY", help="a member of BodyexpTask")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a bodyexp setting of the task (world.name=FILE.toml with "
                    "--task FILE)")  # fmt: skip
    ap.add_argument("--steps", default="cycle", choices=["cycle", "epoch"])
    ap.add_argument("--frames", type=int, default=60_000)
    ap.add_argument("--fast", action="store_true")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    os.environ.setdefault("OMP_NUM_THREADS", "1")

    import torch
    from benchmarl.algorithms import IppoConfig, IqlConfig, MappoConfig, QmixConfig, VdnConfig
    from benchmarl.experiment import Experiment
    from benchmarl.models.mlp import MlpConfig

    from bodyexp.interfaces.benchmarl_task import BodyexpTask, experiment_config, greedy

    torch.set_num_threads(1)
    logging.getLogger("torchrl").setLevel(logging.WARNING)  # stdout is the JSON alone
    config = {"steps": args.steps}
    for kv in args.set:
        key, _, value = kv.partition("=")
        config[key] = json.loads(value) if value[:1] in "0123456789-[{tf" else value
    task = BodyexpTask[args.task].get_task(config)
    algorithm = {"mappo": MappoConfig, "ippo": IppoConfig, "qmix": QmixConfig,
                 "vdn": VdnConfig, "iql": IqlConfig}[args.algorithm]  # fmt: skip
    with tempfile.TemporaryDirectory() as folder:
        exp = Experiment(task=task, algorithm_config=algorithm.get_from_yaml(),
                         model_config=MlpConfig.get_from_yaml(),
                         critic_model_config=MlpConfig.get_from_yaml(), seed=args.seed,
                         config=experiment_config(args.frames, folder, fast=args.fast))  # fmt: skip
        t0 = time.perf_counter()
        exp.run()
        seconds = time.perf_counter() - t0
        goals, taken = greedy(exp, task.settings.run.max_steps)
    robots = len(exp.group_map["robot"])
    print(json.dumps({
        "algorithm": args.algorithm, "task": args.task, "config": config, "fast": args.fast,
        "frames": exp.total_frames, "seconds": round(seconds, 2),
        "frames_per_s": round(exp.total_frames / seconds),
        "agent_steps_per_s": round(exp.total_frames * robots / seconds),
        "greedy": {"worlds": int(goals.numel()), "goals": int(goals.sum()), "steps": taken},
    }, indent=1))  # fmt: skip


if __name__ == "__main__":
    main()

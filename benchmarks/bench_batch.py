"""Agent-steps per second of the batched world (B worlds in one compiled call): bare (numpy
arrays in and out), with its results as torch tensors, and as the TorchRL env (TensorDicts,
TorchRL's step and partial reset), beside the single-world PettingZoo env, on one core,
with random actions; finished worlds are reset at once (their robots keep counting only
while a trial runs). The TorchRL env is measured bare, under the transforms of TorchRL's
multi-agent tutorials (RewardSum, StepCounter), and with a step a decision epoch (its
agent-steps are the cycles the robots moved). Where VMAS is installed it is measured in
the same run, B worlds of its give_way and navigation (2 agents) scenarios with random
discrete actions: a different physics (forces on bodies), for scale only.

Usage: python benchmarks/bench_batch.py [--batch 1024] [--steps 3000] [--scenario NAME]
       [--width MM] [--case A|B|C] [--robots N]
Prints one JSON object.
"""

import argparse
import json
import time

import numpy as np

from bodyexp import Settings
from bodyexp.model.loop.batch import BatchedWorld
from bodyexp.model.words import RUNNING


def batched(settings: Settings, batch: int, steps: int) -> dict:
    world = BatchedWorld(settings, batch)
    rng = np.random.default_rng(0)
    actions = rng.integers(0, world.n_actions, size=(steps, batch, world.robots))
    world.step(actions[0])  # compiles or loads the step outside the timing
    world.reset()
    taken = 0
    t0 = time.perf_counter()
    for k in range(steps):
        taken += world.step(actions[k])
        world.reset(world.status != RUNNING)
    seconds = time.perf_counter() - t0
    return {"agent_steps": taken, "seconds": seconds, "agent_steps_per_s": taken / seconds}


def tensors(settings: Settings, batch: int, steps: int) -> dict | None:
    """The batched world with actions in and every result out as torch tensors (one
    compiled pass writes the results into new arrays, shared with torch without a copy),
    without TorchRL's TensorDicts: what a training loop of its own pays."""
    try:
        import torch
    except ImportError:
        return None
    torch.set_num_threads(1)
    world = BatchedWorld(settings, batch)
    gen = torch.Generator().manual_seed(0)
    actions = torch.randint(0, world.n_actions, (steps, batch, world.robots), generator=gen)
    world.step(actions[0].numpy())  # compiles or loads the step outside the timing
    world.outputs()
    world.reset()
    taken = 0
    t0 = time.perf_counter()
    for k in range(steps):
        taken += world.step(actions[k].numpy())
        results, ended = world.outputs()
        out = [torch.from_numpy(a) for a in results if a is not None]  # the step's results
        if ended:  # and the reset worlds' new observations
            world.reset(world.status != RUNNING)
            out += [torch.from_numpy(a) for a in world.outputs(reward=False)[0] if a is not None]
    seconds = time.perf_counter() - t0
    return {"agent_steps": taken, "seconds": seconds, "agent_steps_per_s": taken / seconds}


def torchrl(settings: Settings, batch: int, steps: int, view: str = "cycle",
            transforms: bool = False) -> dict | None:  # fmt: skip
    """The TorchRL env (a step a cycle, or a step a decision epoch), bare or under the
    transforms of TorchRL's multi-agent tutorials (``RewardSum``, ``StepCounter``)."""
    try:
        import torch
        from torchrl.envs import RewardSum, StepCounter, TransformedEnv

        from bodyexp.interfaces.torchrl_env import BatchedRobotEnv
    except ImportError:
        return None
    torch.set_num_threads(1)
    base = BatchedRobotEnv(settings, batch=batch, steps=view)
    env = base
    if transforms:
        env = TransformedEnv(base, RewardSum(in_keys=[base.reward_key],
                                             out_keys=[("robot", "episode_reward")]))  # fmt: skip
        env.append_transform(StepCounter())
    gen = torch.Generator().manual_seed(0)
    n_act = base.world.n_actions
    actions = torch.randint(0, n_act, (steps, batch, base.robots), generator=gen)
    td = env.reset()
    taken = 0
    t0 = time.perf_counter()
    for k in range(steps):
        td["robot", "action"] = actions[k]
        _, td = env.step_and_maybe_reset(td)
        taken += base.taken
    seconds = time.perf_counter() - t0
    return {"agent_steps": taken, "seconds": seconds, "agent_steps_per_s": taken / seconds}


def vmas(scenario: str, batch: int, steps: int) -> dict | None:
    """VMAS (where it is installed) with B worlds of ``scenario`` and random discrete
    actions, on the same thread, for scale. Its physics differs from bodyexp's: VMAS
    integrates forces on bodies with mass and drag (a force-based engine with collision
    forces), bodyexp moves kinematic discs at set speeds along 45-degree headings with
    exact collision tests; a ratio of their speeds compares two simulators, not one task."""
    try:
        import torch
        import vmas as vm
    except ImportError:
        return None
    torch.set_num_threads(1)
    kwargs = {"n_agents": 2} if scenario == "navigation" else {}
    env = vm.make_env(scenario, num_envs=batch, device="cpu", continuous_actions=False,
                      seed=0, **kwargs)  # fmt: skip
    env.reset()
    n = env.n_agents
    gen = torch.Generator().manual_seed(0)
    sizes = [int(space.n) for space in env.action_space.spaces]
    env.step([torch.randint(0, k, (batch,), generator=gen) for k in sizes])
    t0 = time.perf_counter()
    for _ in range(steps):
        env.step([torch.randint(0, k, (batch,), generator=gen) for k in sizes])
    seconds = time.perf_counter() - t0
    taken = steps * batch * n
    return {"scenario": scenario, "agent_steps": taken, "seconds": seconds,
            "agent_steps_per_s": taken / seconds}  # fmt: skip


def single(settings: Settings, steps: int) -> dict:
    from bodyexp.interfaces.env import parallel_env

    env = parallel_env(settings)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    n = env.action_spaces[env.possible_agents[0]].n
    taken = 0
    t0 = time.perf_counter()
    for _ in range(steps):
        if not env.agents:
            env.reset()
        taken += len(env.agents)
        env.step({a: int(rng.integers(n)) for a in env.agents})
    seconds = time.perf_counter() - t0
    return {"agent_steps": taken, "seconds": seconds, "agent_steps_per_s": taken / seconds}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--batch", type=int, default=1024)
    ap.add_argument("--steps", type=int, default=3000)
    ap.add_argument("--scenario", default="straightway")
    ap.add_argument("--width", type=float, default=1500.0)
    ap.add_argument("--case", default="A")
    ap.add_argument("--robots", type=int, default=0)
    args = ap.parse_args()
    s = Settings().replace(**{"world.name": args.scenario, "world.width": args.width,
                              "case.name": args.case, "world.robots": args.robots})  # fmt: skip
    out = {"scenario": args.scenario, "width": args.width, "case": args.case,
           "batch": args.batch, "batched": batched(s, args.batch, args.steps),
           "batched_tensors": tensors(s, args.batch, args.steps),
           "torchrl_env": torchrl(s, args.batch, args.steps),
           "torchrl_env_transforms": torchrl(s, args.batch, args.steps, transforms=True),
           "torchrl_env_epochs": torchrl(s, args.batch, args.steps // 3, view="epoch"),
           "single_env": single(s, 5000)}  # fmt: skip
    for scenario in ("give_way", "navigation"):
        out[f"vmas_{scenario}"] = vmas(scenario, args.batch, max(100, args.steps // 10))
    out["speedup"] = out["batched"]["agent_steps_per_s"] / out["single_env"]["agent_steps_per_s"]
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()

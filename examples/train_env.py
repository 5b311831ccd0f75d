"""Train bodyexp's SMDP Q-learners through the PettingZoo API and print the convergence.

    python examples/train_env.py [--width 1200] [--case A] [--seed 0] [--trials 3000]

Any other learner plugs in the same way: read ``observations`` and ``infos``, return
actions for the agents at decision points (``infos[agent]["decision"]``).
"""

import argparse

from bodyexp import Settings
from bodyexp.interfaces.agents import SMDPQLearners
from bodyexp.interfaces.env import parallel_env


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--width", type=float, default=1200)
    ap.add_argument("--case", choices="ABC", default="A")
    ap.add_argument("--world", choices=("straightway", "crossroad"), default="straightway")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--trials", type=int, default=3000)
    args = ap.parse_args()
    s = Settings().replace(**{"world.name": args.world, "world.width": args.width,
                              "case.name": args.case})  # fmt: skip
    env = parallel_env(s)
    learners = SMDPQLearners(s, args.seed)
    streak = 0
    for trial in range(1, args.trials + 1):
        obs, infos = env.reset()
        learners.start_trial()
        outcome = None
        while env.agents:
            actions, _ = learners.act(obs, infos)
            obs, rewards, terms, truncs, infos = env.step(actions)
            learners.learn(obs, rewards, terms, truncs)
            outcome = next(i["outcome"] for i in infos.values())
        streak = streak + 1 if outcome == "goal" else 0
        if streak == s.run.convergence_streak:
            print(f"converged at trial {trial} (100 goal trials in a row)")
            return
    print(f"did not converge in {args.trials} trials")


if __name__ == "__main__":
    main()

"""bodyexp's own SMDP Q-learners, driven through the multi-agent environment's API.

They call the same compiled learning functions as the trial loop
(:func:`bodyexp.model.loop.learning.choose`, :func:`bodyexp.model.loop.learning.credit`)
and draw from one random stream in the same order (robot 0 first), so a run driven through
:mod:`bodyexp.interfaces.env` gives exactly the records and Q-tables of :func:`bodyexp.run`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..model.config import Settings
from ..model.loop.kernel import trial_arrays
from ..model.loop.learning import (
    carries_value,
    choose,
    close,
    credit,
    message_value,
    reset_learner,
)
from ..model.loop.model import Model
from ..model.loop.rng import seed_state
from ..model.loop.spaces import state_shape
from ..model.schemes import scheme
from ..model.words import N_MOVES


def agent_names(n: int) -> tuple[str, ...]:
    """The agents of a world of ``n`` robots (the names the environment uses)."""
    return tuple(f"robot_{i}" for i in range(n))


class SMDPQLearners:
    """One SMDP Q-learner per robot (each with its own Q-table, or all with one shared
    table: ``learning.shared_table``), Boltzmann selection and action adjustment."""

    def __init__(self, settings: Settings, seed: int):
        self.model = Model.build(settings)
        self.names = agent_names(self.model.robots)
        self.shared = self.model.settings.learning.shared_table
        self.q = self.model.new_q()
        self.rng = seed_state(seed)
        _, _, self.li, self.lf, _, _, _, self.w = trial_arrays(self.model.robots,
                                                               self.q.shape[2])  # fmt: skip
        self.shape = state_shape(self.model.settings)
        sch = scheme(self.model.settings.case.name)
        self.requests = sch.message == "request"
        self.answers = 3 if sch.answer else 1  # the answer factor of the message feature
        self.carried = carries_value(self.model.p)
        self.start_trial()

    def start_trial(self) -> None:
        for i in range(self.model.robots):
            reset_learner(i, self.li, self.lf)

    def table(self, i: int) -> int:
        return 0 if self.shared else i

    def state(self, observation: Any) -> int:
        """Flat state index of an observation (MultiDiscrete vector or Discrete index)."""
        if np.ndim(observation) == 0:
            return int(observation)
        return int(np.ravel_multi_index(tuple(int(v) for v in observation), self.shape))

    def request(self, observation: Any) -> int:
        """The request in an observation (schemes of requests), -1 for none."""
        if not self.requests:
            return -1
        comm = np.unravel_index(self.state(observation), self.shape)[4] // self.answers
        return int(comm) if comm < N_MOVES else -1

    def act(self, observations: dict, infos: dict) -> tuple[dict, dict]:
        """Actions for every agent; the choice happens at decision points only.

        Returns (actions, choices) where choices[agent] = (executed, selfish, request).
        """
        actions, choices = {}, {}
        for i, agent in enumerate(self.names):
            if agent not in observations:
                continue
            if not infos[agent]["decision"]:
                actions[agent] = 0  # ignored by the environment: the robot holds
                continue
            s = self.state(observations[agent])
            seen = self.request(observations[agent])
            bonus = 0.0
            if seen >= 0 and self.carried:  # the value the request carries
                k = int(infos[agent]["sender"])
                bonus = message_value(self.q, self.table(k), k, self.li, self.model.p)
            a, selfish = choose(self.q, self.table(i), i, s, seen, self.li, self.lf,
                                self.model.p, self.rng, self.w, bonus)  # fmt: skip
            actions[agent] = int(a)
            choices[agent] = (int(a), int(selfish), seen)
        return actions, choices

    def learn(self, observations: dict, rewards: dict, terminations: dict,
              truncations: dict) -> None:  # fmt: skip
        """Credit each agent's reward (Eq. 1) and close the transitions that end (Eq. 2):
        first those ended by the robot's own goal or collision, then, bootstrapping from
        the new observation, those the end of the trial cuts short (the order of the
        compiled loop, which matters when the robots share one table)."""
        for i, agent in enumerate(self.names):
            if agent in rewards:
                credit(self.q, self.table(i), i, float(rewards[agent]),
                       bool(terminations[agent]), self.li, self.lf, self.model.p)  # fmt: skip
        for i, agent in enumerate(self.names):
            if agent in rewards and truncations[agent] and not terminations[agent]:
                close(self.q, self.table(i), i, self.state(observations[agent]), False,
                      self.li, self.lf, self.model.p)  # fmt: skip

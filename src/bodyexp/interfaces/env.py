"""The paper's task as a PettingZoo ``ParallelEnv`` (``pip install 'bodyexp[env]'``).

The environment calls the very functions the compiled trial loop calls
(:func:`bodyexp.model.loop.kernel.reset`, :func:`bodyexp.model.loop.kernel.apply_action`,
:func:`bodyexp.model.loop.kernel.advance`, :func:`bodyexp.model.loop.sensing.observe`); only
the choice of actions comes from outside. One ``step`` is one decision cycle dt for every robot; the
agents are ``robot_0 .. robot_<n-1>``, as many as the scenario has robots.

SMDP semantics: an agent's action takes effect only at a *decision point*, a step where
its discrete state differs from its state at its previous decision (``infos[agent]
["decision"]``); at other steps the robot holds its speed and heading (and its request
stands) and the action is ignored. Terminations are a robot's own goal or collision;
truncations end a robot's episode for another reason (the other robot's wall
collision, the step limit), as in the model's bootstrap rule.
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import numpy as np

try:
    from gymnasium import spaces
    from pettingzoo import ParallelEnv
except ImportError as e:  # pragma: no cover
    raise ImportError("bodyexp.interfaces.env needs PettingZoo: pip install 'bodyexp[env]'") from e

from ..model.config import LEARNING_CASES, Settings, SettingsError
from ..model.loop.kernel import (
    NO_EVENT,
    REACHED,
    act,
    advance,
    decides,
    request_seen,
    reset,
    trial_arrays,
)
from ..model.loop.model import Model
from ..model.loop.rng import seed_state
from ..model.loop.robots import robot, speaks_requests
from ..model.loop.sensing import observe
from ..model.loop.spaces import n_actions, state_shape
from ..model.words import OUTCOMES, RUNNING, TIMEOUT
from .agents import agent_names


class BodyExpEnv(ParallelEnv):
    """The robots of a scenario (the paper's straightway or crossroad, or any other);
    observations are Table 2's state."""

    metadata: ClassVar[dict] = {
        "name": "bodyexp_v0", "render_modes": ["rgb_array"], "is_parallelizable": True}  # fmt: skip

    def __init__(self, settings: Settings | None = None, render_mode: str | None = None,
                 flat_observation: bool = False):  # fmt: skip
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode = {render_mode!r} is not allowed: None or 'rgb_array'")
        self.settings = (settings or Settings()).validate()
        if self.settings.case.name not in LEARNING_CASES:
            raise SettingsError(
                f"case.name = {self.settings.case.name!r} is not allowed here: the env takes "
                f"the learning cases {', '.join(LEARNING_CASES)} (ORCA drives the robots "
                "itself: `bodyexp baseline orca`)"
            )
        self.model = Model.build(self.settings)
        n = self.model.robots
        self.names = agent_names(n)
        self.render_mode = render_mode
        self.flat_observation = flat_observation
        self.possible_agents = list(self.names)
        self.agents: list[str] = []
        self._shape = state_shape(self.settings)
        n_states = math.prod(self._shape)
        obs_space = spaces.Discrete(n_states) if flat_observation else spaces.MultiDiscrete(
            np.array(self._shape, dtype=np.int64))  # fmt: skip
        self.observation_spaces = {a: obs_space for a in self.names}
        self.action_spaces = {a: spaces.Discrete(n_actions(self.settings)) for a in self.names}
        self.rf, self.ri, _, _, self._reward, self._event, _, _ = trial_arrays(
            n, n_actions(self.settings)
        )
        self._state = np.zeros(n, dtype=np.int64)
        self._rng = seed_state(0)  # the channel's draws; reseeded by reset(seed)
        self.t = 0
        self._trails: list[list[tuple[float, float]]] = [[] for _ in range(n)]
        # (sender, receiver) -> (move, accepted): the latest answer to a sender's request
        self._answers: dict[tuple[int, int], tuple[int, bool]] = {}
        self._fig = None
        self._scene = None

    def observation_space(self, agent: str) -> spaces.Space:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space:
        return self.action_spaces[agent]

    # --- the API ---------------------------------------------------------------------
    def reset(self, seed: int | None = None, options: dict | None = None):
        """Every robot at its start. The dynamics use no random numbers; ``seed`` seeds
        the action spaces (for ``sample()``)."""
        if seed is not None:
            for k, a in enumerate(self.names):
                self.action_spaces[a].seed(seed + k)
                self.observation_spaces[a].seed(seed + k)
            # the channel's draws (a channel that loses messages, channel.loss)
            self._rng = seed_state(int(seed))
        m = self.model
        w = m.world
        reset(self.rf, self.ri, w.segments, w.starts, w.goals, m.head0, m.p)
        self.t = 0
        self.agents = list(self.names)
        self._trails = [[(float(x), float(y))] for x, y in w.starts]
        self._answers = {}
        for i in range(len(self.names)):
            self._state[i] = self._observe(i)
        obs = {a: self._obs(i) for i, a in enumerate(self.names)}
        infos = {a: self._info(i, -1, None, NO_EVENT, None) for i, a in enumerate(self.names)}
        return obs, infos

    def step(self, actions: dict[str, Any]):
        m = self.model
        alive = [self.names.index(a) for a in self.agents]
        executed = {i: -1 for i in alive}
        accepted: dict[int, bool | None] = {i: None for i in alive}
        seen = {i: self._request_seen(i) for i in alive}
        decisions = {i: self._is_decision(i) for i in alive}
        for i in alive:
            agent = self.names[i]
            if agent not in actions:
                raise ValueError(f"step: no action for {agent}; agents are {self.agents}")
            a = actions[agent]
            if not self.action_spaces[agent].contains(np.int64(a)):
                n = self.action_spaces[agent].n
                raise ValueError(f"step: action {a!r} of {agent} is not allowed: 0..{n - 1}")
            if decisions[i]:
                a = int(a)
                answer = act(i, a, self._state[i], seen[i], self.rf, self.ri, m.p, self._rng)
                executed[i] = a
                # a new decision: any earlier answer to robot i is stale
                self._answers = {key: v for key, v in self._answers.items() if key[0] != i}
                if answer >= 0:
                    accepted[i] = answer == 1
                    self._answers[self._robot(i).sender, i] = (int(seen[i]), bool(accepted[i]))
        status = advance(self.rf, self.ri, m.world.segments, m.world.goals, m.p, m.cos_t,
                         m.sin_t, self._reward, self._event, self.model.robots)  # fmt: skip
        self.t += 1
        ends = status != RUNNING or self.t >= int(self.settings.run.max_steps)
        outcome = None
        if ends:
            outcome = OUTCOMES[TIMEOUT if status == RUNNING else status]
        for i in range(len(self.names)):
            r = self._robot(i)
            self._trails[i].append((r.x, r.y))
            self._state[i] = self._observe(i)
        obs, rewards, terms, truncs, infos = {}, {}, {}, {}, {}
        for i in alive:
            a = self.names[i]
            obs[a] = self._obs(i)
            rewards[a] = float(self._reward[i])
            terms[a] = bool(self._event[i] != NO_EVENT)
            truncs[a] = bool(ends and not terms[a])
            infos[a] = self._info(i, executed[i], accepted[i], int(self._event[i]), outcome)
        self.agents = [self.names[i] for i in alive
                       if not (terms[self.names[i]] or truncs[self.names[i]])]  # fmt: skip
        return obs, rewards, terms, truncs, infos

    # --- helpers ---------------------------------------------------------------------
    def _robot(self, i: int):
        return robot(self.rf, self.ri, i)

    def _observe(self, i: int) -> int:
        m = self.model
        return int(observe(i, self.rf, self.ri, m.world.goals, m.p))

    def _obs(self, i: int):
        s = int(self._state[i])
        if self.flat_observation:
            return s
        return np.array(np.unravel_index(s, self._shape), dtype=np.int64)

    def _is_decision(self, i: int) -> bool:
        return bool(decides(i, self._state[i], self.ri, self.model.p))

    def _request_seen(self, i: int) -> int:
        """The request robot ``i`` saw at its last observation, -1 none."""
        return int(request_seen(i, self.ri, self.model.p))

    def _info(self, i: int, executed: int, accepted: bool | None, event: int,
              outcome: str | None) -> dict[str, Any]:  # fmt: skip
        return {
            "decision": self._is_decision(i),
            "state": int(self._state[i]),
            "request": self._request_seen(i),
            "message": self._robot(i).seen,
            "perceived": self._robot(i).perceived,
            "sender": self._robot(i).sender,
            "executed": executed,
            "accepted": accepted,
            "event": {NO_EVENT: None, REACHED: "goal"}.get(event, "collision"),
            "outcome": outcome,
            "step": self.t,
        }

    def render(self):
        """An RGB frame (``render_mode="rgb_array"``) drawn by :class:`bodyexp.views.draw.Scene`."""
        if self.render_mode is None:
            return None
        from ..views.draw import (
            NOBODY,
            RequestView,
            RobotView,
            Scene,
            figure_size,
            leave_room,
            pyplot,  # fmt: skip
        )

        if self._fig is None:
            pyplot()  # the Agg backend, mathtext off
            from matplotlib.backends.backend_agg import FigureCanvasAgg
            from matplotlib.figure import Figure

            self._fig = Figure(figsize=figure_size(self.model.world))
            FigureCanvasAgg(self._fig)
            ax = self._fig.add_subplot()
            s = self.settings
            self._scene = Scene(ax, self.model.world, s, title=f"{s.world.name}, width "
                                f"{s.world.width:g} mm, case {s.case.name}")  # fmt: skip
            leave_room(self._fig)
        n_head = len(self.model.cos_t)
        now = [self._robot(i) for i in range(len(self.names))]
        robots = [RobotView(r.x, r.y, 360.0 * r.heading / n_head, r.speed,
                            np.array(self._trails[i]), r.active)
                  for i, r in enumerate(now)]  # fmt: skip
        reqs = []
        if speaks_requests(self.model.p):
            n = len(self.names)
            for k in range(n):
                move, to = now[k].signal, now[k].target
                if move < 0:
                    continue
                # its addressee, or every robot that hears it or has answered it
                hearers = [to] if to >= 0 else [
                    r for r in range(n) if r != k and (
                        (now[r].sender == k and now[r].seen == move)
                        or self._answers.get((k, r), (-1,))[0] == move)]  # fmt: skip
                for r in hearers:
                    answer = self._answers.get((k, r))
                    accepted = answer[1] if answer and answer[0] == move else None
                    reqs.append(RequestView(k, move, accepted, r))
                if not hearers:
                    reqs.append(RequestView(k, move, None, NOBODY))
        self._scene.update(robots, reqs, f"step {self.t}")
        return self._scene.frame_rgba()[..., :3].copy()

    def close(self) -> None:
        self._fig = None
        self._scene = None


def parallel_env(settings: Settings | None = None, render_mode: str | None = None,
                 flat_observation: bool = False) -> BodyExpEnv:  # fmt: skip
    """The environment for ``settings`` (default: the model's defaults).

    Args:
        settings: the model's settings; ``run.max_steps`` is the truncation limit.
        render_mode: None or "rgb_array".
        flat_observation: observations as one ``Discrete`` state index instead of a
            ``MultiDiscrete`` vector (size, other robot, goal, wall, message, speed).
    """
    return BodyExpEnv(settings, render_mode=render_mode, flat_observation=flat_observation)

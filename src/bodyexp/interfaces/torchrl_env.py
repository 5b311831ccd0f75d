"""The batched world as a TorchRL environment: B worlds with ``batch_size=[B]``.

:class:`BatchedRobotEnv` wraps :class:`bodyexp.model.loop.batch.BatchedWorld` (the trial
loop's own step functions, B worlds in one compiled call) in TorchRL's ``EnvBase``. The
robots are one group, ``"robot"``, as TorchRL's multi-agent convention has it: every
per-robot entry is shaped ``[B, n, ...]``.

Keys (``B`` worlds, ``n`` robots):

- ``("robot", "observation")``: Table 2's discrete state, a flat index (int64, ``[B, n]``);
- ``("robot", "decision")``: whether the robot's action takes effect at the next step
  (its SMDP decision point; bool, ``[B, n]``); an action elsewhere is ignored;
- ``("robot", "active")``: the robot is in a running trial and not at its goal;
- ``("robot", "action")``: one of Table 1's moves (and, for schemes with speech, the
  requests), int64 ``[B, n]``;
- ``("robot", "reward")`` (float64, ``[B, n, 1]``), ``("robot", "event")`` (0 none,
  1 collided, 2 reached its goal; int64 ``[B, n]``);
- ``"done"``, ``"terminated"`` (every robot at its goal, or a collision) and
  ``"truncated"`` (the step limit ``run.max_steps``), bool ``[B, 1]``.

Each step's arrays are taken out of the world once (B x n numbers, so that a rollout's
steps do not alias) and handed to torch without a further copy (``torch.from_numpy``). A
reset with ``"_reset"`` (``[B, 1]``) resets those worlds only.
"""

from __future__ import annotations

try:
    import torch
    from tensordict import TensorDict
    from torchrl.data import Binary, Categorical, Composite, Unbounded
    from torchrl.envs import EnvBase
except ImportError as e:  # pragma: no cover - depends on the extra
    raise ImportError("bodyexp's TorchRL env needs the extra: pip install 'bodyexp[deep]'") from e

import numpy as np

from ..model.config import Settings
from ..model.loop.batch import BatchedWorld
from ..model.loop.layout import RUNNING, n_states

#: A TensorDict without the checks of its shapes (tensordict's own fast constructor where
#: this version has it): the env's entries have the specs' shapes by construction.
_new = getattr(TensorDict, "_new_unsafe", TensorDict)


class BatchedRobotEnv(EnvBase):
    """B independent worlds of ``settings`` (any scenario, any number of robots).

    Args:
        settings: the model (a learning case: a communication scheme).
        batch: the number of worlds B.
        device: where the tensors live ("cpu"; the world itself steps on the CPU).
    """

    def __init__(self, settings: Settings | None = None, batch: int = 1024,
                 device: str = "cpu"):  # fmt: skip
        self.world = BatchedWorld(settings or Settings(), batch)
        b, n = self.world.batch, self.world.robots
        super().__init__(device=device, batch_size=torch.Size([b]))
        self.robots = n
        self._cpu = self.device.type == "cpu"
        states = n_states(self.world.settings)
        shape = torch.Size([b, n])
        self.observation_spec = Composite(
            robot=Composite(
                observation=Categorical(states, shape=shape, dtype=torch.int64),
                decision=Binary(n=n, shape=shape, dtype=torch.bool),
                active=Binary(n=n, shape=shape, dtype=torch.bool),
                event=Categorical(3, shape=shape, dtype=torch.int64),
                shape=shape,
            ),
            shape=torch.Size([b]),
        )
        self.action_spec = Composite(
            robot=Composite(
                action=Categorical(self.world.n_actions, shape=shape, dtype=torch.int64),
                shape=shape,
            ),
            shape=torch.Size([b]),
        )
        self.reward_spec = Composite(
            robot=Composite(reward=Unbounded(shape=(b, n, 1), dtype=torch.float64), shape=shape),
            shape=torch.Size([b]),
        )
        flag = Binary(n=1, shape=(b, 1), dtype=torch.bool)
        self.done_spec = Composite(done=flag, terminated=flag.clone(), truncated=flag.clone(),
                                   shape=torch.Size([b]))  # fmt: skip

    @property
    def settings(self) -> Settings:
        return self.world.settings

    def _tensor(self, array: np.ndarray) -> torch.Tensor:
        t = torch.from_numpy(array)
        return t if self._cpu else t.to(self.device)

    def _out(self, reward: bool = True) -> tuple[TensorDict, bool]:
        """The world's results as a TensorDict of new tensors (shared with torch as
        they are), and whether any trial ended."""
        (obs, event, decision, active, rew, done, term, trunc), ended = self.world.outputs(reward)
        t = self._tensor
        entries = {"observation": t(obs), "decision": t(decision), "active": t(active),
                   "event": t(event)}  # fmt: skip
        if reward:
            entries["reward"] = t(rew)
        # the shapes and types are the specs' by construction: no checks
        b = self.batch_size
        robot = _new(entries, batch_size=torch.Size([*b, self.robots]), device=self.device)
        out = _new({"robot": robot, "done": t(done), "terminated": t(term), "truncated": t(trunc)},
                   batch_size=b, device=self.device)  # fmt: skip
        return out, ended

    def _reset(self, tensordict: TensorDict | None = None, **kwargs) -> TensorDict:
        which = None
        if tensordict is not None and "_reset" in tensordict.keys():
            which = tensordict.get("_reset").reshape(-1).cpu().numpy()
        self.world.reset(which)
        return self._out(reward=False)[0]

    def step_and_maybe_reset(self, tensordict: TensorDict) -> tuple[TensorDict, TensorDict]:
        """TorchRL's step and partial reset in one (rollouts, collectors): the same two
        results as ``EnvBase.step_and_maybe_reset``, the step's input with ``"next"`` and
        the root of the next step, by a shorter way.

        The step's output is complete by construction (every done key, the reward in its
        spec's shape), so TorchRL's generic completion and ``step_mdp``'s key-by-key
        search are not needed: the worlds whose trial ended are reset at once, and the
        next root is the input's entries (the policy's own included) but ``"next"`` and
        the reward, with the observations and done flags of the step, or of the reset
        where there was one (as :meth:`maybe_reset` gives them). Inputs the short way
        does not cover (a partial step ``"_step"``, a preset ``"next"``, another device,
        a compiled step or hooks after ``step_mdp``) take TorchRL's own path.
        """
        keys = tensordict.keys()
        if ("_step" in keys or "next" in keys or tensordict.device != self.device
                or self.__dict__.get("_compiled_step_and_maybe_reset") is not None
                or getattr(self, "_post_step_mdp_hooks", None) is not None):  # fmt: skip
            return super().step_and_maybe_reset(tensordict)
        self._assert_tensordict_shape(tensordict)
        nxt, ended = self._step_out(tensordict)
        tensordict.set("next", nxt)
        if ended:  # the worlds whose trial ended start again: the root sees their reset
            self.world.reset(self.world.status != RUNNING)
            fresh = self._out(reward=False)[0]
        else:  # the step's observations are the next root's, as step_mdp shares them
            fresh = nxt
        robot = {k: v for k, v in tensordict.get("robot").items() if k != "reward"}
        robot.update((k, v) for k, v in fresh.get("robot").items() if k != "reward")
        root = {k: v for k, v in tensordict.items() if k not in ("next", "robot")}
        root.update({k: fresh.get(k) for k in ("done", "terminated", "truncated")})
        root["robot"] = _new(robot, batch_size=fresh.get("robot").batch_size, device=self.device)
        return tensordict, _new(root, batch_size=self.batch_size, device=self.device)

    def maybe_reset(self, tensordict: TensorDict) -> TensorDict:
        """TorchRL's partial reset (``step_and_maybe_reset``, rollouts, collectors): the
        worlds whose trial ended are reset, and the input takes the new observations.

        The same result as ``EnvBase.maybe_reset``, by a shorter way: a reset of some
        worlds leaves every other world's entries as they were, so the reset's output
        replaces the input's entries whole, where TorchRL's generic path merges them
        world by world under the reset mask (which cost more than stepping the worlds).
        One difference: an entry that the reset does not write (the step's action) is
        kept, where the generic merge sets it to 0 in the worlds it reset; the policy
        writes the next action either way.
        """
        done = tensordict.get("done")
        if not done.any():
            return tensordict
        self.world.reset(done.reshape(-1).cpu().numpy())
        return tensordict.update(self._out(reward=False)[0])

    def _step(self, tensordict: TensorDict) -> TensorDict:
        return self._step_out(tensordict)[0]

    def _step_out(self, tensordict: TensorDict) -> tuple[TensorDict, bool]:
        actions = tensordict.get(("robot", "action"))
        self.world.step(actions.cpu().numpy())
        return self._out()

    def _set_seed(self, seed: int | None) -> None:
        """The worlds' dynamics use no random numbers; the seed is the action spec's."""
        if seed is not None:
            torch.manual_seed(seed)

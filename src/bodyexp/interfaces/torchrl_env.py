"""The batched world as a TorchRL environment: B worlds with ``batch_size=[B]``.

:class:`BatchedRobotEnv` wraps :class:`bodyexp.model.loop.batch.BatchedWorld` (the trial
loop's own step functions, B worlds in one compiled call) in TorchRL's ``EnvBase``. The
robots are one group, ``"robot"`` (:attr:`BatchedRobotEnv.group_map`), as TorchRL's
multi-agent convention has it: every per-robot entry is shaped ``[B, n, ...]``.

A step is one cycle dt of every world (``steps = "cycle"``), or one SMDP decision epoch
(``steps = "epoch"``, :class:`bodyexp.model.loop.epochs.EpochWorld`): every world advances
until one of its robots ends its option, and each robot's reward is the discounted sum of
its option (Eq. 1), with the option's length. One-step learners then learn Eq. 2.

Keys (``B`` worlds, ``n`` robots, ``K`` = the sum of Table 2's component sizes):

- ``("robot", "observation")``: Table 2's discrete state, a flat index (int64, ``[B, n]``);
- ``("robot", "onehot")``: the same state one-hot per component (size, other robot, goal,
  wall, message, speed; float32 ``[B, n, K]``), the input of a network;
- ``("robot", "features")`` (with ``features=True``): the one-hot state followed by the
  rich observation of :mod:`bodyexp.model.loop.features` (float32; ``deep.neighbours``
  and ``deep.walls`` set its size);
- ``("robot", "decision")``: whether the robot's action takes effect at the next step
  (its SMDP decision point; bool, ``[B, n]``); an action elsewhere is ignored;
- ``("robot", "action_mask")``: the actions available (bool ``[B, n, actions]``): every
  action at a decision point; elsewhere action 0 alone, so that a masked policy has no
  choice (and no log-probability or entropy) where its action is not read;
- ``("robot", "active")``: the robot is in a running trial and not at its goal;
- ``("robot", "action")``: one of Table 1's moves (and, for schemes with speech, the
  requests), int64 ``[B, n]``;
- ``("robot", "reward")`` (float32, ``[B, n, 1]``), ``("robot", "event")`` (0 none,
  1 collided, 2 reached its goal; int64 ``[B, n]``);
- with ``steps = "epoch"``: ``("robot", "duration")`` the option's cycles N (int64, 0
  where the option goes on), ``("robot", "discount")`` gamma^N (float32), and
  ``("robot", "option_ended")`` (bool): the robot's option ended at this step, its
  reward is the option's;
- ``"done"``, ``"terminated"`` (every robot at its goal, or a collision) and
  ``"truncated"`` (the step limit ``run.max_steps``), bool ``[B, 1]``.

A world whose trial ended and that is stepped without a reset stays done and yields
reward 0. Each step's arrays are taken out of the world once (so that a rollout's steps do
not alias) and handed to torch without a further copy (``torch.from_numpy``). A reset with
``"_reset"`` (``[B, 1]``) resets those worlds only.
"""

from __future__ import annotations

try:
    import torch
    from tensordict import TensorDict
    from torchrl.data import Binary, Bounded, Categorical, Composite, Unbounded
    from torchrl.envs import EnvBase
except ImportError as e:  # pragma: no cover - depends on the extra
    raise ImportError("bodyexp's TorchRL env needs the extra: pip install 'bodyexp[deep]'") from e

import numpy as np

from ..model.config import Settings
from ..model.loop.batch import BatchedWorld
from ..model.loop.epochs import EpochWorld
from ..model.loop.features import batch_features, feature_size
from ..model.loop.spaces import n_states
from ..model.words import RUNNING

#: A TensorDict without the checks of its shapes (tensordict's own fast constructor where
#: this version has it): the env's entries have the specs' shapes by construction.
_new = getattr(TensorDict, "_new_unsafe", TensorDict)

#: What one step of the env is.
STEPS = ("cycle", "epoch")


class BatchedRobotEnv(EnvBase):
    """B independent worlds of ``settings`` (any scenario, any number of robots).

    Args:
        settings: the model (a learning case: a communication scheme).
        batch: the number of worlds B.
        device: where the tensors live ("cpu"; the world itself steps on the CPU).
        steps: "cycle" (a step is one cycle dt) or "epoch" (a step is one SMDP decision
            epoch; see the module's doc).
        features: add ``("robot", "features")``, the rich observation.
    """

    def __init__(self, settings: Settings | None = None, batch: int = 1024,
                 device: str = "cpu", steps: str = "cycle", features: bool = False):  # fmt: skip
        if steps not in STEPS:
            raise ValueError(f"steps = {steps!r} is not allowed: one of {', '.join(STEPS)}")
        self.epochs = EpochWorld(settings or Settings(), batch) if steps == "epoch" else None
        self.world = self.epochs.world if self.epochs else BatchedWorld(settings or Settings(),
                                                                        batch)  # fmt: skip
        self.steps = steps
        b, n = self.world.batch, self.world.robots
        super().__init__(device=device, batch_size=torch.Size([b]))
        self.robots = n
        #: The robot-steps (cycles of active robots) of the last step.
        self.taken = 0
        self._cpu = self.device.type == "cpu"
        d = self.world.settings.deep
        self._rich = (d.neighbours, d.walls) if features else None
        self._feats = (np.zeros((b, n, feature_size(d.neighbours, d.walls))) if features
                       else None)  # fmt: skip
        states = n_states(self.world.settings)
        k = int(self.world.sizes.sum())
        shape = torch.Size([b, n])
        a = self.world.n_actions

        def per_robot():  # one boolean per robot (not a vector of n bits: Binary's last dim)
            return Categorical(2, shape=shape, dtype=torch.bool)

        robot = {
            "observation": Categorical(states, shape=shape, dtype=torch.int64),
            "onehot": Bounded(0.0, 1.0, shape=(b, n, k), dtype=torch.float32),
            "decision": per_robot(),
            "action_mask": Binary(n=a, shape=(b, n, a), dtype=torch.bool),
            "active": per_robot(),
            "event": Categorical(3, shape=shape, dtype=torch.int64),
        }
        if features:
            width = k + self._feats.shape[2]
            robot["features"] = Unbounded(shape=(b, n, width), dtype=torch.float32)
        if self.epochs:
            robot["duration"] = Unbounded(shape=shape, dtype=torch.int64)
            robot["discount"] = Bounded(0.0, 1.0, shape=shape, dtype=torch.float32)
            robot["option_ended"] = per_robot()
        self.observation_spec = Composite(robot=Composite(**robot, shape=shape),
                                          shape=torch.Size([b]))  # fmt: skip
        self.action_spec = Composite(
            robot=Composite(
                action=Categorical(self.world.n_actions, shape=shape, dtype=torch.int64),
                shape=shape,
            ),
            shape=torch.Size([b]),
        )
        self.reward_spec = Composite(
            robot=Composite(reward=Unbounded(shape=(b, n, 1), dtype=torch.float32), shape=shape),
            shape=torch.Size([b]),
        )
        flag = Binary(n=1, shape=(b, 1), dtype=torch.bool)
        self.done_spec = Composite(done=flag, terminated=flag.clone(), truncated=flag.clone(),
                                   shape=torch.Size([b]))  # fmt: skip

    @property
    def settings(self) -> Settings:
        return self.world.settings

    @property
    def group_map(self) -> dict[str, list[str]]:
        """The agents of each group, as TorchRL's multi-agent envs name them: one group,
        ``"robot"``, of ``robot_0`` .. ``robot_{n-1}`` (the PettingZoo env's names)."""
        return {"robot": [f"robot_{i}" for i in range(self.robots)]}

    def _tensor(self, array: np.ndarray) -> torch.Tensor:
        t = torch.from_numpy(array)
        return t if self._cpu else t.to(self.device)

    def _out(self, reward: bool = True) -> tuple[TensorDict, bool]:
        """The world's results as a TensorDict of new tensors (shared with torch as
        they are), and whether any trial ended."""
        w = self.world
        (obs, event, decision, active, rew, done, term, trunc, hot, mask), ended = w.outputs(
            reward, dtype=np.float32, onehot=True, mask=True)  # fmt: skip
        t = self._tensor
        entries = {"observation": t(obs), "onehot": t(hot), "decision": t(decision),
                   "action_mask": t(mask), "active": t(active), "event": t(event)}  # fmt: skip
        if self._rich is not None:
            m = w.model
            batch_features(w.rf, w.ri, m.world.goals, m.world.segments, m.cos_t, m.sin_t, m.p,
                           *self._rich, self._feats)  # fmt: skip
            entries["features"] = t(np.concatenate([hot, self._feats.astype(np.float32)], 2))
        if self.epochs:
            e = self.epochs  # a reset world's are 0, 1 and False (EpochWorld.reset)
            entries["duration"] = t(e.duration.copy())
            entries["discount"] = t(e.discount.astype(np.float32))
            entries["option_ended"] = t(e.ended.copy())
        if reward:
            entries["reward"] = t(rew)
        # the shapes and types are the specs' by construction: no checks
        b = self.batch_size
        robot = _new(entries, batch_size=torch.Size([*b, self.robots]), device=self.device)
        out = _new({"robot": robot, "done": t(done), "terminated": t(term), "truncated": t(trunc)},
                   batch_size=b, device=self.device)  # fmt: skip
        return out, ended

    def _reset_worlds(self, which: np.ndarray | None) -> None:
        (self.epochs or self.world).reset(which)

    def _reset(self, tensordict: TensorDict | None = None, **kwargs) -> TensorDict:
        which = None
        if tensordict is not None and "_reset" in tensordict.keys():
            which = tensordict.get("_reset").reshape(-1).cpu().numpy()
        self._reset_worlds(which)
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
            self._reset_worlds(self.world.status != RUNNING)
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
        self._reset_worlds(done.reshape(-1).cpu().numpy())
        return tensordict.update(self._out(reward=False)[0])

    def _step(self, tensordict: TensorDict) -> TensorDict:
        return self._step_out(tensordict)[0]

    def _step_out(self, tensordict: TensorDict) -> tuple[TensorDict, bool]:
        actions = tensordict.get(("robot", "action"))
        self.taken = (self.epochs or self.world).step(actions.cpu().numpy())
        return self._out()

    def _set_seed(self, seed: int | None) -> None:
        """The worlds' dynamics use no random numbers; the seed is the action spec's."""
        if seed is not None:
            torch.manual_seed(seed)

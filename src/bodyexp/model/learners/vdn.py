"""Value factorisation on the decision epochs (``learning.learner = "vdn"``): VDN from
TorchRL's components.

The robots of ``vdn.worlds`` worlds share one Q-network of Table 2's state (one-hot per
component, as the dqn learner's); the team's value of a joint step is the sum of the
robots' values of their actions (TorchRL's ``VDNMixer``), trained by TorchRL's
``QMixerLoss`` on joint transitions drawn from its replay buffer, with a target network
copied every ``vdn.target_every`` gradient steps (``HardUpdate``).

A joint step is one decision epoch of a world (:class:`~bodyexp.model.loop.epochs.
EpochWorld`): it ends where the first option of one of its robots ends. Its reward is the
team's, the sum of every robot's rewards of the step discounted to its start (Eq. 1 over
the step), and its discount is gamma to the power of the step's cycles: TorchRL's TD(0)
target raises gamma to the per-transition ``steps_to_next_obs``, here the step's cycles,
so the target is the SMDP's R + gamma^N max Q_team(s'). A robot that does not decide at a
step goes on with its option: the only action available to it there is action 0, as the
epoch view's action mask says, and the target's max is taken over each robot's available
actions. The joint value is cut (no bootstrap) where the trial ends with every goal or a
collision, and bootstraps where it ends at the step limit.

How a request is answered: as by the tables and the dqn learner, with the paper's
Boltzmann selection and action adjustment function over the robot's own Q-values
(:func:`~bodyexp.model.loop.learning.choose_many`, at ``vdn.temperature`` while it learns):
the receiver weighs the requested move against its own choice by its values. A request
carrying the speaker's value (``adjustment.rule`` joint, both) is not available here.

The learned network is a Q-table of Table 2's states (``RunResult.q``), evaluated as the
tabular learner's (``run.evaluation_trials``). Trials are recorded as any run's
(:class:`~.trials.TrialBook`).
"""

from __future__ import annotations

import logging
import time

import numpy as np

try:
    import torch
    from tensordict import TensorDict
    from tensordict.nn import TensorDictModule, TensorDictSequential
    from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
    from torchrl.modules import MLP, QValueModule, VDNMixer
    from torchrl.objectives import HardUpdate, QMixerLoss, ValueEstimators
except ImportError as e:  # the extra is named by the learner registry
    raise ImportError("the vdn learner needs the extra: pip install 'bodyexp[deep]'") from e

from ..config import SettingsError
from ..loop.epochs import EpochWorld
from ..loop.layout import MESSAGE, MESSAGE_REQUEST, N_ACTIONS, SEEN
from ..loop.learning import carries_value, choose_many
from ..loop.spaces import n_states, state_shape
from ..words import RUNNING, TIMEOUT
from .base import Learner
from .device import device, one_thread
from .networks import Encoder
from .play import evaluate_values
from .results import RunResult
from .trials import TrialBook


class Team:
    """The robots' shared Q-network as TorchRL modules: the local values (greedy over
    the available actions) and the VDN mixer."""

    def __init__(self, width: int, hidden: int, n_act: int, robots: int, dev):
        self.net = MLP(in_features=width, out_features=n_act, num_cells=[hidden, hidden],
                       activation_class=torch.nn.ReLU, device=dev)  # fmt: skip
        self.local = TensorDictSequential(
            TensorDictModule(self.net, in_keys=[("agents", "observation")],
                             out_keys=[("agents", "action_value")]),
            QValueModule(action_space="categorical", action_value_key=("agents", "action_value"),
                         action_mask_key=("agents", "action_mask"),
                         out_keys=[("agents", "action"), ("agents", "action_value"),
                                   ("agents", "chosen_action_value")]),
        )  # fmt: skip
        self.mixer = TensorDictModule(VDNMixer(n_agents=robots, device=dev),
                                      in_keys=[("agents", "chosen_action_value")],
                                      out_keys=["chosen_action_value"])  # fmt: skip


def run_vdn(model, seed: int, rng: np.ndarray, trajectory_of: int | None,
            progress) -> RunResult:  # fmt: skip
    """Train the shared network until convergence or the trial budget (on one CPU
    thread, as the other network learners)."""
    with one_thread():
        return _run_vdn(model, seed, rng, trajectory_of, progress)


def _observe(world: EpochWorld, enc: Encoder):
    """Every robot's one-hot state (B, n, width) as a tensor, and its action mask (B, n,
    actions) as an array."""
    out, _ = world.world.outputs(reward=False, mask=True)
    hot = enc(world.world.state.reshape(-1)).reshape(world.batch, world.robots, -1)
    return hot, out[9]


def _run_vdn(model, seed, rng, trajectory_of, progress) -> RunResult:
    if trajectory_of is not None:
        raise SettingsError("trajectory_of is not allowed with learning.learner = 'vdn': "
                            "its trials run in parallel worlds")  # fmt: skip
    s = model.settings
    v = s.vdn
    dev = device("vdn.device", v.device)
    torch.manual_seed(seed)
    world = EpochWorld(s, v.worlds, model.world)
    p = world.world.model.p
    if carries_value(p):
        raise SettingsError(f"adjustment.rule = {s.adjustment.rule!r} is not allowed with "
                            "learning.learner = 'vdn': its requests carry no value of the "
                            "speaker's (use boltzmann, greedy, always or never)")  # fmt: skip
    nb, n, n_act = world.batch, world.robots, int(p[N_ACTIONS])
    enc = Encoder(state_shape(s), 0, dev)
    team = Team(enc.size, v.hidden, n_act, n, dev)
    loss = QMixerLoss(team.local, team.mixer, delay_value=True, loss_function="smooth_l1",
                      action_space="categorical")  # fmt: skip
    loss.make_value_estimator(ValueEstimators.TD0, gamma=s.learning.gamma)
    updater = HardUpdate(loss, value_network_update_interval=v.target_every)
    logging.getLogger("torchrl").setLevel(logging.WARNING)
    opt = torch.optim.Adam(loss.parameters(), lr=v.lr)
    buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(v.replay, device=dev),
                                    batch_size=v.batch)  # fmt: skip
    requests = int(p[MESSAGE]) == MESSAGE_REQUEST
    w = np.zeros(n_act)
    chosen = np.zeros(nb * n, np.int64)
    selfish = np.zeros(nb * n, np.int64)
    book = TrialBook(s, nb, n)
    stored = steps = 0
    t0 = time.perf_counter()
    hot, mask = _observe(world, enc)
    while not book.finished:
        live = world.world.active.copy()
        running = world.status == RUNNING
        decide = mask[:, :, 1:].any(-1) if n_act > 1 else live
        idx = np.flatnonzero(decide.reshape(-1))
        actions = np.zeros(nb * n, np.int64)
        if idx.size:
            with torch.no_grad():
                qv = team.net(hot.reshape(nb * n, -1)[torch.from_numpy(idx).to(dev)])
            qv = np.ascontiguousarray(qv.double().cpu().numpy()[:, None, :])
            seen = (world.world.ri[:, :, SEEN].reshape(-1)[idx] if requests
                    else np.full(idx.size, -1, np.int64))  # fmt: skip
            k = idx.size
            choose_many(qv, seen, np.zeros(k), p, rng, w, chosen[:k], selfish[:k])
            actions[idx] = chosen[:k]
            book.decided(idx, chosen[:k].copy(), seen)
        world.step(actions.reshape(nb, n))
        ended = world.status != RUNNING
        nxt, next_mask = _observe(world, enc)  # before the reset: where the step ended
        b = torch.from_numpy(np.flatnonzero(running)).to(dev)
        if b.numel():
            reward = torch.from_numpy(world.gained.sum(1)).to(dev, torch.float32)[b, None]
            done = torch.from_numpy(ended).to(dev)[b, None]
            cut = torch.from_numpy(world.status == TIMEOUT).to(dev)[b, None]
            m = b.numel()
            act = torch.from_numpy(actions.reshape(nb, n)).to(dev)[b]
            buffer.extend(TensorDict({
                "agents": TensorDict({"observation": hot[b],
                                      "action_mask": torch.from_numpy(mask).to(dev)[b],
                                      "action": act}, batch_size=[m, n]),
                "steps_to_next_obs": torch.from_numpy(world.cycles).to(dev, torch.float32)[b, None],
                "next": {"agents": TensorDict({
                    "observation": nxt[b], "action_mask": torch.from_numpy(next_mask).to(dev)[b],
                }, batch_size=[m, n]),
                         "reward": reward, "done": done, "terminated": done & ~cut},
            }, batch_size=[m], device=dev))  # fmt: skip
            stored += b.numel()
        book.rewarded(world.summed, live, world.event)
        book.ended(ended, world.status, world.world.steps)
        hot, mask = nxt, next_mask
        if ended.any():
            world.reset(ended)
            hot, mask = _observe(world, enc)
            if progress is not None:
                progress(book.done, book.budget, book.streak)
        steps += 1
        if stored >= max(v.warmup, v.batch) and steps % v.train_every == 0:
            out = loss(buffer.sample())
            opt.zero_grad()
            out["loss"].backward()
            opt.step()
            updater.step()
    seconds = time.perf_counter() - t0
    with torch.no_grad():  # the network's Q-values of every state: one shared Q-table
        q = team.net(enc(np.arange(n_states(s)))).double().cpu().numpy()[None]
    result = book.result(seed, q, seconds)
    result.network = team.net  # type: ignore[attr-defined]
    return result


LEARNER = Learner(
    name="vdn",
    run=run_vdn,
    evaluate=evaluate_values,  # the network's Q-table (RunResult.q), played by the trial loop
)

"""A policy-gradient learner on the decision epochs: PPO from TorchRL's components
(``learning.learner = "ppo"``).

The robots of ``ppo.worlds`` worlds step from decision epoch to decision epoch
(:class:`bodyexp.model.loop.epochs.EpochWorld`, the trial loop's own step functions). A
robot that decides draws its action from one policy shared by the robots (a
``MaskedCategorical`` over Table 2's one-hot state: TorchRL's ``ProbabilisticActor``);
a robot that does not decide has no choice (its action mask leaves action 0 alone), so
its step adds nothing to the policy's gradient. Every ``ppo.horizon`` epochs the
collected batch is scored by TorchRL's generalised advantage estimate with the SMDP's
discount per epoch (gamma to the power of the epoch's cycles: the return is Eq. 1 over
the whole trial, whatever the epochs' lengths) and TorchRL's ``ClipPPOLoss`` learns
from the decisions in it for ``ppo.passes`` passes. The critic is each robot's value of
its own observation (IPPO) or, with ``ppo.critic = "central"``, of every robot's (MAPPO).

How a request is answered: a policy has no action values to weigh a request with, so the
paper's adjustment function (which compares Q-values) has nothing to compare. The request
a robot perceives is part of its observation (Table 2's message component), and its
policy's draw is its answer: the request is accepted when the drawn action is the
requested move (counted as the trial loop counts it, ``kernel.act``), refused otherwise.
So a policy learns when to obey from what obeying brought it.

A robot's trial ends with its own goal or collision (no bootstrap), or when its world's
trial ends for another reason (cut short: bootstrapping from its value); rewards are
Eq. 4's per cycle. Trials are recorded as any run's (:class:`~.trials.TrialBook`); the
learned policy is evaluated greedily (``run.evaluation_trials``), the most probable
available action at each decision.
"""

from __future__ import annotations

import logging
import time

import numpy as np

try:
    import torch
    from tensordict import TensorDict
    from tensordict.nn import TensorDictModule
    from torchrl.modules import MLP, MaskedCategorical, ProbabilisticActor, ValueOperator
    from torchrl.objectives import ClipPPOLoss
    from torchrl.objectives.value.functional import vec_generalized_advantage_estimate
except ImportError as e:  # the extra is named by the learner registry
    raise ImportError("the ppo learner needs the extra: pip install 'bodyexp[deep]'") from e

from ..config import SettingsError
from ..loop.epochs import EpochWorld
from ..loop.kernel import NO_EVENT
from ..loop.layout import MESSAGE, MESSAGE_REQUEST, SEEN
from ..records import R_OUTCOME, R_STEPS, rec_int
from ..words import RUNNING
from .base import Learner
from .device import device, one_thread
from .results import Evaluation, RunResult
from .trials import TrialBook


class Agents:
    """The shared policy and the critic, as TorchRL modules over flat robot samples."""

    def __init__(self, settings, width: int, n_act: int, robots: int, dev):
        c = settings.ppo
        self.central = c.critic == "central"
        self.width, self.robots, self.dev = width, robots, dev
        act = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}[c.activation]
        logits = MLP(in_features=width, out_features=n_act, num_cells=[c.hidden, c.hidden],
                     activation_class=act, device=dev)  # fmt: skip
        self.actor = ProbabilisticActor(
            TensorDictModule(logits, in_keys=["observation"], out_keys=["logits"]),
            in_keys={"logits": "logits", "mask": "action_mask"},
            out_keys=["action"],
            distribution_class=MaskedCategorical,
            return_log_prob=True,
        )
        inputs = width * robots if self.central else width
        value = MLP(in_features=inputs, out_features=1, num_cells=[c.hidden, c.hidden],
                    activation_class=act, device=dev)  # fmt: skip
        self.critic = ValueOperator(value, in_keys=["critic_input"])

    def critic_input(self, obs: torch.Tensor) -> torch.Tensor:
        """``obs`` (..., n, width) -> each robot's critic input: its own observation, or
        (central) its own first and then the others' in their order."""
        if not self.central:
            return obs
        n = self.robots
        rows = [torch.cat([obs[..., i, :]] + [obs[..., j, :] for j in range(n) if j != i], -1)
                for i in range(n)]  # fmt: skip
        return torch.stack(rows, -2)

    def logits(self, obs: torch.Tensor) -> torch.Tensor:
        return self.actor.module[0].module(obs)


def _observe(world: EpochWorld):
    """The one-hot states and action masks of every robot now (new arrays)."""
    out, _ = world.world.outputs(reward=False, onehot=True, mask=True)
    return out[8], out[9]


def run_ppo(model, seed: int, rng: np.ndarray, trajectory_of: int | None,
            progress) -> RunResult:  # fmt: skip
    """Train the shared policy until convergence or the trial budget (on one CPU thread,
    as the dqn learner)."""
    with one_thread():
        return _run_ppo(model, seed, trajectory_of, progress)


def _run_ppo(model, seed, trajectory_of, progress) -> RunResult:
    if trajectory_of is not None:
        raise SettingsError("trajectory_of is not allowed with learning.learner = 'ppo': "
                            "its trials run in parallel worlds")  # fmt: skip
    s = model.settings
    c = s.ppo
    dev = device("ppo.device", c.device)
    torch.manual_seed(seed)
    gen = torch.Generator(device=dev).manual_seed(seed)
    world = EpochWorld(s, c.worlds, model.world)
    nb, n, n_act = world.batch, world.robots, world.n_actions
    width = int(world.world.sizes.sum())
    agents = Agents(s, width, n_act, n, dev)
    loss = ClipPPOLoss(actor_network=agents.actor, critic_network=agents.critic,
                       clip_epsilon=c.clip, entropy_coeff=c.entropy,
                       normalize_advantage=True)  # fmt: skip
    logging.getLogger("torchrl").setLevel(logging.WARNING)
    opt = torch.optim.Adam(loss.parameters(), lr=c.lr)
    requests = int(world.world.model.p[MESSAGE]) == MESSAGE_REQUEST
    gamma = s.learning.gamma
    book = TrialBook(s, nb, n)
    t0 = time.perf_counter()
    hot, mask = _observe(world)
    h = c.horizon
    while not book.finished:
        obs_t = np.zeros((h, nb, n, width), np.float32)
        mask_t = np.zeros((h, nb, n, n_act), np.bool_)
        act_t = np.zeros((h, nb, n), np.int64)
        logp_t = np.zeros((h, nb, n), np.float32)
        live_t = np.zeros((h, nb, n), np.bool_)  # in a running trial at the epoch's start
        rew_t = np.zeros((h, nb, n), np.float32)
        disc_t = np.zeros((h, nb), np.float32)
        term_t = np.zeros((h, nb, n), np.bool_)
        done_t = np.zeros((h, nb, n), np.bool_)
        next_t = np.zeros((h, nb, n, width), np.float32)
        for k in range(h):
            obs_t[k], mask_t[k] = hot, mask
            live = world.world.active
            live_t[k] = live
            with torch.no_grad():
                logits = agents.logits(torch.from_numpy(hot).to(dev))
                dist = MaskedCategorical(logits=logits, mask=torch.from_numpy(mask).to(dev))
                a = dist.sample()  # torch's generator, seeded by the run's seed
                logp = dist.log_prob(a)
            actions = a.cpu().numpy()
            act_t[k], logp_t[k] = actions, logp.cpu().numpy()
            decide = mask[:, :, 1:].any(-1) if n_act > 1 else live
            idx = np.flatnonzero(decide.reshape(-1))
            if idx.size:
                seen = (world.world.ri[:, :, SEEN].reshape(-1)[idx] if requests
                        else np.full(idx.size, -1, np.int64))  # fmt: skip
                book.decided(idx, actions.reshape(-1)[idx], seen)
            world.step(actions)
            ended = world.status != RUNNING
            rew_t[k] = world.gained
            disc_t[k] = world.passed
            own = live & (world.event != NO_EVENT)  # its own goal or collision
            cut = live & ended[:, None] & ~own  # its trial ended for another reason
            term_t[k] = own
            done_t[k] = own | cut
            book.rewarded(world.summed, live, world.event)
            book.ended(ended, world.status, world.world.steps)
            hot, mask = _observe(world)
            next_t[k] = hot  # before the reset: the state each robot's step ended in
            if ended.any():
                world.reset(ended)
                hot, mask = _observe(world)
            if progress is not None and ended.any():
                progress(book.done, book.budget, book.streak)
            if book.finished:
                break
        else:
            _learn(agents, loss, opt, gen, dev, gamma, c, obs_t, mask_t, act_t, logp_t, live_t,
                   rew_t, disc_t, term_t, done_t, next_t)  # fmt: skip
    seconds = time.perf_counter() - t0
    result = book.result(seed, np.zeros((0, 0, n_act)), seconds)
    result.policy = agents  # type: ignore[attr-defined]
    return result


def _learn(agents, loss, opt, gen, dev, gamma, c, obs_t, mask_t, act_t, logp_t, live_t, rew_t,
           disc_t, term_t, done_t, next_t) -> None:  # fmt: skip
    """GAE over the batch (time, world, robot) with the epochs' discounts, then PPO on
    the decisions in it."""
    h, nb, n, width = obs_t.shape

    def t(x):
        return torch.from_numpy(x).to(dev)

    obs, nxt = t(obs_t), t(next_t)
    with torch.no_grad():
        value = agents.critic.module(agents.critic_input(obs))  # (h, nb, n, 1)
        next_value = agents.critic.module(agents.critic_input(nxt))

    # GAE wants (batch..., time, 1): robots of worlds as the batch
    def tb(x):
        return x.permute(1, 2, 0, 3) if x.dim() == 4 else x.permute(1, 2, 0).unsqueeze(-1)

    g = t(np.broadcast_to(disc_t[:, :, None], (h, nb, n)).copy())
    # the discount of an epoch is gamma^cycles; GAE's gamma * lambda per step likewise
    adv, target = vec_generalized_advantage_estimate(
        tb(g), c.lmbda, tb(value), tb(next_value), tb(t(rew_t)), tb(t(done_t)), tb(t(term_t))
    )
    adv, target = adv.permute(2, 0, 1, 3), target.permute(2, 0, 1, 3)  # back to (h, nb, n, 1)
    chosen = t(live_t & mask_t[..., 1:].any(-1)) if mask_t.shape[-1] > 1 else t(live_t)
    keep = chosen.reshape(-1)
    data = TensorDict({
        "observation": obs.reshape(-1, width)[keep],
        "critic_input": agents.critic_input(obs).reshape(h * nb * n, -1)[keep],
        "action_mask": t(mask_t).reshape(h * nb * n, -1)[keep],
        "action": t(act_t).reshape(-1)[keep],
        "action_log_prob": t(logp_t).reshape(-1)[keep],
        "advantage": adv.reshape(-1, 1)[keep],
        "value_target": target.reshape(-1, 1)[keep],
    }, batch_size=[int(keep.sum())], device=dev)  # fmt: skip
    m = data.batch_size[0]
    if m == 0:
        return
    size = min(c.minibatch, m)
    for _ in range(c.passes):
        order = torch.randperm(m, generator=gen, device=dev)
        for start in range(0, m, size):
            part = data[order[start : start + size]]
            out = loss(part)
            total = out["loss_objective"] + out["loss_critic"] + out["loss_entropy"]
            opt.zero_grad()
            total.backward()
            torch.nn.utils.clip_grad_norm_(loss.parameters(), 1.0)
            opt.step()


def evaluate_ppo(model, result: RunResult, rng: np.ndarray,
                 temperature: float | None = None) -> Evaluation:  # fmt: skip
    """The learner interface's ``evaluate``: ``run.evaluation_trials`` trials shared out
    among at most ``ppo.worlds`` worlds (a world's next trial begins only while its share
    is not played), no learning, the most probable available action at each decision
    (``run.evaluation_temperature`` > 0, or ``temperature``: drawn from the policy's
    probabilities at that temperature)."""
    s = model.settings
    agents = result.policy  # type: ignore[attr-defined]
    trials = s.run.evaluation_trials
    world = EpochWorld(s, min(s.ppo.worlds, trials), model.world)
    nb = world.batch
    share = np.full(nb, trials // nb) + (np.arange(nb) < trials % nb)
    rec_i = np.zeros((trials, len(rec_int(world.robots))), dtype=np.int64)
    temp = s.run.evaluation_temperature if temperature is None else temperature
    gen = torch.Generator().manual_seed(int(rng[0]) % (2**63))
    played = 0
    while played < trials:
        hot, mask = _observe(world)
        with torch.no_grad():
            logits = agents.logits(torch.from_numpy(hot).to(agents.dev)).cpu()
        masked = logits.masked_fill(~torch.from_numpy(mask), float("-inf"))
        if temp > 0:
            probs = torch.softmax(masked / temp, -1)
            actions = torch.multinomial(probs.reshape(-1, probs.shape[-1]), 1,
                                        generator=gen).reshape(masked.shape[:-1])  # fmt: skip
        else:
            actions = masked.argmax(-1)
        world.step(actions.numpy())
        ended = (world.status != RUNNING) & (share > 0)
        for b in np.flatnonzero(ended):
            rec_i[played, R_OUTCOME] = world.status[b]
            rec_i[played, R_STEPS] = world.world.steps[b]
            played += 1
        share[ended] -= 1
        again = ended & (share > 0)  # a world whose share is played rests, ended
        if again.any():
            world.reset(again)
    return Evaluation.of(rec_i)


def sample_ppo(model, result: RunResult, rng: np.ndarray) -> Evaluation:
    """The learner interface's ``sample``: the learned policy played as it acts while it
    learns, each action drawn from its own probabilities (temperature 1)."""
    return evaluate_ppo(model, result, rng, temperature=1.0)


LEARNER = Learner(
    name="ppo",
    run=run_ppo,
    evaluate=evaluate_ppo,
    sample=sample_ppo,
)

"""SMDP Q-learning with one Q-network shared by the robots (``learning.learner = "dqn"``).

The paper's learner with the table replaced by a network: the robots of ``deep.worlds``
worlds (a :class:`bodyexp.model.loop.batch.BatchedWorld`, the trial loop's own step
functions) decide at the same points as the tabular learner (their discrete state
changed), with the same Boltzmann selection and action adjustment function, now over the
network's Q-values (:func:`bodyexp.model.loop.learning.choose_many`) at the network's own
temperature ``deep.temperature``; a request is weighed against the receiver's own action
by those values, as in the paper. An option (the steps
from a decision to the next) is one transition (s, a, R, gamma^N, s') with R the
discounted sum of its rewards (Eq. 1; :func:`~bodyexp.model.loop.learning.begin_options`,
:func:`~bodyexp.model.loop.learning.credit_options`), and the network learns the SMDP
target of Eq. 2, R + gamma^N max_a' Q'(s', a') (0 after the robot's own goal or
collision), from transitions drawn at random from TorchRL's replay buffer, with a target
network Q' copied every ``deep.target_every`` gradient steps (the Huber loss, Adam).
TorchRL's ``DQNLoss`` discounts every transition by one gamma; an option's discount is
gamma^N of its own length, so the target is computed here (:func:`smdp_target`).

The input is Table 2's state of the robot, one-hot per component (size, other robot,
goal, wall, message, speed). Trials are counted in the order they end (worlds ending at
the same step in the order of their numbers); the records, convergence (the paper's
streak of goal trials) and summary are those of any run.
"""

from __future__ import annotations

import logging
import time

import numpy as np

try:
    import torch
    from tensordict import TensorDict
    from torchrl.data import LazyTensorStorage, TensorDictReplayBuffer
except ImportError as e:  # the extra is named by the learner registry
    raise ImportError("the dqn learner needs the extra: pip install 'bodyexp[deep]'") from e

from ..config import SettingsError
from ..loop.batch import BatchedWorld
from ..loop.features import feature_size
from ..loop.kernel import NO_EVENT
from ..loop.layout import (
    L_ACTION,
    L_PENDING,
    L_STATE,
    MESSAGE,
    MESSAGE_REQUEST,
    N_ACTIONS,
    N_LF,
    N_LI,
    SEEN,
    SENDER,
    pack,
)
from ..loop.learning import (
    begin_options,
    carried_values,
    carries_value,
    choose_many,
    credit_options,
    reset_learner,
)
from ..loop.spaces import n_states, state_shape
from ..records import R_OUTCOME, R_STEPS, rec_int
from ..words import RUNNING
from .base import Learner
from .device import device, one_thread
from .networks import Encoder, Observer, network
from .play import evaluate_values
from .results import Evaluation, RunResult
from .trials import TrialBook


def _encoder(s, dev) -> Encoder:
    """The dqn learner's input: Table 2's state, and the rich observation where
    ``deep.observation`` asks for it."""
    d = s.deep
    rich = feature_size(d.neighbours, d.walls) if d.observation == "rich" else 0
    return Encoder(state_shape(s), rich, dev)


def smdp_target(reward_sum, gamma_n, q_next_max, ended):
    """Eq. 2's target of an option: R + gamma^N max_a' Q'(s', a'), R alone where the
    option ended with the robot's goal or collision."""
    return reward_sum + gamma_n * q_next_max * (~ended).to(reward_sum.dtype)


class Options:
    """The options in progress of ``m`` robots and the transitions they end in (with the
    robots' rich observations at an option's start and end, ``width`` numbers each)."""

    def __init__(self, m: int, width: int = 0):
        self.li = np.zeros((m, N_LI), dtype=np.int64)
        self.lf = np.zeros((m, N_LF))
        for k in range(m):
            reset_learner(k, self.li, self.lf)
        self.out = (np.zeros(m, np.int64), np.zeros(m, np.int64), np.zeros(m), np.zeros(m),
                    np.zeros(m, np.int64), np.zeros(m, np.bool_))  # fmt: skip
        self.width = width
        self.start = np.zeros((m, width))

    def _take(self, count: int, robots: np.ndarray, feats: np.ndarray) -> dict | None:
        if count == 0:
            return None
        s, a, r, g, nxt, end = (x[:count].copy() for x in self.out)
        tr = {"state": s, "action": a, "reward_sum": r, "gamma_n": g, "next": nxt, "ended": end}
        if self.width:
            tr["obs"] = self.start[robots].astype(np.float32)
            tr["next_obs"] = feats[robots].astype(np.float32)
        return tr

    def begin(self, decide, state, action, feats):
        robots = np.flatnonzero(decide & (self.li[:, L_PENDING] == 1))  # the transitions' order
        tr = self._take(begin_options(decide, state, action, self.li, self.lf, *self.out),
                        robots, feats)  # fmt: skip
        if self.width:
            self.start[decide] = feats[decide]
        return tr

    def credit(self, active, reward, terminal, cut, state, p, feats):
        robots = np.flatnonzero(active & (self.li[:, L_PENDING] == 1) & (terminal | cut))
        return self._take(credit_options(active, reward, terminal, cut, state, self.li, self.lf,
                                         p, *self.out), robots, feats)  # fmt: skip


def run_dqn(model, seed: int, rng: np.ndarray, trajectory_of: int | None,
            progress) -> RunResult:  # fmt: skip
    """Train the shared Q-network until convergence or the trial budget (on one CPU
    thread: the network is small, and a run is one task of a sweep's pool)."""
    with one_thread():
        return _run_dqn(model, seed, rng, trajectory_of, progress)


class Policy:
    """The network's decisions in a batched world: the paper's Boltzmann selection and
    action adjustment over its Q-values (:func:`~bodyexp.model.loop.learning.choose_many`),
    at the temperature of ``p``."""

    def __init__(self, world: BatchedWorld, net, enc: Encoder, options: Options, p: np.ndarray):
        self.world, self.net, self.enc, self.options, self.p = world, net, enc, options, p
        m = world.batch * world.robots
        self.n = world.robots
        self.requests = int(p[MESSAGE]) == MESSAGE_REQUEST
        self.carried = carries_value(p)
        self.w = np.zeros(int(p[N_ACTIONS]))
        self.chosen = np.zeros(m, np.int64)
        self.selfish = np.zeros(m, np.int64)

    def __call__(self, idx, state, feats, rng):
        """The actions of robots ``idx`` (flat indices; their states and observations
        now), and the requests they saw (-1 none)."""
        world, n, options = self.world, self.n, self.options
        with torch.no_grad():
            qv = self.net(self.enc(state[idx], feats[idx])).double().cpu().numpy()[:, None, :]
        seen = (world.ri[:, :, SEEN].reshape(-1)[idx] if self.requests
                else np.full(idx.size, -1, np.int64))  # fmt: skip
        bonus = np.zeros(idx.size)
        got = np.zeros(0, np.int64)
        if self.carried and (seen >= 0).any():  # the values the requests carry
            got = np.flatnonzero(seen >= 0)
            spk = (idx[got] // n) * n + world.ri[:, :, SENDER].reshape(-1)[idx[got]]
            pending = options.li[spk, L_PENDING] == 1  # else no value: 0, as the tables'
            got, spk = got[pending], spk[pending]
        if self.carried and got.size:
            with torch.no_grad():
                vals = self.net(self.enc(options.li[spk, L_STATE], options.start[spk]))
            carried = np.zeros(got.size)
            carried_values(np.ascontiguousarray(vals.double().cpu().numpy()),
                           options.li[spk, L_ACTION].copy(), self.p, carried)  # fmt: skip
            bonus[got] = carried
        choose_many(qv, seen, bonus, self.p, rng, self.w, self.chosen[: idx.size],
                    self.selfish[: idx.size])  # fmt: skip
        return self.chosen[: idx.size].copy(), seen


def _run_dqn(model, seed, rng, trajectory_of, progress) -> RunResult:
    if trajectory_of is not None:
        raise SettingsError("trajectory_of is not allowed with learning.learner = 'dqn': "
                            "its trials run in parallel worlds")  # fmt: skip
    s = model.settings
    d = s.deep
    dev = device("deep.device", d.device)
    torch.manual_seed(seed)
    world = BatchedWorld(s, d.worlds, model.world)
    p = world.model.p
    nb, n = world.batch, world.robots
    m = nb * n
    n_act = int(p[N_ACTIONS])
    enc = _encoder(s, dev)
    net = network(enc.size, d.hidden, n_act).to(dev)
    target = network(enc.size, d.hidden, n_act).to(dev)
    target.load_state_dict(net.state_dict())
    opt = torch.optim.Adam(net.parameters(), lr=d.lr)
    logging.getLogger("torchrl").setLevel(logging.WARNING)  # not a line per run
    buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(d.replay, device=dev),
                                    batch_size=d.batch)  # fmt: skip
    options = Options(m, enc.features)
    observer = Observer(world, enc, s.deep.neighbours, s.deep.walls)
    policy = Policy(world, net, enc, options, p)  # at deep.temperature: pack's slot
    book = TrialBook(s, nb, n)
    steps = 0
    updates = 0
    stored = 0

    def store(tr):
        nonlocal stored
        if tr is None:
            return
        td = TensorDict({k: torch.from_numpy(v) for k, v in tr.items()},
                        batch_size=[len(tr["state"])], device=dev)  # fmt: skip
        buffer.extend(td)
        stored += len(tr["state"])

    def features(batch, key):
        return batch[key].cpu().numpy() if enc.features else None

    def learn():
        nonlocal updates
        batch = buffer.sample()
        q = net(enc(batch["state"].cpu().numpy(), features(batch, "obs")))
        q = q.gather(1, batch["action"].unsqueeze(1))
        with torch.no_grad():
            x_next = enc(batch["next"].cpu().numpy(), features(batch, "next_obs"))
            q_next = target(x_next)
            if d.double:  # the next action the network's, its value the target's
                best = q_next.gather(1, net(x_next).argmax(dim=1, keepdim=True)).squeeze(1)
            else:
                best = q_next.max(dim=1).values
            y = smdp_target(batch["reward_sum"].float(), batch["gamma_n"].float(), best,
                            batch["ended"])  # fmt: skip
        loss = torch.nn.functional.smooth_l1_loss(q.squeeze(1), y)
        opt.zero_grad()
        loss.backward()
        opt.step()
        updates += 1
        if updates % d.target_every == 0:
            target.load_state_dict(net.state_dict())

    t0 = time.perf_counter()
    feats = observer.update()
    while not book.finished:
        state = world.state.reshape(-1).copy()
        decide = world.decision.reshape(-1)
        idx = np.flatnonzero(decide)
        actions = np.zeros(m, np.int64)
        if idx.size:
            a, seen = policy(idx, state, feats, rng)
            actions[idx] = a
            book.decided(idx, a, seen)
        store(options.begin(decide, state, actions, feats))
        active = world.active.reshape(-1).copy()
        world.step(actions.reshape(nb, n))
        steps += 1
        ended = world.status != RUNNING
        event = world.event.reshape(-1)
        terminal = active & (event != NO_EVENT)
        cut = active & np.repeat(ended, n) & (event == NO_EVENT)
        feats = observer.update()
        store(options.credit(active, world.reward.reshape(-1), terminal, cut,
                             world.state.reshape(-1), p, feats))  # fmt: skip
        book.rewarded(world.reward, active.reshape(nb, n), world.event)
        book.ended(ended, world.status, world.steps)
        world.reset(ended)
        if ended.any():
            feats = observer.update()
        if stored >= max(d.warmup, d.batch) and steps % d.train_every == 0:
            learn()
        if progress is not None and ended.any():
            progress(book.done, book.budget, book.streak)
    seconds = time.perf_counter() - t0
    if enc.features:  # the values depend on more than Table 2's state: no table of them
        q = np.zeros((0, 0, n_act))
    else:
        with torch.no_grad():  # the network's Q-values of every state: one shared Q-table
            q = net(enc(np.arange(n_states(s)))).double().cpu().numpy()[None]
    result = book.result(seed, q, seconds)
    result.network = net  # type: ignore[attr-defined]
    return result


def evaluate_dqn(model, result: RunResult, rng: np.ndarray) -> Evaluation:
    """The learner interface's ``evaluate``. With Table 2's state as input the network's
    policy is a table (``result.q``), played by the trial loop as the tabular learner's
    (:func:`~bodyexp.model.learners.play.evaluate_values`); with the rich observation it
    is played in a batched world: ``run.evaluation_trials`` trials shared out among at
    most ``deep.worlds`` worlds (a world's next trial begins only while its share is not
    played, so that short trials are not counted first), no learning, the evaluation's
    temperature."""
    s = model.settings
    if s.deep.observation != "rich":
        return evaluate_values(model, result, rng)
    with one_thread():
        return _evaluate_network(s, result.network, rng, model.world)  # type: ignore[attr-defined]


def _evaluate_network(s, net, rng, map_) -> Evaluation:
    trials = s.run.evaluation_trials
    world = BatchedWorld(s, min(s.deep.worlds, trials), map_)
    nb, n = world.batch, world.robots
    share = np.full(nb, trials // nb) + (np.arange(nb) < trials % nb)
    p = pack(s, world.robots, evaluation=True)
    enc = _encoder(s, next(net.parameters()).device)
    options = Options(nb * n, enc.features)
    observer = Observer(world, enc, s.deep.neighbours, s.deep.walls)
    policy = Policy(world, net, enc, options, p)
    rec_i = np.zeros((trials, len(rec_int(n))), dtype=np.int64)
    played = 0
    feats = observer.update()
    while played < trials:
        state = world.state.reshape(-1).copy()
        decide = world.decision.reshape(-1)
        idx = np.flatnonzero(decide)
        actions = np.zeros(nb * n, np.int64)
        if idx.size:
            actions[idx] = policy(idx, state, feats, rng)[0]
        options.begin(decide, state, actions, feats)
        active = world.active.reshape(-1).copy()
        world.step(actions.reshape(nb, n))
        event = world.event.reshape(-1)
        ended = (world.status != RUNNING) & (share > 0)
        feats = observer.update()
        options.credit(active, world.reward.reshape(-1), active & (event != NO_EVENT),
                       active & np.repeat(ended, n) & (event == NO_EVENT),
                       world.state.reshape(-1), p, feats)  # fmt: skip
        for b in np.flatnonzero(ended):
            rec_i[played, R_OUTCOME] = world.status[b]
            rec_i[played, R_STEPS] = world.steps[b]
            played += 1
        share[ended] -= 1
        again = ended & (share > 0)
        if again.any():
            world.reset(again)
            feats = observer.update()
    return Evaluation.of(rec_i)


LEARNER = Learner(
    name="dqn",
    run=run_dqn,
    evaluate=evaluate_dqn,
)

"""SMDP Q-learning with one Q-network shared by the robots (``learning.learner = "dqn"``).

The paper's learner with the table replaced by a network: the robots of ``deep.worlds``
worlds (a :class:`bodyexp.model.loop.batch.BatchedWorld`, the trial loop's own step
functions) decide at the same points as the tabular learner (their discrete state
changed), with the same Boltzmann selection and action adjustment function, now over the
network's Q-values (:func:`bodyexp.model.loop.learning.choose_many`); a request is weighed
against the receiver's own action by those values, as in the paper. An option (the steps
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
from ..loop.kernel import NO_EVENT, REACHED
from ..loop.layout import (
    GOAL,
    L_ACTION,
    L_PENDING,
    L_STATE,
    MESSAGE,
    MESSAGE_REQUEST,
    N_ACTIONS,
    N_LF,
    N_LI,
    N_MOVES,
    R_OUTCOME,
    R_STEPS,
    RUNNING,
    SEEN,
    SENDER,
    n_states,
    rec_float,
    rec_int,
    state_shape,
)
from ..loop.learning import begin_options, choose_many, credit_options, reset_learner
from .base import Learner
from .results import RunResult, learned


def smdp_target(reward_sum, gamma_n, q_next_max, ended):
    """Eq. 2's target of an option: R + gamma^N max_a' Q'(s', a'), R alone where the
    option ended with the robot's goal or collision."""
    return reward_sum + gamma_n * q_next_max * (~ended).to(reward_sum.dtype)


class Encoder:
    """Table 2's flat state index -> one-hot features per component."""

    def __init__(self, settings, device):
        self.shape = state_shape(settings)
        self.size = int(sum(self.shape))
        self.offsets = np.concatenate([[0], np.cumsum(self.shape)[:-1]]).astype(np.int64)
        self.device = device

    def __call__(self, states: np.ndarray) -> torch.Tensor:
        comps = np.stack(np.unravel_index(states, self.shape), axis=1) + self.offsets
        idx = torch.from_numpy(comps).to(self.device)
        out = torch.zeros((len(states), self.size), device=self.device)
        return out.scatter_(1, idx, 1.0)


def network(inputs: int, hidden: int, actions: int) -> torch.nn.Module:
    return torch.nn.Sequential(
        torch.nn.Linear(inputs, hidden), torch.nn.ReLU(),
        torch.nn.Linear(hidden, hidden), torch.nn.ReLU(),
        torch.nn.Linear(hidden, actions),
    )  # fmt: skip


class Options:
    """The options in progress of ``m`` robots and the transitions they end in."""

    def __init__(self, m: int):
        self.li = np.zeros((m, N_LI), dtype=np.int64)
        self.lf = np.zeros((m, N_LF))
        for k in range(m):
            reset_learner(k, self.li, self.lf)
        self.out = (np.zeros(m, np.int64), np.zeros(m, np.int64), np.zeros(m), np.zeros(m),
                    np.zeros(m, np.int64), np.zeros(m, np.bool_))  # fmt: skip

    def _take(self, count: int) -> dict[str, np.ndarray] | None:
        if count == 0:
            return None
        s, a, r, g, nxt, end = (x[:count].copy() for x in self.out)
        return {"state": s, "action": a, "reward_sum": r, "gamma_n": g, "next": nxt, "ended": end}

    def begin(self, decide, state, action):
        return self._take(begin_options(decide, state, action, self.li, self.lf, *self.out))

    def credit(self, active, reward, terminal, cut, state, p):
        return self._take(credit_options(active, reward, terminal, cut, state, self.li, self.lf,
                                         p, *self.out))  # fmt: skip


def _device(name: str) -> torch.device:
    if name == "cuda" and not torch.cuda.is_available():
        raise SettingsError("deep.device = 'cuda' is not allowed here: no CUDA device is "
                            "present (use 'cpu')")  # fmt: skip
    return torch.device(name)


def run_dqn(model, seed: int, rng: np.ndarray, trajectory_of: int | None,
            progress) -> RunResult:  # fmt: skip
    """Train the shared Q-network until convergence or the trial budget (on one CPU
    thread: the network is small, and a run is one task of a sweep's pool)."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        return _run_dqn(model, seed, rng, trajectory_of, progress)
    finally:
        torch.set_num_threads(threads)


def _run_dqn(model, seed, rng, trajectory_of, progress) -> RunResult:
    if trajectory_of is not None:
        raise SettingsError("trajectory_of is not allowed with learning.learner = 'dqn': "
                            "its trials run in parallel worlds")  # fmt: skip
    s = model.settings
    d = s.deep
    dev = _device(d.device)
    torch.manual_seed(seed)
    world = BatchedWorld(s, d.worlds)
    p = world.model.p
    nb, n = world.batch, world.robots
    m = nb * n
    n_act = int(p[N_ACTIONS])
    requests = int(p[MESSAGE]) == MESSAGE_REQUEST
    joint = s.adjustment.rule == "joint"
    enc = Encoder(s, dev)
    net = network(enc.size, d.hidden, n_act).to(dev)
    target = network(enc.size, d.hidden, n_act).to(dev)
    target.load_state_dict(net.state_dict())
    opt = torch.optim.Adam(net.parameters(), lr=d.lr)
    logging.getLogger("torchrl").setLevel(logging.WARNING)  # not a line per run
    buffer = TensorDictReplayBuffer(storage=LazyTensorStorage(d.replay, device=dev),
                                    batch_size=d.batch)  # fmt: skip
    options = Options(m)
    w = np.zeros(n_act)
    chosen = np.zeros(m, np.int64)
    selfish = np.zeros(m, np.int64)
    budget = s.run.trials
    ints, floats = rec_int(n), rec_float(n)
    rec_i = np.zeros((budget, len(ints)), dtype=np.int64)
    rec_f = np.zeros((budget, len(floats)))
    req_types = np.zeros((N_MOVES, 3), dtype=np.int64)
    counts = {k: np.zeros((nb, n), np.int64) for k in ("dec", "sent", "acc", "ref", "reached")}
    returns = np.zeros((nb, n))
    done = 0
    streak = 0
    ttc = None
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

    def learn():
        nonlocal updates
        batch = buffer.sample()
        q = net(enc(batch["state"].cpu().numpy())).gather(1, batch["action"].unsqueeze(1))
        with torch.no_grad():
            q_next = target(enc(batch["next"].cpu().numpy())).max(dim=1).values
            y = smdp_target(batch["reward_sum"].float(), batch["gamma_n"].float(), q_next,
                            batch["ended"])  # fmt: skip
        loss = torch.nn.functional.smooth_l1_loss(q.squeeze(1), y)
        opt.zero_grad()
        loss.backward()
        opt.step()
        updates += 1
        if updates % d.target_every == 0:
            target.load_state_dict(net.state_dict())

    t0 = time.perf_counter()
    stop = False
    while done < budget and not stop:
        state = world.state.reshape(-1).copy()
        decide = world.decision.reshape(-1)
        idx = np.flatnonzero(decide)
        actions = np.zeros(m, np.int64)
        if idx.size:
            with torch.no_grad():
                qv = net(enc(state[idx])).double().cpu().numpy()[:, None, :]
            seen = (world.ri[:, :, SEEN].reshape(-1)[idx] if requests
                    else np.full(idx.size, -1, np.int64))  # fmt: skip
            bonus = np.zeros(idx.size)
            got = np.zeros(0, np.int64)
            if joint and (seen >= 0).any():  # the speakers' values of their requests
                got = np.flatnonzero(seen >= 0)
                spk = (idx[got] // n) * n + world.ri[:, :, SENDER].reshape(-1)[idx[got]]
                pending = options.li[spk, L_PENDING] == 1  # else no value: 0, as the tables'
                got, spk = got[pending], spk[pending]
            if joint and got.size:
                with torch.no_grad():
                    vals = net(enc(options.li[spk, L_STATE]))
                bonus[got] = vals.double().cpu().numpy()[np.arange(got.size),
                                                         options.li[spk, L_ACTION]]  # fmt: skip
            choose_many(qv, seen, bonus, p, rng, w, chosen[: idx.size], selfish[: idx.size])
            a = chosen[: idx.size]
            actions[idx] = a
            dec = counts["dec"].reshape(-1)
            dec[idx] += 1
            spoke = a >= N_MOVES
            counts["sent"].reshape(-1)[idx[spoke]] += 1
            np.add.at(req_types[:, 0], a[spoke] - N_MOVES, 1)
            got = seen >= 0
            ok = got & (a == seen)
            counts["acc"].reshape(-1)[idx[ok]] += 1
            counts["ref"].reshape(-1)[idx[got & ~ok]] += 1
            np.add.at(req_types[:, 1], seen[got], 1)
            np.add.at(req_types[:, 2], seen[ok], 1)
        store(options.begin(decide, state, actions))
        active = world.active.reshape(-1).copy()
        world.step(actions.reshape(nb, n))
        steps += 1
        ended = world.status != RUNNING
        event = world.event.reshape(-1)
        terminal = active & (event != NO_EVENT)
        cut = active & np.repeat(ended, n) & (event == NO_EVENT)
        store(options.credit(active, world.reward.reshape(-1), terminal, cut,
                             world.state.reshape(-1), p))  # fmt: skip
        returns += world.reward * active.reshape(nb, n)
        counts["reached"] |= (world.event == REACHED).astype(np.int64)
        for b in np.flatnonzero(ended):
            if done >= budget:
                break
            row = rec_i[done]
            row[R_OUTCOME] = world.status[b]
            row[R_STEPS] = world.steps[b]
            for block, key in enumerate(("dec", "sent", "acc", "ref", "reached")):
                row[2 + block * n : 2 + (block + 1) * n] = counts[key][b]
            rec_f[done, :n] = returns[b]
            done += 1
            streak = streak + 1 if world.status[b] == GOAL else 0
            if ttc is None and streak >= s.run.convergence_streak:
                ttc = done
                stop = s.run.stop_at_convergence
            if stop:
                break
        for key in counts:
            counts[key][ended] = 0
        returns[ended] = 0.0
        world.reset(ended)
        if stored >= max(d.warmup, d.batch) and steps % d.train_every == 0:
            learn()
        if progress is not None and ended.any():
            progress(done, budget, streak)
    seconds = time.perf_counter() - t0
    with torch.no_grad():  # the network's Q-values of every state: one shared Q-table
        q = net(enc(np.arange(n_states(s)))).double().cpu().numpy()[None]
    result = learned(s, seed, rec_i, rec_f, done, ttc, q, seconds, req_types)
    result.network = net  # type: ignore[attr-defined]
    return result


LEARNER = Learner(
    name="dqn",
    title="SMDP Q-learning with one Q-network shared by the robots, on a batched world",
    run=run_dqn,
    tables=False,
    extra="deep",
    replays=False,  # its trials run in parallel worlds, one network learning from all
)

"""Decision epochs as steps: the batched world advanced from one SMDP decision epoch to
the next, for learners that take one transition per decision.

In the paper's SMDP a robot decides only where its discrete state changes (Sec. 3.1); in
between, its action holds for N cycles and it gathers Eq. 1's discounted sum. A learner
that sees the world cycle by cycle (:class:`~bodyexp.model.loop.batch.BatchedWorld`)
meets a decision at about one agent-step in four and must assemble each option itself.
:class:`EpochWorld` does that: one :meth:`EpochWorld.step` executes the actions of the
robots that decide now and then advances every running world, cycle by cycle with the
trial loop's own step functions, until some robot of that world ends its option: it
decides (its state changed), reaches its goal or collides, or the trial ends.

For each robot whose option ended at this step (``ended[b, i]``) it gives, as the trial
loop's learner sums them (:func:`bodyexp.model.loop.learning.accumulate`):

- ``reward[b, i]``: Eq. 1's R = r_t + g r_(t+1) + ... + g^(N-1) r_(t+N-1) since its
  decision;
- ``duration[b, i]``: the option's N cycles, and ``discount[b, i]`` = gamma^N, the factor
  of Eq. 2's bootstrap term;
- ``event[b, i]``: its own goal or collision during the option (no bootstrap term), else
  none: the option ended at a decision, or the trial ended for another reason (cut short:
  bootstrap from the state now).

Robots whose option goes on get reward 0 and duration 0; ``decision[b, i]`` (as the
batched world's) says which robots decide at the next step. A world whose trial ended is
not advanced again until it is reset (its rewards 0).
"""

from __future__ import annotations

import numpy as np

from ..jit import jit, unmanaged
from ..words import RUNNING, TIMEOUT
from .batch import BatchedWorld
from .kernel import NO_EVENT, act, advance, decides, request_seen
from .layout import ACTIVE, GAMMA
from .sensing import observe


@jit
def _epoch(rf, ri, segments, goals, p, cos_t, sin_t, actions, state, reward, event, status,
           steps, max_steps, rw, ev, pending, rsum, gpow, count, duration, discount,
           ended, cycles, gained, summed, passed, rng):  # fmt: skip
    """One decision epoch of every running world (see the module's doc); returns the
    robot-steps taken. ``pending``, ``rsum``, ``gpow`` and ``count`` (B x n) are the
    options in progress (Eq. 1's sum, gamma^N, N); ``gained`` (B x n) receives each
    robot's rewards of this epoch discounted to its start, ``summed`` (B x n) the same
    undiscounted, ``passed`` (B) gamma to the
    power of the epoch's cycles; ``rw`` and ``ev`` (n numbers) work space."""
    nb, n = actions.shape
    rf, ri, segments, goals, p = unmanaged(rf), unmanaged(ri), unmanaged(segments), \
        unmanaged(goals), unmanaged(p)  # fmt: skip
    cos_t, sin_t, actions, state = unmanaged(cos_t), unmanaged(sin_t), unmanaged(actions), \
        unmanaged(state)  # fmt: skip
    rw, ev = unmanaged(rw), unmanaged(ev)
    gamma = p[GAMMA]
    taken = 0
    for b in range(nb):
        cycles[b] = 0
        passed[b] = 1.0
        for i in range(n):
            gained[b, i] = 0.0
            summed[b, i] = 0.0
            reward[b, i] = 0.0
            event[b, i] = NO_EVENT
            duration[b, i] = 0
            discount[b, i] = 1.0
            ended[b, i] = False
        if status[b] != RUNNING:
            continue
        rfb, rib = rf[b], ri[b]
        for i in range(n):
            if decides(i, state[b, i], rib, p):
                act(i, actions[b, i], state[b, i], request_seen(i, rib, p), rfb, rib, p, rng[b])
                pending[b, i] = True
                rsum[b, i] = 0.0
                gpow[b, i] = 1.0
                count[b, i] = 0
        while True:
            for i in range(n):
                taken += rib[i, ACTIVE]
            st = advance(rfb, rib, segments, goals, p, cos_t, sin_t, rw, ev, n)
            steps[b] += 1
            cycles[b] += 1
            if st == RUNNING and steps[b] >= max_steps:
                st = TIMEOUT
            status[b] = st
            stop = st != RUNNING
            for i in range(n):
                gained[b, i] += passed[b] * rw[i]
                summed[b, i] += rw[i]
                state[b, i] = observe(i, rfb, rib, goals, p)
                if not pending[b, i]:
                    continue
                rsum[b, i] += gpow[b, i] * rw[i]  # Eq. 1, as learning.accumulate
                gpow[b, i] *= gamma
                count[b, i] += 1
                if ev[i] != NO_EVENT or st != RUNNING or decides(i, state[b, i], rib, p):
                    pending[b, i] = False
                    ended[b, i] = True
                    reward[b, i] = rsum[b, i]
                    duration[b, i] = count[b, i]
                    discount[b, i] = gpow[b, i]
                    event[b, i] = ev[i]
                    stop = True
            passed[b] *= gamma
            if stop:
                break
    return taken


class EpochWorld:
    """``batch`` worlds of one setting stepped from decision epoch to decision epoch
    (see the module's doc). The world's own arrays (``state``, ``status``, ``steps``,
    ``rf``, ``ri``, ...) are :attr:`world`'s; ``reward`` and ``event`` are the options'.

    Args:
        settings: the model (any learning case, any scenario and number of robots).
        batch: the number of worlds B.
    """

    def __init__(self, settings, batch: int, world=None):
        self.world = BatchedWorld(settings, batch, world)
        b, n = self.world.batch, self.world.robots
        self.settings = self.world.settings
        self.batch, self.robots, self.n_actions = b, n, self.world.n_actions
        self.pending = np.zeros((b, n), dtype=np.bool_)
        self.rsum = np.zeros((b, n))
        self.gpow = np.ones((b, n))
        self.count = np.zeros((b, n), dtype=np.int64)
        self.duration = np.zeros((b, n), dtype=np.int64)
        self.discount = np.ones((b, n))
        self.ended = np.zeros((b, n), dtype=np.bool_)
        self.cycles = np.zeros(b, dtype=np.int64)
        #: (B, n): each robot's rewards of the last step discounted to its start
        #: (sum over its cycles k of gamma^k r); (B,): gamma to the power of its cycles.
        #: A learner that sees every step (a policy gradient with a discount per step)
        #: sums these: Eq. 1 over any run of steps.
        self.gained = np.zeros((b, n))
        #: (B, n): the same rewards, undiscounted (a trial's return, as the records count it).
        self.summed = np.zeros((b, n))
        self.passed = np.ones(b)

    @property
    def state(self) -> np.ndarray:
        return self.world.state

    @property
    def reward(self) -> np.ndarray:
        """(B, n): each robot's discounted reward of the option that ended at the last
        step (Eq. 1), 0 where its option goes on."""
        return self.world.reward

    @property
    def event(self) -> np.ndarray:
        return self.world.event

    @property
    def status(self) -> np.ndarray:
        return self.world.status

    @property
    def decision(self) -> np.ndarray:
        return self.world.decision

    def reset(self, which: np.ndarray | None = None) -> np.ndarray:
        """Reset every world, or those where ``which`` is true (no option in progress in
        them); the states."""
        out = self.world.reset(which)
        sel = slice(None) if which is None else np.asarray(which, dtype=np.bool_)
        self.pending[sel] = False
        self.rsum[sel] = 0.0
        self.gpow[sel] = 1.0
        self.count[sel] = 0
        self.duration[sel] = 0
        self.discount[sel] = 1.0
        self.ended[sel] = False
        self.cycles[sel] = 0
        self.gained[sel] = 0.0
        self.summed[sel] = 0.0
        self.passed[sel] = 1.0
        return out

    def step(self, actions: np.ndarray) -> int:
        """One decision epoch of every running world with ``actions`` (B x n integers;
        used only where :attr:`decision`); returns the robot-steps (cycles) taken."""
        w = self.world
        actions = w.checked_actions(actions)
        m = w.model
        return int(_epoch(w.rf, w.ri, m.world.segments, m.world.goals, m.p, m.cos_t, m.sin_t,
                          actions, w.state, w.reward, w.event, w.status, w.steps, w.max_steps,
                          w._rw, w._ev, self.pending, self.rsum, self.gpow, self.count,
                          self.duration, self.discount, self.ended, self.cycles, self.gained,
                          self.summed, self.passed, w.rng))  # fmt: skip

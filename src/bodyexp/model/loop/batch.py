"""A batched world: B independent worlds of one setting (any scenario, any number of
robots) stepped in one compiled call, for learners that train on many worlds at once.

A step is the environment's (:class:`bodyexp.interfaces.env.BodyExpEnv`) for every world:
each robot at a decision point (active, its discrete state changed since its previous
decision) executes its action, the world advances one cycle with the trial loop's own
step functions (:func:`bodyexp.model.loop.kernel.act`, ``advance``, ``observe``), and
every robot observes its new state. A world whose trial ended (a goal for all, a
collision, the step limit) is not stepped again until it is reset.

Arrays (world ``b``, robot ``i``): ``state[b, i]`` the discrete state of Table 2,
``reward[b, i]`` and ``event[b, i]`` of the last step, ``status[b]`` RUNNING (-1) or the
trial's outcome code, ``steps[b]`` the steps of the trial so far.
"""

from __future__ import annotations

import numpy as np

from ..config import LEARNING_CASES
from ..jit import jit, jit_inline, unmanaged
from ..words import RUNNING, TIMEOUT
from .kernel import NO_EVENT, act, advance, decides, request_seen, reset
from .layout import ACTIVE, N_RF, N_RI
from .rng import seed_state
from .sensing import observe
from .spaces import n_actions, state_shape


@jit_inline
def _views5(a, b, c, d, e):
    return unmanaged(a), unmanaged(b), unmanaged(c), unmanaged(d), unmanaged(e)


@jit
def _reset(rf, ri, segments, starts, goals, head0, p, which, state, reward, event, status,
           steps):  # fmt: skip
    """Reset the worlds ``b`` with ``which[b]``: robots at their starts, their states."""
    # views that numba does not reference-count (bodyexp.model.jit.unmanaged): a world's
    # rows go to the step functions at every call; the caller holds the arrays
    rf, ri, segments, starts, goals = _views5(rf, ri, segments, starts, goals)
    head0, p, state = unmanaged(head0), unmanaged(p), unmanaged(state)
    n = rf.shape[1]
    for b in range(rf.shape[0]):
        if not which[b]:
            continue
        reset(rf[b], ri[b], segments, starts, goals, head0, p)
        for i in range(n):
            state[b, i] = observe(i, rf[b], ri[b], goals, p)
            reward[b, i] = 0.0
            event[b, i] = NO_EVENT
        status[b] = RUNNING
        steps[b] = 0


@jit
def _step(rf, ri, segments, goals, p, cos_t, sin_t, actions, state, reward, event, status,
          steps, max_steps, rw, ev, rng):  # fmt: skip
    """One cycle of every running world; returns the number of robot-steps taken. ``rw``
    and ``ev`` (n numbers each) are work space; ``rng`` (B x 6) each world's generator
    state, drawn from only by a channel that loses messages or an ablation."""
    nb, n = actions.shape
    rf, ri, segments, goals, p = _views5(rf, ri, segments, goals, p)
    cos_t, sin_t, actions, state, rw = _views5(cos_t, sin_t, actions, state, rw)
    ev = unmanaged(ev)
    taken = 0
    for b in range(nb):
        if status[b] != RUNNING:  # ended: not stepped again, nothing gained, until reset
            for i in range(n):
                reward[b, i] = 0.0
                event[b, i] = NO_EVENT
            continue
        rfb, rib = rf[b], ri[b]
        for i in range(n):
            if decides(i, state[b, i], rib, p):
                act(i, actions[b, i], state[b, i], request_seen(i, rib, p), rfb, rib, p, rng[b])
            taken += rib[i, ACTIVE]
        st = advance(rfb, rib, segments, goals, p, cos_t, sin_t, rw, ev, n)
        steps[b] += 1
        if st == RUNNING and steps[b] >= max_steps:
            st = TIMEOUT
        status[b] = st
        for i in range(n):
            reward[b, i] = rw[i]
            event[b, i] = ev[i]
            state[b, i] = observe(i, rfb, rib, goals, p)
    return taken


@jit_inline
def _flag_pair(ri, state, status, p, b, i):
    """Robot i of world b: (its action takes effect at the next step, it is active)."""
    running = status[b] == RUNNING
    return (running and decides(i, state[b, i], ri[b], p)), (running and ri[b, i, ACTIVE] == 1)


@jit
def _flags(ri, state, status, p, decision, active):
    ri, state, p = unmanaged(ri), unmanaged(state), unmanaged(p)
    for b in range(ri.shape[0]):
        for i in range(ri.shape[1]):
            decision[b, i], active[b, i] = _flag_pair(ri, state, status, p, b, i)


@jit
def onehot_into(state, sizes, row):
    """State index ``state`` one-hot per component into ``row`` (its width the sum of
    ``sizes``, the components' sizes, the last varying fastest): the network learners'
    and the environments' one encoding of Table 2's state."""
    row[:] = 0.0
    rest = state
    end = row.shape[0]
    for c in range(sizes.shape[0] - 1, -1, -1):
        end -= sizes[c]
        row[end + rest % sizes[c]] = 1.0
        rest //= sizes[c]


@jit
def onehot_rows(states, sizes, out):
    """Each of ``states`` one-hot into its row of ``out`` (:func:`onehot_into`)."""
    for k in range(states.shape[0]):
        onehot_into(states[k], sizes, out[k])


@jit
def _outputs(ri, state, status, reward, event, p, ints, bools, flags, reals, sizes, onehot,
             mask):  # fmt: skip
    """A step's results in one pass, into new arrays: ``ints`` (2, B, n) the states and
    events, ``bools`` (2, B, n) the decision and activity flags (as :func:`_flags`),
    ``flags`` (3, B, 1) done, terminated (done before the step limit) and truncated,
    ``reals`` (B, n, 1) the rewards, ``onehot`` (B, n, sum of ``sizes``) each state
    one-hot per component (of sizes ``sizes``, the last varying fastest), ``mask`` (B, n,
    actions) the actions available: every action at a decision point, else action 0
    alone (the robot's action is not read). An array with no rows is not written.
    Returns whether any world's trial ended."""
    ri, state, p = unmanaged(ri), unmanaged(state), unmanaged(p)
    ended = False
    for b in range(ri.shape[0]):
        running = status[b] == RUNNING
        for i in range(ri.shape[1]):
            ints[0, b, i] = state[b, i]
            ints[1, b, i] = event[b, i]
            decision, active = _flag_pair(ri, state, status, p, b, i)
            bools[0, b, i], bools[1, b, i] = decision, active
            if reals.shape[0] > 0:
                reals[b, i, 0] = reward[b, i]
            if onehot.shape[0] > 0:
                onehot_into(state[b, i], sizes, onehot[b, i])
            if mask.shape[0] > 0:
                mask[b, i, 0] = True
                for a in range(1, mask.shape[2]):
                    mask[b, i, a] = decision
        flags[0, b, 0] = not running
        flags[1, b, 0] = not running and status[b] != TIMEOUT
        flags[2, b, 0] = status[b] == TIMEOUT
        ended = ended or not running
    return ended


class BatchedWorld:
    """``batch`` worlds of one setting, stepped together (see the module's doc).

    Args:
        settings: the model (any learning case, any scenario and number of robots).
        batch: the number of worlds B.
    """

    def __init__(self, settings, batch: int, world=None, seed: int = 0):
        from .model import Model

        if (
            isinstance(batch, bool)
            or not isinstance(batch, (int, np.integer))
            or not (1 <= batch <= 1_000_000)
        ):
            raise ValueError(f"batch = {batch!r} is not allowed: an integer in [1, 1000000]")
        self.model = Model.build(settings, world)  # world: a map instead of the named one
        self.settings = self.model.settings
        if self.settings.case.name not in LEARNING_CASES:
            raise ValueError(f"case.name = {self.settings.case.name!r}: a batched world "
                             f"steps the learning cases {', '.join(LEARNING_CASES)}")  # fmt: skip
        b, n = int(batch), self.model.robots
        self.batch, self.robots = b, n
        self.n_actions = n_actions(self.settings)
        #: The sizes of the state's components (size, other robot, goal, wall, message,
        #: speed: :func:`~bodyexp.model.loop.spaces.state_shape`).
        self.sizes = np.array(state_shape(self.settings), dtype=np.int64)
        self.rf = np.zeros((b, n, N_RF))
        self.ri = np.zeros((b, n, N_RI), dtype=np.int64)
        self.state = np.zeros((b, n), dtype=np.int64)
        self.reward = np.zeros((b, n))
        self.event = np.zeros((b, n), dtype=np.int64)
        self.status = np.full(b, RUNNING, dtype=np.int64)
        self.steps = np.zeros(b, dtype=np.int64)
        self.max_steps = int(self.settings.run.max_steps)
        self._rw, self._ev = np.zeros(n), np.zeros(n, dtype=np.int64)  # a step's work space
        #: Each world's generator state: world b's of seed ``seed + b`` (the single env's
        #: of that seed), drawn from only by a channel that loses messages.
        self.rng = np.stack([seed_state(int(seed) + k) for k in range(b)])
        self.reset()

    def reset(self, which: np.ndarray | None = None) -> np.ndarray:
        """Reset every world, or those where ``which`` (B booleans) is true; the states."""
        which = np.ones(self.batch, dtype=np.bool_) if which is None else np.asarray(
            which, dtype=np.bool_)  # fmt: skip
        if which.shape != (self.batch,):
            raise ValueError(f"which: {which.shape} is not ({self.batch},)")
        m = self.model
        w = m.world
        _reset(self.rf, self.ri, w.segments, w.starts, w.goals, m.head0, m.p, which,
               self.state, self.reward, self.event, self.status, self.steps)  # fmt: skip
        return self.state

    def flags(self) -> tuple[np.ndarray, np.ndarray]:
        """:attr:`decision` and :attr:`active` (new arrays), in one pass."""
        decision = np.empty((self.batch, self.robots), dtype=np.bool_)
        active = np.empty((self.batch, self.robots), dtype=np.bool_)
        _flags(self.ri, self.state, self.status, self.model.p, decision, active)
        return decision, active

    def outputs(self, reward: bool = True, dtype=np.float64, onehot: bool = False,
                mask: bool = False):  # fmt: skip
        """The step's results as new arrays, in one compiled pass: (observation, event,
        decision, active, reward or None, done, terminated, truncated, one-hot or None,
        action mask or None), per robot (B, n) (the reward (B, n, 1) of ``dtype``, the
        one-hot state (B, n, sum of :func:`~bodyexp.model.loop.spaces.state_shape`)
        float32, the mask (B, n, actions): see :func:`_outputs`) and per world (B, 1);
        and whether any trial ended."""
        b, n = self.batch, self.robots
        ints = np.empty((2, b, n), dtype=np.int64)
        bools = np.empty((2, b, n), dtype=np.bool_)
        flags = np.empty((3, b, 1), dtype=np.bool_)
        reals = np.empty((b, n, 1) if reward else (0, n, 1), dtype=dtype)
        hot = np.empty((b if onehot else 0, n, int(self.sizes.sum())), dtype=np.float32)
        avail = np.empty((b if mask else 0, n, self.n_actions), dtype=np.bool_)
        ended = _outputs(self.ri, self.state, self.status, self.reward, self.event, self.model.p,
                         ints, bools, flags, reals, self.sizes, hot, avail)  # fmt: skip
        return (ints[0], ints[1], bools[0], bools[1], reals if reward else None, flags[0],
                flags[1], flags[2], hot if onehot else None, avail if mask else None), \
            bool(ended)  # fmt: skip

    @property
    def decision(self) -> np.ndarray:
        """(B, n) booleans: does the robot's action take effect at the next step?"""
        return self.flags()[0]

    @property
    def active(self) -> np.ndarray:
        """(B, n) booleans: the robot is in a running trial and not at its goal."""
        return self.flags()[1]

    def checked_actions(self, actions: np.ndarray) -> np.ndarray:
        """``actions`` as B x n int64 integers in 0..n_actions - 1 (ValueError else)."""
        actions = np.ascontiguousarray(actions, dtype=np.int64)
        if actions.shape != (self.batch, self.robots):
            raise ValueError(f"actions: {actions.shape} is not ({self.batch}, {self.robots})")
        if ((actions < 0) | (actions >= self.n_actions)).any():
            raise ValueError(f"actions must be in 0..{self.n_actions - 1}")
        return actions

    def step(self, actions: np.ndarray) -> int:
        """One cycle of every running world with ``actions`` (B x n integers; used only
        where :attr:`decision`); returns the robot-steps taken. Read ``state``,
        ``reward``, ``event``, ``status`` and ``steps`` after it (a world whose trial
        ended is not stepped: its rewards 0, no events, its status kept)."""
        actions = self.checked_actions(actions)
        m = self.model
        return int(_step(self.rf, self.ri, m.world.segments, m.world.goals, m.p, m.cos_t,
                         m.sin_t, actions, self.state, self.reward, self.event, self.status,
                         self.steps, self.max_steps, self._rw, self._ev, self.rng))  # fmt: skip

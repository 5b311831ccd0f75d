"""Whether a learned policy's communication is real: its learned values played without
learning, as they are and with every message dropped or replaced by a random one (the
ablations), and, from the played trajectories, how the robots speak (the entropy of what
they say) and how much a hearer's next action depends on what it heard (the mutual
information between the message heard and the action taken; for requests, the share
obeyed). A message that changes nothing shows as equal success in the three plays and
an information near 0 bits.

Tables only: a policy that is a table of Table 2's states (``learning.learner =
"q-table"``), whose values a run returns (``RunResult.q``)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from ..config import Settings
from ..learners.play import play_values
from ..loop.model import Model
from ..loop.rng import seed_state
from ..records import N_TRAJ, T_ACTION, T_DECIDED, T_HEARD, T_SEEN
from ..words import GOAL, N_MOVES
from .run import RunResult, run

#: Trials each of the three plays of a diagnosis takes, by default.
TRIALS = 50


@dataclass(frozen=True)
class Diagnosis:
    """What a learned policy's communication does (see the module's doc). Shares are of
    the trials of each play; bits are base-2; None where there is nothing to measure
    (no speech, no message heard, no request)."""

    trials: int
    #: Share of trials in which every robot reached its goal: played as learned, with
    #: every message dropped, with every message's content random.
    success: float
    success_dropped: float
    success_random: float
    #: Share of the decisions that are speech acts.
    speech_share: float | None
    #: Entropy of what the speech acts say (bits), and the most it could be.
    speech_entropy: float | None
    speech_entropy_max: float | None
    #: Mutual information between the message a deciding robot hears (or none) and the
    #: action it takes (bits), over the decisions of the play as learned.
    information: float | None
    #: Share of the decisions taken while a request stood that obey it.
    obeyed: float | None

    def to_dict(self) -> dict:
        return asdict(self)


def entropy(counts: np.ndarray) -> float:
    """Shannon entropy of a distribution given by counts, bits."""
    c = np.asarray(counts, dtype=float)
    c = c[c > 0]
    if c.sum() == 0:
        return 0.0
    q = c / c.sum()
    return float(-(q * np.log2(q)).sum())


def mutual_information(joint: np.ndarray) -> float:
    """Mutual information of the two variables of a table of joint counts, bits (the
    plug-in estimate: H(X) + H(Y) - H(X, Y))."""
    j = np.asarray(joint, dtype=float)
    if j.sum() == 0:
        return 0.0
    return max(0.0, entropy(j.sum(axis=1)) + entropy(j.sum(axis=0)) - entropy(j.ravel()))


def _decisions(paths: list[np.ndarray], robots: int):
    """(heard, action, request seen) of every decision of the played trajectories."""
    heard, action, request = [], [], []
    for traj in paths:
        for i in range(robots):
            o = i * N_TRAJ
            rows = traj[:, o + T_DECIDED] > 0.5
            heard.append(traj[rows, o + T_HEARD])
            action.append(traj[rows, o + T_ACTION])
            request.append(traj[rows, o + T_SEEN])
    cat = lambda xs: np.concatenate(xs).astype(np.int64) if xs else np.zeros(0, np.int64)  # noqa: E731
    return cat(heard), cat(action), cat(request)


def diagnose(result: RunResult, trials: int = TRIALS, seed: int = 0) -> Diagnosis:
    """The diagnosis of the learned tables of ``result`` (a q-table run), each play
    ``trials`` trials of the evaluation's selection (``run.evaluation_temperature``),
    its draws from ``seed``'s stream (the same for the three plays)."""
    s = result.settings
    if s.learning.learner != "q-table":
        raise ValueError(f"a diagnosis plays a table of values; learning.learner = "
                         f"{s.learning.learner!r} is not 'q-table'")  # fmt: skip
    if not 1 <= trials <= 100_000:
        raise ValueError(f"trials = {trials}: 1..100000")
    model = Model.build(s)
    n = model.robots
    success = {}
    for ablation in ("", "dropped", "random"):
        rec_i, _, paths = play_values(model, result.q, seed_state(seed), trials,
                                      ablation=ablation, traced=True)  # fmt: skip
        success[ablation] = float((rec_i[:, 0] == GOAL).mean())
        if ablation == "":
            heard, action, request = _decisions(paths, n)
    n_actions = int(result.q.shape[2])
    speech = action[action >= N_MOVES] - N_MOVES
    n_content = n_actions - N_MOVES
    spoken = None if len(action) == 0 else float((action >= N_MOVES).mean())
    h = (
        None
        if n_content <= 0 or len(speech) == 0
        else entropy(np.bincount(speech, minlength=n_content))
    )
    hmax = None if n_content <= 0 else math.log2(n_content)
    info = None
    if len(action) and (heard >= 0).any():
        values = int(heard.max()) + 2  # each content, and none (-1) as the last
        joint = np.zeros((values, n_actions))
        np.add.at(joint, (np.where(heard >= 0, heard, values - 1), action), 1)
        info = mutual_information(joint)
    obeyed = None
    asked = request >= 0
    if asked.any():
        obeyed = float((action[asked] == request[asked]).mean())
    return Diagnosis(trials, success[""], success["dropped"], success["random"], spoken, h,
                     hmax if h is not None else None, info, obeyed)  # fmt: skip


def diagnose_run(settings: Settings, seed: int, trials: int = TRIALS) -> Diagnosis:
    """The run of ``settings`` and ``seed`` (learned again: a run is a function of them),
    diagnosed; the plays draw from ``seed``'s stream."""
    return diagnose(run(settings, seed), trials, seed)

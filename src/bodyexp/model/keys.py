"""A run's key: the hash of the settings it reads and of its scenario's text.

A run is a function of its settings, its seed and its scenario. Its key (16 hex digits,
with the seed the identity of a stored run) is the SHA-256 of the settings the run reads
(:mod:`bodyexp.model.readers`), as sorted JSON, and of the digest of the scenario's text:
two runs that differ only in settings neither reads have one key, and are computed and
stored once.

Version 2 of the keys is this one. Version 1 (bodyexp 0.3.0 and before) hashed every
setting but the summaries' own and some added later at their defaults, whether the run
read them or not; :func:`key_v1` computes it, to check and migrate the databases written
then (:mod:`bodyexp.experiments.storage.store`).
"""

from __future__ import annotations

import hashlib
import json
from typing import Any

from .readers import Reading, declaration, read_keys, reading
from .world.scenario import digest, text_digest

#: The version of the keys this bodyexp makes.
KEY_VERSION = 2


def read_dict(settings: Any, r: Reading | None = None) -> dict[str, dict[str, Any]]:
    """The settings a run's key is taken of: those it reads, by section; but those that
    only the summaries read, and those added after keys of version 2 (``later``) while
    they hold their defaults."""
    out: dict[str, dict[str, Any]] = {}
    for key in read_keys(settings, r):
        meta = declaration(settings, key)
        if meta.get("by") == "analysis":
            continue
        section, _, name = key.partition(".")
        value = getattr(getattr(settings, section), name)
        if meta.get("later") and value == getattr(type(getattr(settings, section))(), name):
            continue
        out.setdefault(section, {})[name] = value
    return out


def _hash(d: dict, scenario_digest: str) -> str:
    text = json.dumps(d, sort_keys=True, separators=(",", ":")) + scenario_digest
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def key(settings: Any, scenario_text: str | None = None) -> str:
    """The key of a run of ``settings``: in the scenario of its stored text
    (``scenario_text``, as a results database holds it), or else of its file here."""
    r = reading(settings, scenario_text=scenario_text)
    d = digest(settings.world.name) if scenario_text is None else text_digest(scenario_text)
    return _hash(read_dict(settings, r), d)


# --- version 1 (bodyexp 0.3.0 and before) ------------------------------------------------
#: Every setting there was when keys of version 1 were made.
V1_KEYS = (
    "world.name world.width world.length world.start_offset world.robots robot.diameter "
    "robot.speed_min robot.speed_max robot.speed_step robot.turn_step robot.initial_speed "
    "robot.dt robot.speed_change robot.decide sensing.near_distance sensing.other_sectors "
    "sensing.goal_sectors sensing.wall_sectors sensing.sectors_centred sensing.wall_range "
    "sensing.fast_speed sensing.goal_tolerance sensing.perceive learning.alpha learning.gamma "
    "learning.temperature learning.mu learning.distance_unit learning.collision_reward "
    "learning.q_init learning.shared_table learning.learner learning.selection adjustment.rule "
    "case.name case.request_lifetime case.request_answer case.speaker_body case.hearing_range "
    "run.trials run.max_steps run.convergence_streak run.stop_at_convergence run.steps_measure "
    "run.evaluation_trials run.evaluation_temperature"
).split()
#: Version 1 left out the summaries' setting, and these at their defaults (settings and
#: whole sections added after its first databases were written).
V1_ANALYSIS = ("run.steps_measure",)
V1_ADDED_LATER = {
    "robot.speed_change": "once", "case.request_answer": "each-decision",
    "case.speaker_body": "keep-motion", "robot.decide": "on-change",
    "learning.learner": "q-table", "learning.selection": "flat", "run.evaluation_trials": 0,
    "run.evaluation_temperature": 0.0, "case.hearing_range": 1000.0,
}  # fmt: skip
V1_SECTIONS = {
    "orca": {"neighbor_distance": 1500.0, "max_neighbors": 10, "time_horizon": 10.0,
             "time_horizon_obstacles": 5.0, "margin": 5.0, "perturbation": 0.5},
    "deep": {"worlds": 32, "hidden": 64, "lr": 0.001, "batch": 128, "replay": 50000,
             "train_every": 4, "target_every": 250, "warmup": 1000, "device": "cpu",
             "observation": "table-2", "neighbours": 2, "walls": 2, "double": False,
             "temperature": 0.02},
    "ppo": {"worlds": 64, "horizon": 16, "passes": 4, "minibatch": 1024, "lr": 0.0003,
            "hidden": 64, "activation": "tanh", "clip": 0.2, "entropy": 0.01, "lmbda": 0.95,
            "critic": "local", "device": "cpu"},
    "vdn": {"worlds": 64, "hidden": 64, "lr": 0.001, "batch": 256, "replay": 100000,
            "train_every": 1, "target_every": 200, "warmup": 1000, "temperature": 0.02,
            "device": "cpu"},
}  # fmt: skip
#: Settings of a learner's section that version 1 kept in the keys of that learner's
#: runs even at their defaults.
V1_KEYED = {"deep.temperature": "dqn"}


def key_v1(settings: Any, scenario_text: str) -> str:
    """The key that bodyexp 0.3.0 and before gave a run of ``settings`` in the scenario of
    the text ``scenario_text`` (settings added since are not part of it)."""
    d: dict[str, dict[str, Any]] = {}
    for k in V1_KEYS:
        if k in V1_ANALYSIS:
            continue
        section, _, name = k.partition(".")
        value = getattr(getattr(settings, section), name)
        if k in V1_ADDED_LATER and value == V1_ADDED_LATER[k]:
            continue
        d.setdefault(section, {})[name] = value
    learner = settings.learning.learner
    for section, defaults in V1_SECTIONS.items():
        values = {n: getattr(getattr(settings, section), n) for n in defaults}
        kept = {n: v for n, v in values.items()
                if v != defaults[n] or V1_KEYED.get(f"{section}.{n}") == learner}  # fmt: skip
        if kept:
            d[section] = kept
    return _hash(d, text_digest(scenario_text))

"""Who reads each setting, and so which settings a run reads.

Every setting declares its readers (:func:`bodyexp.model.declare.setting`): every run,
every learner of the communication schemes, or only the learners that name it in their
declaration (``Declared.reads``); only under a scheme that sends messages, requests,
speech acts or messages heard within a range; only given another setting's value. A
learner's own section (``deep.*``, ``orca.*``, ...) is read by that learner alone, and a
scenario parameter (``world.width``, ``world.length``, ``world.start_offset``,
``world.robots``) only by a scenario whose expressions use it.

From these declarations a run's settings split into those it reads and those it does not:

- its key (:mod:`bodyexp.model.keys`) holds only what it reads, so that two runs that
  differ only in a setting neither reads are one run, computed and stored once;
- a run whose settings change one that it does not read is refused
  (:func:`check_read`), naming the setting and what would read it;
- :func:`normalised` gives the settings with every unread one at its default, as a sweep
  stores them.

Importing nothing of the model above the schemes, the learners' declarations and the
scenario files, so that the settings can use it.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass
from typing import Any

from .errors import SettingsError
from .registered import BASELINES, DECLARED, Declared
from .schemes.base import Scheme
from .schemes.registry import NAMES as SCHEME_NAMES
from .schemes.registry import SCHEMES, scheme
from .world.scenario import PARAMETER_SETTINGS, parameters_used

#: What a scheme must do for a setting declared with ``scheme = ...`` to be read.
SCHEME_PARTS = {
    "messages": (lambda sc: sc.message != "none", "a scheme that sends messages"),
    "requests": (lambda sc: sc.message == "request", "a scheme whose messages are requests"),
    "speech": (lambda sc: sc.speech, "a scheme with speech actions"),
    "range": (lambda sc: sc.hearers == "range",
              "a scheme whose messages are heard within case.hearing_range"),
    "symbols": (lambda sc: sc.message == "symbol", "a scheme whose messages are symbols"),
    "open": (lambda sc: sc.message != "none" and sc.hearers != "range",
             "a scheme that sends messages with no range of its own"),
}  # fmt: skip
#: The learner that owns each learner's section of the settings.
SECTION_OWNER = {d.section: name for name, d in DECLARED.items() if d.section}
#: The settings that set a scenario parameter, and that parameter.
PARAMETER_OF = {key: name for name, key in PARAMETER_SETTINGS.items()}


@dataclass(frozen=True)
class Reading:
    """What reads a run's settings: its case and scheme (None for a baseline, which sends
    nothing), the learner that plays it (None: a learner from outside, as an env's), and
    the parameters its scenario uses (None: not known, every one counts as used)."""

    case: str
    scheme: Scheme | None
    learner: Declared | None
    parameters: frozenset[str] | None

    @property
    def baseline(self) -> bool:
        return self.learner is not None and not self.learner.learns

    def describe(self) -> str:
        """The run's readers in a few words: "case C, learner q-table"."""
        if self.baseline:
            return f"case {self.case}, a baseline"
        who = f"learner {self.learner.name}" if self.learner else "a learner of one's own"
        return f"case {self.case}, {who}"


def reading(
    settings: Any, *, learner: str | None = "run", scenario_text: str | None = None
) -> Reading:
    """The readers of a run of ``settings``: its case's scheme and the learner that plays
    it (``learner = "run"``: the one its settings name; None: a learner from outside, as
    an environment's); the scenario's parameters from ``scenario_text`` (a stored
    scenario), else from its file (unknown where it cannot be read)."""
    case = settings.case.name
    if learner == "run":
        name = BASELINES.get(case, settings.learning.learner)
        declared = DECLARED.get(name)
    elif learner is None:
        declared = None
    else:
        declared = DECLARED[learner]
    sch = scheme(case) if case in SCHEME_NAMES else None
    return Reading(case, sch, declared, parameters_used(settings.world.name, scenario_text))


_DECLARATIONS: dict[tuple[type, str], dict] = {}


def declaration(settings: Any, key: str) -> dict:
    """The declaration of setting ``key`` (its field's metadata; {} for a plain field)."""
    section, _, name = key.partition(".")
    cls = type(getattr(settings, section))
    found = _DECLARATIONS.get((cls, name))
    if found is None:
        for f in dataclasses.fields(cls):
            _DECLARATIONS[cls, f.name] = dict(f.metadata)
        found = _DECLARATIONS.get((cls, name))
        if found is None:
            raise KeyError(key)
    return found


def _value(settings: Any, key: str) -> Any:
    section, _, name = key.partition(".")
    return getattr(getattr(settings, section), name)


def reads(settings: Any, key: str, r: Reading) -> bool:
    """Does a run of ``settings`` with readers ``r`` read setting ``key``?"""
    section = key.partition(".")[0]
    meta = declaration(settings, key)
    by = meta.get("by", "runs")
    if by == "analysis":
        return True
    owner = SECTION_OWNER.get(section)
    if owner is not None:
        if r.learner is None or r.learner.name != owner:
            return False
    elif by == "learners" and r.baseline:
        return False
    elif by == "declared" and (r.learner is None or key not in r.learner.reads):
        return False
    param = PARAMETER_OF.get(key)
    if param is not None and r.parameters is not None and param not in r.parameters:
        return False
    part = meta.get("scheme", "")
    if part and (r.scheme is None or not SCHEME_PARTS[part][0](r.scheme)):
        return False
    given = meta.get("given")
    if given is not None:
        other, want = given
        if not reads(settings, other, r):
            return False
        value = _value(settings, other)
        if not (value > 0 if want == "positive" else value == want):
            return False
    return True


_KEYS: dict[type, list[str]] = {}


def keys(settings: Any) -> list[str]:
    """Every setting's dotted key, in the order of the declarations."""
    cls = type(settings)
    if cls not in _KEYS:
        _KEYS[cls] = [f"{sec.name}.{f.name}" for sec in dataclasses.fields(cls)
                      for f in dataclasses.fields(sec.default_factory)]  # fmt: skip
    return _KEYS[cls]


def read_keys(settings: Any, r: Reading | None = None) -> list[str]:
    """The settings a run of ``settings`` reads (readers ``r``, by default its own): the
    same for every settings of one reading and the same values of the settings that
    readers are given (``given``), so found once for each."""
    r = r or reading(settings)
    conditions = tuple(_value(settings, k) for k in _given_keys(type(settings)))
    cache = _READ_KEYS.setdefault((type(settings), r, conditions), None)
    if cache is None:
        cache = [k for k in keys(settings) if reads(settings, k, r)]
        _READ_KEYS[type(settings), r, conditions] = cache
    return list(cache)


#: The settings each reading reads, by (Settings class, reading, given settings' values).
_READ_KEYS: dict[tuple, list[str] | None] = {}


@functools.cache
def _given_keys(cls: type) -> tuple[str, ...]:
    """The settings that a declaration's ``given`` names (their values decide readers)."""
    out = []
    for sec in dataclasses.fields(cls):
        for f in dataclasses.fields(sec.default_factory):
            given = f.metadata.get("given")
            if given is not None and given[0] not in out:
                out.append(given[0])
    return tuple(out)


def _default(settings: Any, key: str) -> Any:
    section, _, name = key.partition(".")
    return getattr(type(getattr(settings, section))(), name)


def _with(settings: Any, changes: dict[str, Any]) -> Any:
    """``settings`` with dotted keys changed (not validated)."""
    by_section: dict[str, dict[str, Any]] = {}
    for key, value in changes.items():
        section, _, name = key.partition(".")
        by_section.setdefault(section, {})[name] = value
    return dataclasses.replace(settings, **{
        sec: dataclasses.replace(getattr(settings, sec), **v) for sec, v in by_section.items()
    })  # fmt: skip


def _valid(settings: Any) -> bool:
    try:
        settings.validate(world=False)
    except SettingsError:
        return False
    return True


def unread(settings: Any, r: Reading | None = None) -> list[str]:
    """The settings that differ from their defaults and that a run of ``settings``
    (readers ``r``) does not read, but those that cannot return to their default without
    breaking a check of the settings they go with (as ``robot.initial_speed`` below a
    lowered ``robot.speed_max`` where only ``speed_max`` is read)."""
    r = r or reading(settings)
    out = []
    for key in keys(settings):
        if key == "world.robots":
            continue  # a scenario of a fixed count refuses any other count itself
        value = _value(settings, key)
        default = _default(settings, key)
        if value == default or reads(settings, key, r):
            continue
        if _valid(_with(settings, {key: default})):
            out.append(key)
    return out


def normalised(settings: Any, r: Reading | None = None) -> Any:
    """``settings`` with every setting that its run does not read at its default (as
    :func:`unread` allows): what the run is, however it was asked for."""
    r = r or reading(settings)
    changes = {k: _default(settings, k) for k in unread(settings, r)}
    if not changes:
        return settings
    out = _with(settings, changes)
    if _valid(out):
        return out
    for key, default in changes.items():  # some resets go together: one at a time
        trial = _with(settings, {key: default})
        if _valid(trial):
            settings = trial
    return settings


def readers_of(settings: Any, key: str) -> str:
    """What reads setting ``key``, in words: "the learner q-table", "a scheme whose
    messages are heard within case.hearing_range (E)", "every run"."""
    section = key.partition(".")[0]
    meta = declaration(settings, key)
    by = meta.get("by", "runs")
    if by == "analysis":
        return "the summaries of stored runs (never a run: not part of its key)"
    parts = []
    owner = SECTION_OWNER.get(section)
    part = meta.get("scheme", "")
    given = meta.get("given")
    if owner is not None:
        d = DECLARED[owner]
        parts.append(f"the {owner} baseline (case.name = {d.baseline!r})" if d.baseline
                     else f"the learner {owner} (learning.learner = {owner!r})")  # fmt: skip
    elif by == "declared":
        names = [n for n, d in DECLARED.items() if key in d.reads]
        parts.append(f"the learner{'s' if len(names) > 1 else ''} {', '.join(names)}")
    elif by == "learners":
        parts.append("the runs of a learner (not " + ", ".join(f"case {c}" for c in BASELINES)
                     + ")")  # fmt: skip
    else:
        parts.append("every run")
    if part:
        cases = [sc.name for sc in SCHEMES if SCHEME_PARTS[part][0](sc)]
        parts.append(f"under {SCHEME_PARTS[part][1]} (case {', '.join(cases)})")
    if given is not None:
        other, want = given
        parts.append(f"when {other} > 0" if want == "positive" else f"when {other} = {want!r}")
    if key in PARAMETER_OF:
        parts.append(f"whose scenario uses the parameter {PARAMETER_OF[key]}")
    return " ".join(parts)


def why_unread(settings: Any, key: str, r: Reading) -> str:
    """Why a run of ``settings`` (readers ``r``) does not read ``key``, and what would."""
    value = _value(settings, key)
    text = f"{key} = {value!r} is not read by this run ({r.describe()})"
    param = PARAMETER_OF.get(key)
    if param is not None and r.parameters is not None and param not in r.parameters:
        used = ", ".join(sorted(r.parameters & set(PARAMETER_SETTINGS))) or "none"
        return (f"{text}: the scenario {settings.world.name} does not use the parameter "
                f"{param} (it uses: {used})")  # fmt: skip
    text += f": it is read by {readers_of(settings, key)}"
    if r.learner is not None:
        for i in r.learner.instead:
            if i.model == key:
                text += f"; {r.learner.name} {i.verb} {i.own}"
    return text


def check_read(settings: Any, r: Reading | None = None) -> None:
    """Refuse settings that change one their run does not read (SettingsError naming the
    first such setting and what would read it)."""
    r = r or reading(settings)
    found = unread(settings, r)
    if found:
        more = f" (and {len(found) - 1} more: {', '.join(found[1:])})" if len(found) > 1 else ""
        raise SettingsError(why_unread(settings, found[0], r) + more)

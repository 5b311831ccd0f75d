"""A setting's declaration: its default, range or choices, unit and note, and the check
of a section's values against them.

The settings of the model (:mod:`bodyexp.model.config`) and those each learner declares
for itself (:mod:`bodyexp.model.registered`) are written with :func:`setting`; importing
nothing of the model but its errors, so that a learner's section is declared below the
settings that gather it.
"""

from __future__ import annotations

from dataclasses import field, fields
from typing import Any

from .errors import SettingsError

#: Where a network learner trains.
DEVICES = ("cpu", "cuda")

#: Largest length of a map, mm (10 km), and largest speed or body size: beyond them
#: squared distances could overflow.
MAX_LENGTH = 1e7
#: Largest magnitude of a reward-like setting (keeps every Q value finite).
MAX_REWARD = 1e6
#: Largest step limit of a trial, and largest integer setting otherwise.
MAX_STEPS = 10_000_000
MAX_INT = 10**9


def _check(cond: bool, key: str, allowed: str, value: Any) -> None:
    if not cond:
        raise SettingsError(f"{key} = {value!r} is not allowed: {allowed}")


def _num(v: float) -> str:
    return str(int(v)) if float(v).is_integer() and abs(v) < 1e15 else f"{v:g}"


def _within(key: str, value: Any, lo: float, hi: float, *, lo_open: bool = False,
            hi_open: bool = False, unit: str = "") -> None:  # fmt: skip
    """value in the interval (lo, hi], [lo, hi), ... as the flags say."""
    ok = (lo < value if lo_open else lo <= value) and (value < hi if hi_open else value <= hi)
    interval = f"{'(' if lo_open else '['}{_num(lo)}, {_num(hi)}{')' if hi_open else ']'}"
    _check(ok, key, f"a number in {interval}{' ' + unit if unit else ''}", value)


#: Who reads a setting (``by``): every run, the baselines' too; every learner of the
#: communication schemes (not a baseline); only the learners whose declaration names it
#: (``Declared.reads``); or no run at all, only the summaries of stored runs (never part
#: of a run's key). A learner's own section is read by that learner alone, whatever its
#: fields say. See :mod:`bodyexp.model.readers`.
BY = ("runs", "learners", "declared", "analysis")
#: What a run's scheme must do for a setting to be read (``scheme``; "" any scheme).
SCHEME_PARTS = ("messages", "requests", "speech", "range", "symbols", "open")


def setting(default: Any, *, lo: float | None = None, hi: float | None = None,
            lo_open: bool = False, unit: str = "", note: str = "",
            choices: tuple[str, ...] | None = None, kernel: bool = False,
            by: str = "runs", scheme: str = "", given: tuple[str, Any] | None = None,
            later: bool = False) -> Any:  # fmt: skip
    """A setting's declaration: its default, the values it may take (a number or an
    integer in [lo, hi], ``lo_open`` for (lo, hi]; or one of ``choices``), its unit, a
    note on a special value, and whether the compiled code reads it (``kernel``: it then
    has a slot of the parameter vector, ``bodyexp.model.loop.layout.SLOT``). Its meaning
    and source are the docstring under it. Checks that involve other settings are the
    section's ``validate``.

    Who reads it: ``by`` (one of :data:`BY`), only under a scheme that does ``scheme``
    (one of :data:`SCHEME_PARTS`), and only ``given`` another setting's value (``(key,
    value)``, or ``(key, "positive")`` for a number above 0). A run's key holds the
    settings it reads and no other; ``later`` marks a setting added after the keys of
    stored runs were made (version 2): left out of a key while it holds its default, so
    that those runs keep their keys."""
    if by not in BY:
        raise ValueError(f"by = {by!r}: one of {', '.join(BY)}")
    if scheme and scheme not in SCHEME_PARTS:
        raise ValueError(f"scheme = {scheme!r}: one of {', '.join(SCHEME_PARTS)}")
    return field(default=default, metadata={"lo": lo, "hi": hi, "lo_open": lo_open,
                                            "unit": unit, "note": note, "choices": choices,
                                            "kernel": kernel, "by": by, "scheme": scheme,
                                            "given": given, "later": later})  # fmt: skip


def again(section: type, name: str, default: Any) -> Any:
    """The declaration of setting ``name`` of ``section`` (a dataclass) with another
    default: a learner's section that shares a base section's settings but not all of its
    defaults says so in one line, the values it takes and who reads it declared once."""
    f = section.__dataclass_fields__[name]  # type: ignore[attr-defined]
    return field(default=default, metadata=f.metadata)


def _declared(section: str, obj: Any) -> None:
    """Check each setting of a section against its declaration (:func:`setting`)."""
    for f in fields(obj):
        m = f.metadata
        if not m:
            continue
        key, value = f"{section}.{f.name}", getattr(obj, f.name)
        if m["choices"] is not None:
            _check(value in m["choices"], key, f"one of {', '.join(m['choices'])}", value)
        elif m["lo"] is not None:
            if f.type in (int, "int"):
                ok = m["lo"] <= value <= m["hi"]
                unit = f" {m['unit']}" if m["unit"] else ""
                note = f" ({m['note']})" if m["note"] else ""
                _check(ok, key, f"an integer in [{m['lo']}, {m['hi']}]{unit}{note}", value)
            else:
                _within(key, value, m["lo"], m["hi"], lo_open=m["lo_open"], unit=m["unit"])


class Section:
    """A section of the settings: its fields are :func:`setting` declarations, checked
    by :func:`_declared`; ``validate`` adds the checks that involve several of them."""

    def validate(self) -> None:
        """Checks that involve several settings of the section (none by default)."""

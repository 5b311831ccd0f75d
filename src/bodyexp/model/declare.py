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


def setting(default: Any, *, lo: float | None = None, hi: float | None = None,
            lo_open: bool = False, unit: str = "", note: str = "",
            choices: tuple[str, ...] | None = None, kernel: bool = False) -> Any:  # fmt: skip
    """A setting's declaration: its default, the values it may take (a number or an
    integer in [lo, hi], ``lo_open`` for (lo, hi]; or one of ``choices``), its unit, a
    note on a special value, and whether the compiled code reads it (``kernel``: it then
    has a slot of the parameter vector, ``bodyexp.model.loop.layout.SLOT``). Its meaning
    and source are the docstring under it. Checks that involve other settings are the
    section's ``validate``."""
    return field(default=default, metadata={"lo": lo, "hi": hi, "lo_open": lo_open,
                                            "unit": unit, "note": note, "choices": choices,
                                            "kernel": kernel})  # fmt: skip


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

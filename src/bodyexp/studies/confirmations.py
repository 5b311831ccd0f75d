"""Confirmation tables read back: each study's ``<name>-confirmation.csv`` checked as a file
from anyone, and several drawn together as one forest plot (``bodyexp forest``)."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Any

from ..model.errors import SettingsError
from ..model.files import clipped, regular_file

#: The columns a confirmation table must have.
COLUMNS = ("hypothesis", "effect", "low", "high", "confirmed", "seeds")
#: The largest confirmation table read, bytes, and its most rows.
MAX_BYTES = 4 * 2**20
MAX_ROWS = 2000


def row_of(name: str, effect: float, low: float, high: float, confirmed: bool,
           rate_against: Any = None, explores: str = "",
           robust: bool | None = None) -> dict[str, Any]:  # fmt: skip
    """A row of the forest plot: a difference of two rates when the hypothesis compares two
    cases (it has the other case's rate), a probability otherwise; the temperature the
    learner explored at named where the hypothesis does not name it; ``robust`` False marks
    a confirmation as weak (None: a table from before the protocol said)."""
    label = name
    if explores and "T = " not in name:
        t = f", T = {explores.rsplit('=', 1)[-1].strip()}"
        head, sep, learner = name.rpartition(" (")
        label = f"{head}{t}{sep}{learner}" if sep and name.endswith(")") else name + t
    kind = "probability" if rate_against in (None, "") else "difference"
    strength = "no" if not confirmed else "weak" if robust is False else "robust"
    return {"label": label, "kind": kind, "effect": effect, "low": low, "high": high,
            "confirmed": confirmed, "strength": strength}  # fmt: skip


def read_table(path: str | Path) -> tuple[str, list[dict[str, Any]]]:
    """The heading (study and seed block) and the forest rows of one confirmation CSV,
    every cell checked: a bad file is refused naming the file, row and column."""
    p = regular_file(path, "confirmation table")
    if p.stat().st_size > MAX_BYTES:
        raise SettingsError(f"confirmation table {clipped(p)!r} is larger than "
                            f"{MAX_BYTES // 2**20} MiB")  # fmt: skip
    try:
        text = p.read_text(encoding="utf-8")
    except (UnicodeDecodeError, OSError) as e:
        raise SettingsError(f"confirmation table {clipped(p)!r} cannot be read: {e}") from None
    reader = csv.DictReader(io.StringIO(text))
    missing = [c for c in COLUMNS if c not in (reader.fieldnames or [])]
    if missing:
        raise SettingsError(f"confirmation table {clipped(p)!r} lacks the columns "
                            f"{', '.join(missing)} (a file written by `bodyexp study --confirm` "
                            "has them)")  # fmt: skip
    rows, seeds = [], set()
    for i, r in enumerate(reader, start=2):
        if i - 1 > MAX_ROWS:
            raise SettingsError(f"confirmation table {clipped(p)!r}: more than {MAX_ROWS} rows")
        where = f"confirmation table {clipped(p)!r}, line {i}"
        nums = [_number(r, c, where) for c in ("effect", "low", "high")]
        if not nums[1] <= nums[0] <= nums[2]:
            raise SettingsError(f"{where}: effect {nums[0]:g} is not within its interval "
                                f"[{nums[1]:g}, {nums[2]:g}]")  # fmt: skip
        if r["confirmed"] not in ("True", "False"):
            raise SettingsError(f"{where}, column confirmed: {clipped(r['confirmed'])!r} is "
                                "not True or False")  # fmt: skip
        robust = r.get("robust")
        if robust not in (None, "True", "False"):
            raise SettingsError(f"{where}, column robust: {clipped(robust)!r} is not True or "
                                "False")  # fmt: skip
        seeds.add(r["seeds"])
        rows.append(row_of(clipped(r["hypothesis"], 200), *nums, r["confirmed"] == "True",
                           r.get("detail_rate_against"), r.get("detail_explores") or "",
                           None if robust is None else robust == "True"))  # fmt: skip
    if not rows:
        raise SettingsError(f"confirmation table {clipped(p)!r} holds no hypothesis")
    study = p.name.removesuffix(".csv").removesuffix("-confirmation").removesuffix("-confirm")
    block = ", ".join(sorted(clipped(s, 40) for s in seeds))
    return f"{study} (seeds {block})", rows


def _number(r: dict[str, str], column: str, where: str) -> float:
    try:
        v = float(r[column])
    except (TypeError, ValueError):
        raise SettingsError(f"{where}, column {column}: {clipped(r[column])!r} is not a "
                            "number") from None  # fmt: skip
    if not math.isfinite(v) or not -1.0 <= v <= 1.0:
        raise SettingsError(f"{where}, column {column}: {v!r} is not in [-1, 1]")
    return v


def draw(paths: list[str | Path], out: Path, stem: str, title: str) -> list[Path]:
    """One forest plot of the confirmation tables ``paths``, a group per table."""
    from ..views.forest import plot_forest

    groups = [read_table(p) for p in paths]
    return plot_forest(groups, out, stem, title)

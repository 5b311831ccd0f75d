"""The seed ledger: which blocks of seeds each study explored and confirmed on.

A conclusion drawn from some seeds is a hypothesis until it holds on seeds that did not
choose it. The ledger (``ledger.toml`` beside this module, shipped with the package) lists
every block of seeds a study of the project has used; a study's confirmation block is the
block ``bodyexp study NAME --confirm`` runs it on. :func:`check` refuses a confirmation
block that overlaps any other block, of any study.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..model.errors import SettingsError
from ..model.loop.rng import MAX_SEED
from ..model.shipped import folder
from ..model.tomlfile import read_toml

USES = ("exploration", "confirmation")
BLOCK_KEYS = ("study", "use", "first", "runs", "note")


def shipped_path() -> Path:
    """The ledger the package ships."""
    return folder("bodyexp", "studies") / "ledger.toml"


@dataclass(frozen=True)
class Block:
    """A block of seeds: ``first`` .. ``first + runs - 1``, used by ``study`` for ``use``."""

    study: str
    use: str
    first: int
    runs: int
    note: str = ""

    @property
    def last(self) -> int:
        return self.first + self.runs - 1

    def overlaps(self, other: Block) -> bool:
        return self.first <= other.last and other.first <= self.last

    def __str__(self) -> str:
        return f"{self.study}'s {self.use} block, seeds {self.first}-{self.last}"


@dataclass(frozen=True)
class Ledger:
    blocks: tuple[Block, ...]
    source: str

    def confirmation(self, study: str) -> Block:
        """The confirmation block of ``study`` (SettingsError where it has none)."""
        found = [b for b in self.blocks if b.study == study and b.use == "confirmation"]
        if not found:
            have = sorted({b.study for b in self.blocks if b.use == "confirmation"})
            raise SettingsError(
                f"the seed ledger ({self.source}) has no confirmation block for the study "
                f"{study!r} (it has one for {', '.join(have) or 'none'}): add one, of seeds no "
                "study has used, or give --ledger FILE"
            )
        return found[0]

    def used(self, first: int, runs: int) -> list[Block]:
        """The blocks that seeds ``first`` .. ``first + runs - 1`` overlap."""
        probe = Block("", "", first, runs)
        return [b for b in self.blocks if b.overlaps(probe)]


def _block(entry: Any, k: int, source: str) -> Block:
    where = f"{source}: blocks[{k}]"
    if not isinstance(entry, dict):
        raise SettingsError(f"{where} is not allowed: a table")
    unknown = [key for key in entry if key not in BLOCK_KEYS]
    if unknown:
        raise SettingsError(f"{where}: unknown key {unknown[0]!r}: allowed are "
                            f"{', '.join(BLOCK_KEYS)}")  # fmt: skip
    study, use = entry.get("study"), entry.get("use")
    if not isinstance(study, str) or not study.strip():
        raise SettingsError(f"{where}.study = {study!r} is not allowed: a study's name")
    if use not in USES:
        raise SettingsError(f"{where}.use = {use!r} is not allowed: one of {', '.join(USES)}")
    first, runs = entry.get("first"), entry.get("runs")
    for key, value, low in (("first", first, 0), ("runs", runs, 1)):
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value < MAX_SEED:
            raise SettingsError(f"{where}.{key} = {value!r} is not allowed: an integer in "
                                f"[{low}, 2**63)")  # fmt: skip
    if first + runs > MAX_SEED:
        raise SettingsError(f"{where}: seeds up to {first + runs - 1} are not allowed: below 2**63")
    note = entry.get("note", "")
    if not isinstance(note, str):
        raise SettingsError(f"{where}.note = {note!r} is not allowed: a text")
    return Block(study, use, first, runs, note)


def load(path: str | Path | None = None) -> Ledger:
    """The ledger at ``path`` (the shipped one by default), checked (:func:`check`)."""
    p = Path(path) if path is not None else shipped_path()
    data = read_toml(p, "seed ledger")
    unknown = [key for key in data if key != "blocks"]
    if unknown:
        raise SettingsError(f"{p}: unknown section [{unknown[0]}]: a ledger has [[blocks]]")
    entries = data.get("blocks", [])
    if not isinstance(entries, list):
        raise SettingsError(f"{p}: blocks must be [[blocks]] tables")
    ledger = Ledger(tuple(_block(e, k, str(p)) for k, e in enumerate(entries)), str(p))
    check(ledger)
    return ledger


def check(ledger: Ledger) -> None:
    """Refuse a confirmation block that overlaps another block, and a study with two
    confirmation blocks."""
    seen: dict[str, Block] = {}
    for k, b in enumerate(ledger.blocks):
        if b.use != "confirmation":
            continue
        if b.study in seen:
            raise SettingsError(f"{ledger.source}: {b.study!r} has two confirmation blocks "
                                f"({seen[b.study]} and {b})")  # fmt: skip
        seen[b.study] = b
        for j, other in enumerate(ledger.blocks):
            if j != k and b.overlaps(other):
                raise SettingsError(f"{ledger.source}: {b} overlaps {other}: a confirmation "
                                    "block must be seeds no study has used")  # fmt: skip

"""The kinds of study there are: each a module of this package with a ``STUDY``.

A new kind is a module beside these and one line of :data:`REGISTERED`; a file declares
its kind in its ``[study]`` table (``kind = "scenes"``), and :func:`run_study` looks it
up there, never by the file's other keys.
"""

from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any

from ..model.errors import SettingsError
from ..model.files import safe_name
from .base import Options, Outcome, Runner, Study

REGISTERED = {
    "sensitivity": "sensitivity",
    "readings": "readings",
    "search": "search",
    "scenes": "scenes",
    "learners": "learners",
    "verdict": "verdict",
    "channel": "channel",
}
KINDS: tuple[str, ...] = tuple(REGISTERED)


def study(kind: str) -> Study:
    """The study of kind ``kind`` (SettingsError naming the kinds for another)."""
    if kind not in REGISTERED:
        raise SettingsError(f"study.kind = {kind!r} is not allowed: one of {', '.join(KINDS)}")
    found = importlib.import_module(f"{__package__}.{REGISTERED[kind]}").STUDY
    if found.kind != kind:
        raise ImportError(f"study module {REGISTERED[kind]} declares {found.kind!r}, "
                          f"registered as {kind!r}")  # fmt: skip
    return found


def declared(data: dict[str, Any], source: str) -> tuple[Study, dict[str, Any]]:
    """The study a file's contents declare (``[study] kind``), and the contents (its
    parser accepts the declaration)."""
    table = data.get("study")
    if not isinstance(table, dict) and isinstance(data.get("sweep"), dict):
        raise SettingsError(f"{source} is a sweep file ([sweep]), not a study: run it with "
                            f"`bodyexp sweep {source}`")  # fmt: skip
    if not isinstance(table, dict):
        raise SettingsError(f"{source}: a study file needs a [study] table with its kind "
                            f"(kind = one of {', '.join(KINDS)})")  # fmt: skip
    if "kind" not in table:
        raise SettingsError(f"{source}: [study] declares no kind: add kind = \"...\", one of "
                            f"{', '.join(KINDS)}")  # fmt: skip
    kind = table["kind"]
    if not isinstance(kind, str):
        raise SettingsError(f"{source}: study.kind = {kind!r} is not allowed: one of "
                            f"{', '.join(KINDS)}")  # fmt: skip
    return study(kind), data


def load(path: str | Path, quick: bool = False) -> tuple[Study, dict[str, Any], str]:
    """A study file's study, its contents as run (its quick variant with ``quick``) and
    its name."""
    from ..experiments.spec import study_variant
    from ..model.config import read_toml

    data = study_variant(read_toml(Path(path), "study file"), quick, str(path))
    found, rest = declared(data, str(path))
    name = rest["study"].get("name", Path(path).stem)
    return found, rest, name if isinstance(name, str) else str(name)


def shipped() -> dict[str, str]:
    """The shipped study files (``configs/*.toml`` with a [study] table): name -> kind."""
    from ..experiments.spec import folder
    from ..model.config import read_toml

    out = {}
    for path in sorted(folder("bodyexp.experiments", "configs").glob("*.toml")):
        table = read_toml(path, "study file").get("study")
        if isinstance(table, dict) and table.get("kind") in REGISTERED:
            out[path.stem] = table["kind"]
    return out


def refused_options(found: Study, options: Options) -> list[str]:
    """The options given that the study does not take."""
    given = {"runs": options.runs is not None, "screening_only": options.screening_only}
    return [k for k, on in given.items() if on and k not in found.takes]


def run_study(path: str | Path, runner: Runner, *, quick: bool = False,
              out: str | Path | None = None, options: Options | None = None,
              confirm: bool = False, ledger: str | Path | None = None) -> Outcome:  # fmt: skip
    """Run the study of file ``path`` with ``runner``; its tables and figures go to
    ``out`` (default ``results/<name>``). With ``confirm``, its hypotheses are judged on
    the confirmation block of the seed ledger (``ledger``, default the shipped one):
    :func:`bodyexp.studies.confirm.confirm`."""
    options = options or Options()
    found, data, name = load(path, quick)
    wrong = refused_options(found, options)
    if wrong:
        raise SettingsError(f"{', '.join(wrong)} is not an option of a {found.kind} study")
    folder = Path(out) if out is not None else Path("results") / safe_name(name)
    if confirm:
        from .confirm import confirm as confirm_study

        return confirm_study(found, data, str(path), folder, runner, options, ledger)
    return found.run(data, str(path), folder, runner, options)

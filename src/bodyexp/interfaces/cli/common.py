"""What every command shares: the error a bad input raises, the model-settings options,
checks of paths and options made before any work starts, the progress bar."""

from __future__ import annotations

import argparse
import importlib.util
import os
import tempfile
from pathlib import Path

from ...model.config import (
    ADJUSTMENT_RULES,
    CASES,
    WORLDS,
    Settings,
    SettingsError,
    from_dict,
    load_toml,
    parse_assignment,
)
from ...model.files import check_path_text, one_line, regular_file

EXIT_USAGE = 2
#: The largest text file a command reads (a notes file).
MAX_TEXT = 4 * 2**20

#: Optional extras: the module each needs, and what it is for.
EXTRAS = {
    "figures": ("matplotlib", "figures and animations"),
    "report": (("markdown_it", "nh3", "matplotlib"), "the reproduction report"),
    "parquet": ("pyarrow", "Parquet files"),
    "dask": ("distributed", "a Dask cluster"),
    "env": ("pettingzoo", "the PettingZoo environment"),
    "orca": ("pyrvo", "ORCA baselines"),
    "search": ("optuna", "a search over readings"),
    "deep": (("torch", "torchrl", "tensordict"), "the deep learners and the TorchRL env"),
}


class CLIError(Exception):
    """A bad command line or input; printed on one line without a traceback, exit 2."""


def require(extra: str) -> None:
    """Refuse, before any work, a command whose optional extra is not installed."""
    modules, what = EXTRAS[extra]
    if any(importlib.util.find_spec(m) is None
           for m in ((modules,) if isinstance(modules, str) else modules)):  # fmt: skip
        raise CLIError(
            f"{what}: the '{extra}' extra is not installed: pip install 'bodyexp[{extra}]'"
        )


def positive(option: str, value: int | float, low: float = 1, high: float | None = None) -> None:
    """Refuse an option value outside [low, high]."""
    if not (low <= value and (high is None or value <= high)):
        rng = f">= {low:g}" if high is None else f"in [{low:g}, {high:g}]"
        raise CLIError(f"{option} {value!r} is not allowed: {rng}")


def _guarded(check):
    """A path check whose own system errors (a folder on the way that cannot be
    entered) are bad inputs too."""

    def guarded(option: str, path, *args):
        try:
            return check(option, path, *args)
        except OSError as e:
            raise CLIError(f"{option} {str(path)!r} cannot be used: {e.strerror or e}") from None

    guarded.__doc__ = check.__doc__
    return guarded


@_guarded
def input_file(option: str, path: str | os.PathLike) -> Path:
    """A file the command reads: it must exist, be a regular file (not a folder, a FIFO
    or a device) and be readable."""
    try:
        p = regular_file(path, option)
    except SettingsError as e:
        raise CLIError(str(e)) from None
    if not os.access(p, os.R_OK):
        raise CLIError(f"{option} {str(p)!r} cannot be read (permission denied)")
    return p


def input_text(option: str, path: str | os.PathLike) -> str:
    """The text of a file the command reads (UTF-8), read before any work starts."""
    p = input_file(option, path)
    try:
        with open(p, "rb") as f:
            data = f.read(MAX_TEXT + 1)
        if len(data) > MAX_TEXT:
            raise CLIError(f"{option} {str(p)!r} is larger than {MAX_TEXT // 2**20} MiB")
        return data.decode("utf-8")
    except UnicodeDecodeError:
        raise CLIError(f"{option} {str(p)!r} is not a text file (UTF-8 expected)") from None
    except OSError as e:
        raise CLIError(f"{option} {str(p)!r} cannot be read: {e.strerror or e}") from None


def _writable_ancestor(option: str, p: Path) -> None:
    """The nearest folder above ``p`` that exists must be one that folders can be made in
    (tried: a folder made and removed at once, so /proc or a full disk is refused here,
    not after the work); on the way, no symbolic link that leads nowhere."""
    for path in (p, *p.parents):
        if path.is_symlink() and not path.exists():
            raise CLIError(f"{option} {str(p)!r}: {path} is a symbolic link that leads "
                           "nowhere (dangling, or a loop)")  # fmt: skip
        if path is p:
            continue
        if path.exists():
            if not path.is_dir():
                raise CLIError(f"{option} {str(p)!r}: {path} is a file, not a folder")
            if not os.access(path, os.W_OK | os.X_OK):
                raise CLIError(f"{option} {str(p)!r}: cannot write in {path} (read-only)")
            try:
                os.rmdir(tempfile.mkdtemp(prefix=".bodyexp-", dir=path))
            except OSError as e:
                raise CLIError(f"{option} {str(p)!r}: nothing can be made in {path}: "
                               f"{e.strerror or e}") from None  # fmt: skip
            return


def _through_links(option: str, p: Path) -> None:
    """Refuse an output path that is itself a symbolic link (writing would follow it to
    somewhere else than the path named); say on stderr which folders on its way are links,
    and where the output goes then (the user named those folders: followed, and said)."""
    import sys

    check_path_text(p, option)
    if p.is_symlink():
        raise CLIError(f"{option} {str(p)!r} is a symbolic link (to {os.readlink(p)!r}): "
                       "refusing to write through it; give the folder it leads to, or "
                       "another path")  # fmt: skip
    links = [q for q in reversed(p.parents) if q != Path(q.anchor) and q.is_symlink()]
    for q in links:
        if not q.exists():
            raise CLIError(f"{option} {str(p)!r}: {q} is a symbolic link that leads "
                           "nowhere (dangling, or a loop)")  # fmt: skip
    if links:
        shown = ", ".join(f"{q} -> {os.readlink(q)}" for q in links)
        print(f"bodyexp: note: {option} {str(p)!r} goes through the link{'s' * (len(links) > 1)} "
              f"{shown}: writing into {p.resolve()}", file=sys.stderr)  # fmt: skip


@_guarded
def output_dir(option: str, path: str | os.PathLike) -> Path:
    """A folder the command writes into (made when needed, with its parents): it must
    be a folder, or not exist yet under a folder that can be written; not a symbolic link
    (:func:`_through_links`)."""
    p = Path(path)
    _through_links(option, p)
    if p.exists():
        if not p.is_dir():
            raise CLIError(f"{option} {str(p)!r} exists and is not a folder")
        if not os.access(p, os.W_OK | os.X_OK):
            raise CLIError(f"{option} {str(p)!r} cannot be written (read-only folder)")
        return p
    _writable_ancestor(option, p)
    return p


@_guarded
def output_file(option: str, path: str | os.PathLike, suffixes: tuple[str, ...]) -> Path:
    """A file the command writes: with one of ``suffixes``, not a folder, replaceable, not
    a symbolic link (:func:`_through_links`)."""
    p = Path(path)
    _through_links(option, p)
    if p.suffix not in suffixes:
        raise CLIError(f"{option} {str(p)!r}: the file must end in {' or '.join(suffixes)}")
    if p.is_dir():
        raise CLIError(f"{option} {str(p)!r} is a folder, not a file")
    if p.exists() and not os.access(p, os.W_OK):
        raise CLIError(f"{option} {str(p)!r} cannot be written (read-only file)")
    _writable_ancestor(option, p)
    return p


def _case_help() -> str:
    """The cases, from the scheme registry and the baselines' declarations."""
    from ...model.registered import DECLARED
    from ...model.schemes import SCHEMES

    parts = [f"{s.name}: {s.title}" for s in SCHEMES]
    parts += [f"{d.baseline}: {d.title}" + (f" (extra bodyexp[{d.extra}])" if d.extra else "")
              for d in DECLARED.values() if d.baseline]  # fmt: skip
    return "; ".join(parts).replace("%", "%%")


def open_store(path: str, readonly: bool = False):
    """The results database at ``path``: for reading only (it must exist; nothing is
    written), or for a sweep (created if missing)."""
    from ...experiments.storage.store import Store, StoreError

    try:
        return Store(path, readonly=readonly)
    except StoreError as e:
        raise CLIError(str(e)) from None


def settings_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("model settings (see `bodyexp settings` for every key)")
    g.add_argument("--config", metavar="FILE.toml", help="settings file with [world], [robot], ...")
    g.add_argument("--world", choices=WORLDS, help="the paper's map (world.name)")
    g.add_argument("--scenario", metavar="NAME|FILE.toml",
                   help="a shipped scenario (`bodyexp scenario list`) or a scenario file "
                        "(world.name)")  # fmt: skip
    g.add_argument(
        "--robots",
        type=int,
        metavar="N",
        help="robots, for a scenario that makes any number (world.robots)",
    )
    g.add_argument("--width", type=float, metavar="MM", help="road width x in mm (world.width)")
    g.add_argument(
        "--case",
        choices=CASES,
        help=_case_help(),
    )
    g.add_argument("--rule", choices=ADJUSTMENT_RULES, help="action adjustment (adjustment.rule)")
    g.add_argument("--trials", type=int, metavar="N", help="trial budget (run.trials)")
    g.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="any setting, repeatable, e.g. --set learning.alpha=0.05",
    )


def settings_from_args(args: argparse.Namespace) -> Settings:
    """Settings: defaults, then --config, then the shortcuts, then every --set."""
    base = load_toml(input_file("--config", args.config)) if args.config else Settings()
    changes: dict[str, object] = {}
    if args.world is not None and args.scenario is not None:
        raise CLIError("give --world or --scenario, not both (both set world.name)")
    flags: dict[str, str] = {}
    for key, flag, value in (
        ("world.name", "--world" if args.world else "--scenario", args.world or args.scenario),
        ("world.robots", "--robots", args.robots),
        ("world.width", "--width", args.width),
        ("case.name", "--case", args.case),
        ("adjustment.rule", "--rule", args.rule),
        ("run.trials", "--trials", args.trials),
    ):
        if value is not None:
            changes[key] = value
            flags[key] = f"{flag} {value:g}" if isinstance(value, float) else f"{flag} {value}"
    for text in args.set:
        key, value = parse_assignment(text)
        if key in flags:
            raise CLIError(f"--set {text} and {flags[key]} both set {key}: "
                           "give one of them")  # fmt: skip
        changes[key] = value
    try:
        return from_dict(changes, base)
    except SettingsError as e:
        raise CLIError(str(e)) from None


def echo(text: object, file=None) -> None:
    """Print ``text`` for a terminal: each of its lines with every control character shown
    as its escape (a name from a file or a database cannot move the cursor, clear the
    screen or fake a line)."""
    print("\n".join(one_line(line) for line in str(text).split("\n")), file=file)


def progress_bar(total: int, desc: str, enabled: bool, unit: str = "trial"):
    from tqdm.auto import tqdm

    return tqdm(total=total, desc=one_line(desc), unit=unit, disable=None if enabled else True,
                dynamic_ncols=True, leave=False)  # fmt: skip

"""Files, safely: names made from data, outputs written whole, inputs that are files.

Every file bodyexp writes goes through :func:`write_whole`: into a temporary file created
exclusively in the target folder (never a predictable name that an existing link could
redirect), then renamed into place, so that a folder never holds a partial file under a
final name. An existing symbolic link at an output path is refused. Every name taken from
data (a sweep's, a study's, a scenario's name read from a file or a database) becomes a
file name only through :func:`safe_name`.
"""

from __future__ import annotations

import os
import re
import stat
import tempfile
from collections.abc import Callable
from pathlib import Path

from .errors import SettingsError

#: The longest file name :func:`safe_name` makes.
NAME_LIMIT = 80


class UnsafePath(SettingsError):
    """An output path that bodyexp will not write: a symbolic link."""


def safe_name(text: object, limit: int = NAME_LIMIT) -> str:
    """``text`` as one file name: letters, digits, ``.``, ``_`` and ``-`` kept, any other
    character (separators, control characters, spaces) as ``_``, no ``..``, no leading dot
    (no hidden file), at most ``limit`` characters; ``_`` when nothing is left."""
    name = re.sub(r"\.{2,}", ".", re.sub(r"[^A-Za-z0-9._-]", "_", str(text)))
    name = name.strip("._")[:limit].rstrip(".")
    return name or "_"


#: The longest file name (a part of a path) and path a system takes, in bytes.
NAME_MAX = 255
PATH_MAX = 4096


def clipped(text: object, limit: int = 300) -> str:
    """``text`` on one line (:func:`one_line`), at most ``limit`` characters: a longer one
    is cut and says its length (a name of thousands of characters is not echoed)."""
    out = one_line(text)
    return out if len(out) <= limit else f"{out[: limit - 20]}... ({len(str(text))} characters)"


def check_path_text(path: str | os.PathLike, what: str) -> None:
    """Refuse a path no system opens: a part longer than :data:`NAME_MAX` bytes, a whole
    longer than :data:`PATH_MAX`, or a NUL character; before anything asks the system."""
    text = os.fspath(path)
    if "\x00" in text:
        raise SettingsError(f"{what} {clipped(repr(text))} is not allowed: a path has no NUL "
                            "character")  # fmt: skip
    data = text.encode("utf-8", "surrogateescape")
    longest = max((len(p) for p in data.split(b"/")), default=0)
    if len(data) > PATH_MAX or longest > NAME_MAX:
        raise SettingsError(f"{what} {clipped(repr(text))} is not allowed: a path of at most "
                            f"{PATH_MAX} bytes, each name in it of at most {NAME_MAX}")  # fmt: skip


def one_line(text: object) -> str:
    """``text`` for a terminal, on one line: every control character (newline, escape,
    the ANSI sequences they start) shown as its escape, ``\\n``, ``\\x1b``, not acted on."""
    text = str(text)
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def check_output(out: Path) -> Path:
    """Refuse an output path that is a symbolic link (writing would follow it)."""
    if out.is_symlink():
        raise UnsafePath(f"{out} is a symbolic link; refusing to write through it (remove it "
                         "or give another path)")  # fmt: skip
    return out


def subfolder(parent: str | os.PathLike, name: str) -> Path:
    """The folder ``parent/name`` that bodyexp writes its own files into, made when
    missing; refused when it is a symbolic link (or anything but a folder), so that
    nothing is written outside the folder the user named."""
    path = Path(parent) / safe_name(name)
    check_output(path)
    if path.exists() and not path.is_dir():
        raise UnsafePath(f"{path} is not a folder; refusing to write into it")
    path.mkdir(parents=True, exist_ok=True)
    return path


def _umask() -> int:
    """The process's file mode creation mask (read without changing it where Linux
    shows it; else set and restored at once)."""
    try:
        with open("/proc/self/status", encoding="ascii") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_whole(out: str | os.PathLike, write: Callable[[Path], object]) -> Path:
    """``write(tmp)`` into a fresh temporary file beside ``out`` (created exclusively, a
    name no one can predict), then renamed to ``out``; the temporary file is removed if
    ``write`` fails. Refuses an ``out`` that is a symbolic link. The file gets the mode
    of any new file (0666 less the umask), not the temporary file's 0600."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    check_output(out)
    fd, name = tempfile.mkstemp(prefix=f".{safe_name(out.stem, 40)}.", suffix=out.suffix,
                                dir=out.parent)  # fmt: skip
    os.close(fd)
    tmp = Path(name)
    try:
        write(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        check_output(out)
        os.replace(tmp, out)
    finally:
        if tmp.exists():
            tmp.unlink()
    return out


def write_text(out: str | os.PathLike, text: str) -> Path:
    """A text file (UTF-8), written whole."""
    return write_whole(out, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def regular_file(path: str | os.PathLike, what: str) -> Path:
    """``path`` when it is a regular file (following links); a FIFO, a device, a socket or
    a folder is refused naming it, before anything reads it (a FIFO would block, a device
    never end)."""
    check_path_text(path, what)
    p = Path(path)
    try:
        mode = os.stat(p).st_mode
    except FileNotFoundError:
        raise SettingsError(f"{what} {str(p)!r} does not exist") from None
    except OSError as e:
        raise SettingsError(f"{what} {str(p)!r} cannot be used: {e.strerror or e}") from None
    if stat.S_ISDIR(mode):
        raise SettingsError(f"{what} {str(p)!r} is a folder, not a file")
    if not stat.S_ISREG(mode):
        kind = ("a FIFO (named pipe)" if stat.S_ISFIFO(mode) else
                "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else
                "a socket" if stat.S_ISSOCK(mode) else "not a regular file")  # fmt: skip
        raise SettingsError(f"{what} {str(p)!r} is {kind}, not a regular file")
    return p


#: The first characters that make a spreadsheet read a text cell as a formula.
FORMULA_START = ("=", "+", "-", "@", "\t", "\r", "\n")


def csv_cell(value: object) -> object:
    """A cell as a CSV file holds it: a text that a spreadsheet would read as a formula
    (``=...``, ``+...``, ``-...``, ``@...``) gets a leading ``'``; numbers stay numbers,
    a number written as text (``-4.62``) too."""
    if isinstance(value, str) and value.startswith(FORMULA_START) and not _number(value):
        return "'" + value
    return value


def _number(text: str) -> bool:
    """Whether ``text`` is a number as a CSV reader parses one (``-4.62``, ``-1e-05``)."""
    try:
        float(text)
    except ValueError:
        return False
    return text.strip() == text and text.lower() not in ("-inf", "+inf", "-nan", "+nan")


def write_csv(out: str | os.PathLike, header: list[str], rows) -> Path:
    """A CSV file of ``header`` and ``rows`` (iterables of cells), written whole, every
    text cell safe for a spreadsheet (:func:`csv_cell`)."""
    import csv

    def write(tmp: Path) -> None:
        with open(tmp, "w", newline="", encoding="utf-8") as f:
            w = csv.writer(f)
            w.writerow([csv_cell(c) for c in header])
            for row in rows:
                w.writerow([csv_cell(c) for c in row])

    return write_whole(out, write)


def json_text(value: object, **kw) -> str:
    """``value`` as strict JSON, which every reader parses: a number that is not finite
    (NaN, infinity) becomes ``null``, never the ``NaN`` or ``Infinity`` no standard
    allows."""
    import json
    import math

    def clean(v):
        if isinstance(v, float) and not math.isfinite(v):
            return None
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, list | tuple):
            return [clean(x) for x in v]
        return v

    return json.dumps(clean(value), allow_nan=False, **kw)

"""Reading a TOML file (settings, sweeps, studies, scenarios) with one clear error for
every way it can fail."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from .errors import SettingsError
from .files import regular_file

#: The largest TOML file read (settings, sweeps, studies and scenarios are small).
MAX_BYTES = 4 * 2**20


def loads(text: str, where: str) -> dict[str, Any]:
    """The contents of a TOML text; one that is not TOML, or holds an integer of more
    digits than Python converts (4300), or nests too deeply, is a SettingsError naming
    ``where``."""
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SettingsError(f"{where} is not valid TOML: {e}") from None
    except ValueError as e:  # an integer of thousands of digits
        if "digits" in str(e):
            raise SettingsError(f"{where} holds an integer of more than 4300 digits: not "
                                "allowed") from None  # fmt: skip
        raise SettingsError(f"{where} is not valid TOML: {str(e)[:120]}") from None
    except RecursionError:
        raise SettingsError(f"{where} is nested too deeply") from None


def read_toml(path: str | Path, what: str = "settings file") -> dict[str, Any]:
    """The contents of a TOML file; a file that is missing, a folder, a FIFO or a device,
    larger than :data:`MAX_BYTES`, unreadable, not text or not TOML is a SettingsError
    naming it."""
    p = regular_file(path, what)
    try:
        with open(p, "rb") as f:
            data = f.read(MAX_BYTES + 1)
        if len(data) > MAX_BYTES:
            raise SettingsError(f"{what} {str(p)!r} is larger than {MAX_BYTES // 2**20} MiB")
        return loads(data.decode("utf-8"), f"{what} {str(p)!r}")
    except FileNotFoundError:
        raise SettingsError(f"{what} {str(p)!r} does not exist") from None
    except IsADirectoryError:
        raise SettingsError(f"{what} {str(p)!r} is a folder, not a file") from None
    except PermissionError:
        raise SettingsError(f"{what} {str(p)!r} cannot be read (permission denied)") from None
    except UnicodeDecodeError:
        raise SettingsError(f"{what} {str(p)!r} is not a text file (TOML expected)") from None
    except tomllib.TOMLDecodeError as e:
        raise SettingsError(f"{what} {str(p)!r} is not valid TOML: {e}") from None
    except RecursionError:
        raise SettingsError(f"{what} {str(p)!r} is nested too deeply") from None
    except OSError as e:
        raise SettingsError(f"{what} {str(p)!r} cannot be read: {e.strerror}") from None

"""File helpers shared by programs, scenarios, sweeps and run directories."""

from __future__ import annotations

import os
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

from washsim3d.errors import InputError


def read_toml(path: str | Path, *, what: str) -> dict[str, Any]:
    """Parse a TOML file; a missing or malformed file is an :class:`InputError` on ``what``."""
    path = Path(path)
    try:
        text = path.read_text()
        if text.startswith("\ufeff"):  # tomllib's "Invalid statement (at line 1, column 1)"
            raise InputError(
                what, str(path), "a TOML file without a byte-order mark (BOM): save it as UTF-8 without BOM"
            )
        return tomllib.loads(text)
    except FileNotFoundError:
        raise InputError(what, str(path), "an existing TOML file") from None
    except IsADirectoryError:
        raise InputError(what, str(path), "an existing TOML file (this path is a directory)") from None
    except PermissionError as err:
        raise InputError(what, str(path), f"a TOML file this user can read ({err.strerror})") from None
    except UnicodeDecodeError as err:
        raise InputError(
            what, str(path), f"a UTF-8 text file (TOML; byte {err.start} is not UTF-8)"
        ) from None
    except tomllib.TOMLDecodeError as err:
        raise InputError(what, str(path), f"valid TOML ({err})") from None


def atomic_write(path: Path, write: Callable[[Path], None]) -> None:
    """``write`` to a temporary name beside ``path``, then rename: readers never see half a file."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp{path.suffix}")  # per process: no clash
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text(path: Path, text: str) -> None:
    atomic_write(path, lambda tmp: tmp.write_text(text))

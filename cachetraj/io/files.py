"""Reading input files with errors that name the file."""

from __future__ import annotations

from pathlib import Path

from cachetraj.errors import InputError


def read_text(path: str | Path) -> str:
    """The text of a UTF-8 file; :class:`InputError` naming the file if it cannot be read."""
    path = Path(path)
    try:
        return path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError("file not found", source=str(path)) from None
    except IsADirectoryError:
        raise InputError("is a directory, not a file", source=str(path)) from None
    except PermissionError:
        raise InputError("permission denied", source=str(path)) from None
    except UnicodeDecodeError as error:
        raise InputError(f"not a UTF-8 text file (byte {error.start})", source=str(path)) from None
    except OSError as error:
        raise InputError(f"cannot read: {error.strerror or error}", source=str(path)) from None


def parse_number(token: str, *, source: str, what: str) -> float:
    """``float(token)`` or an :class:`InputError` saying which value is not a number."""
    try:
        value = float(token)
    except ValueError:
        raise InputError(f"{what}: {token!r} is not a number", source=source) from None
    if value != value or value in (float("inf"), float("-inf")):
        raise InputError(f"{what}: {token!r} is not a finite number", source=source)
    return value

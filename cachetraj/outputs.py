"""Files the toolkit writes: never over an existing one without ``force``, JSON without NaN."""

from __future__ import annotations

import contextlib
import math
import numbers
import os
import sys
from pathlib import Path
from typing import IO, Any

from cachetraj.errors import InputError


def open_output(path: Path, force: bool, *, newline: str | None = None) -> IO[str]:
    """``path`` opened for writing text; an existing file only with ``force``."""
    try:
        return path.open("w" if force else "x", encoding="utf-8", newline=newline)
    except FileExistsError:
        raise InputError("exists; pass --force to overwrite it", source=str(path)) from None


def check_output(
    path: Path, force: bool, *, field: str | None = None, written_for: str = ""
) -> None:
    """Refuse, before a solve, an output ``path`` that is a folder, exists (without
    ``force``) or lies in a missing folder; ``written_for`` says, in the message, what the
    file is written for when it is not the path given (e.g. one UAV's file of a fleet)."""
    why = f" ({written_for})" if written_for else ""
    if path.is_dir():
        raise InputError(f"is a directory{why}", source=str(path), field=field)
    if path.exists() and not force:
        raise InputError(
            f"exists{why}; pass --force to overwrite it", source=str(path), field=field
        )
    if not path.parent.is_dir():
        raise InputError(
            f"folder {str(path.parent)!r} does not exist{why}", source=str(path), field=field
        )


def check_distinct(outputs: list[tuple[Path, str]]) -> None:
    """Refuse two outputs of one command to the same file (the second would overwrite the
    first); ``outputs`` are ``(path, option)`` pairs, e.g. ``(Path("m.kml"), "--export")``."""
    seen: dict[Path, str] = {}
    for path, option in outputs:
        key = path.resolve()
        if key in seen:
            both = f"twice by {option}" if seen[key] == option else f"by {seen[key]} and {option}"
            raise InputError(
                f"would be written {both}; give each output its own file",
                source=str(path),
                field=option,
            )
        seen[key] = option


def json_safe(value: Any) -> Any:
    """``value`` with numpy scalars as Python numbers and non-finite floats as ``None``
    (JSON has neither), through dicts, lists and tuples."""
    if isinstance(value, dict):
        return {key: json_safe(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(item) for item in value]
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        return value
    if isinstance(value, numbers.Integral):  # numpy's integers register as Integral
        return int(value)
    value = float(value)  # and numpy's floats as Real, without importing numpy here
    return value if math.isfinite(value) else None


@contextlib.contextmanager
def solver_output_to_stderr():
    """Send what is printed within the block to stderr: Python's ``print`` and, by file
    descriptor, C libraries' output (SCIP, HiGHS), so stdout holds only the report."""
    sys.stdout.flush()
    try:
        saved = os.dup(1)
        os.dup2(2, 1)
    except OSError:
        saved = None
    try:
        with contextlib.redirect_stdout(sys.stderr):
            yield
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        if saved is not None:
            os.dup2(saved, 1)
            os.close(saved)

"""Errors raised on bad user input and on invalid tours."""

from __future__ import annotations

import difflib
from collections.abc import Mapping, Sequence
from typing import Any


class InputError(ValueError):
    """Bad user input: names where it came from (file, field) and what is wrong.

    The CLI prints ``str(error)`` as one line and exits with status 2.
    """

    def __init__(self, problem: str, *, source: str | None = None, field: str | None = None):
        self.problem = problem
        self.source = source
        self.field = field
        where = ": ".join(part for part in (source, field) if part)
        super().__init__(f"{where}: {problem}" if where else problem)


class TooLarge(InputError):
    """An instance too large for a method's data (the dense matrix, the exact model); the
    message names the size, the limit and the methods that can do it."""


class TourError(ValueError):
    """A tour that is not a feasible tour of its instance."""


def hint(value: str, choices: Sequence[str]) -> str:
    """``did you mean '<closest>'? `` for a misspelt ``value``, or nothing."""
    close = difflib.get_close_matches(value, choices, n=1)
    return f"did you mean {close[0]!r}? " if close else ""


def check_keys(
    table: Mapping[str, Any],
    allowed: Sequence[str],
    *,
    source: str | None = None,
    prefix: str = "",
) -> None:
    """Refuse a table with a key outside ``allowed`` (a misspelt key is an error, not ignored).

    Raises
    ------
    InputError
        Naming the first unknown key as ``prefix + key``, with the closest allowed key.
    """
    for key in table:
        if key not in allowed:
            raise InputError(
                f"unknown key; {hint(str(key), allowed)}expected one of {', '.join(allowed)}",
                source=source,
                field=f"{prefix}{key}",
            )


def check_positive_integer(value: Any, *, field: str) -> None:
    """Refuse anything but a Python ``int`` of at least 1 (``True`` included).

    Raises
    ------
    InputError
        ``must be a positive integer, got <value>``, naming ``field``.
    """
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise InputError(f"must be a positive integer, got {value!r}", field=field)


def check_choice(
    value: Any,
    choices: Sequence[str],
    *,
    what: str,
    field: str | None = None,
    source: str | None = None,
) -> None:
    """Refuse a ``value`` that is not one of ``choices`` (a method, an engine, ...).

    Raises
    ------
    InputError
        ``unknown <what> <value>; choose one of ...``, naming ``field``.
    """
    if value not in choices:
        raise InputError(
            f"unknown {what} {value!r}; {hint(str(value), choices)}"
            f"choose one of {', '.join(choices)}",
            source=source,
            field=field,
        )

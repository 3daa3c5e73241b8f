"""``cachetraj solve --option KEY=VALUE``: a method's (or the exact method's engine's) own
options from the command line, checked before any work starts.

``VALUE`` is read as a TOML value (``true``, ``false``, a number, a quoted string, an array);
anything else is taken as a plain string, so ``rewards=pairs`` needs no quotes. A key the
method (or, for a method that forwards its options, the engine) does not declare is refused
by the registry, with the choices; a value whose kind differs from the option's default (a
string for a switch, a switch for a number) is refused here, since Python would take it
silently (``"no"`` is true).
"""

from __future__ import annotations

import inspect
import tomllib
from collections.abc import Iterable, Mapping
from typing import Any

from cachetraj.errors import InputError

FIELD = "--option"
#: Options with flags of their own.
FLAGGED = ("time_limit", "seed", "engine", "workers", "max_iterations")


def parse_options(texts: Iterable[str]) -> dict[str, Any]:
    """``KEY=VALUE`` texts as a dict (:class:`InputError` on a malformed or repeated one)."""
    options: dict[str, Any] = {}
    for text in texts:
        key, equals, value = text.partition("=")
        key = key.strip()
        if not equals or not key.isidentifier():
            raise InputError(f"expected KEY=VALUE, got {text!r}", field=FIELD)
        if key in FLAGGED:
            raise InputError(f"{key} has a flag of its own: --{key.replace('_', '-')}", field=FIELD)
        if key in options:
            raise InputError(f"{key} given twice", field=FIELD)
        options[key] = _value(value.strip())
    return options


def _value(text: str) -> Any:
    try:
        return tomllib.loads(f"value = {text}")["value"]
    except tomllib.TOMLDecodeError:
        return text


def check_kinds(options: Mapping[str, Any], defaults: Mapping[str, Any]) -> None:
    """Refuse a value of another kind than its option's default (switch, number, string);
    an option without a default, or whose default is ``None``, takes any value."""
    for key, value in options.items():
        default = defaults.get(key, inspect.Parameter.empty)
        if isinstance(default, bool):
            if not isinstance(value, bool):
                raise InputError(f"{key} must be true or false, got {value!r}", field=FIELD)
        elif isinstance(default, int | float):
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise InputError(f"{key} must be a number, got {value!r}", field=FIELD)
        elif isinstance(default, str) and not isinstance(value, str):
            raise InputError(f"{key} must be a string, got {value!r}", field=FIELD)

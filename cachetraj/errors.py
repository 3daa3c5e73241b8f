"""Errors raised on bad user input and on invalid tours."""

from __future__ import annotations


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


class TourError(ValueError):
    """A tour that is not a feasible tour of its instance."""

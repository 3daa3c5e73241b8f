"""Progress of a long solve on the ``cachetraj`` logger: incumbent, bound, gap, elapsed.

A line every :data:`INTERVAL` seconds at INFO (the CLI shows INFO on stderr; a library
caller sees it after ``logging.basicConfig(level=logging.INFO)``), nothing before the first
interval has passed, so quick solves stay quiet. Never on stdout.
"""

from __future__ import annotations

import logging
import math
import threading
import time

log = logging.getLogger("cachetraj.progress")

#: Seconds between two progress lines.
INTERVAL = 5.0


class Progress:
    """Rate-limited progress lines of one solve.

    Parameters
    ----------
    what
        The solve's name at the start of each line (``"exact/scip"``).
    interval
        Seconds between lines (and before the first).
    """

    def __init__(self, what: str, *, interval: float = INTERVAL):
        self.what = what
        self.interval = interval
        self.began = self.last = time.perf_counter()
        self.lines = 0
        self.incumbent: float | None = None
        self.bound: float | None = None
        self._lock = threading.Lock()

    def update(self, incumbent: float | None, bound: float | None, *, force: bool = False) -> None:
        """Log a line if ``interval`` seconds have passed since the last (or ``force``)."""
        self.incumbent, self.bound = incumbent, bound
        now = time.perf_counter()
        if not force and now - self.last < self.interval:
            return
        if not log.isEnabledFor(logging.INFO):
            return
        with self._lock:
            self.last = now
            self.lines += 1
            log.info("%s", self.line(incumbent, bound, now - self.began))

    def line(self, incumbent: float | None, bound: float | None, elapsed: float) -> str:
        """``<what>: 12.0 s, incumbent 120.5, bound 133.9, gap 10.0 %``."""

        def number(value: float | None) -> str:
            return "-" if value is None or not math.isfinite(value) else f"{value:.6g}"

        gap = "-"
        if incumbent is not None and bound is not None and math.isfinite(bound + incumbent):
            gap = f"{100 * max(0.0, bound - incumbent) / max(abs(bound), 1e-9):.2f} %"
        return (
            f"{self.what}: {elapsed:.1f} s, incumbent {number(incumbent)}, "
            f"bound {number(bound)}, gap {gap}"
        )

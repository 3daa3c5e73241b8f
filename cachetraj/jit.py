"""What compiled code shares: the numba decorator, a clock and a seeded generator.

The local search and the max-flow separation run as machine code (numba, compiled once per
installation and cached beside the modules), so a move or an augmenting path costs
nanoseconds instead of a numpy or Python call's microseconds. Random numbers come from a
xorshift64* generator whose whole state is one ``uint64`` array that the caller seeds: the
same seed gives the same stream on every machine and in every process.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numba
import numpy as np

from cachetraj.interrupt import clock


def _drop_stale_machine_code(package: Path) -> None:
    # numba re-compiles a cached function when its own file changes, not when a function it
    # calls from another file does; so any change to this package's sources drops all of
    # its cached machine code (kept in the __pycache__ folders beside the sources)
    sources = sorted(package.rglob("*.py"))
    stamp = hashlib.sha256(b"".join(path.read_bytes() for path in sources)).hexdigest()
    marker = package / "__pycache__" / "numba-sources.sha256"
    try:
        if marker.exists() and marker.read_text() == stamp:
            return
        for stale in [*package.rglob("*.nbi"), *package.rglob("*.nbc")]:
            stale.unlink()
        marker.parent.mkdir(exist_ok=True)
        marker.write_text(stamp)
    except OSError:
        pass  # a read-only installation: its sources do not change either


_drop_stale_machine_code(Path(__file__).parent)

#: Compile without Python objects, keep the machine code on disk for the next process.
jit = numba.njit(cache=True)
#: The same, releasing the GIL while it runs: for the entry points that run in threads side
#: by side (only an entry point's flag counts; what it calls runs inside it).
jit_nogil = numba.njit(cache=True, nogil=True)
#: As ``jit``, and inlined into its callers by numba: for the small helpers of inner loops,
#: where a call costs more than the helper's work.
jit_inline = numba.njit(cache=True, inline="always")


@jit
def now() -> float:
    """:func:`cachetraj.interrupt.clock` from compiled code: ``time.perf_counter()``, or
    ``inf`` once a stop is requested (every deadline is then past)."""
    with numba.objmode(moment="float64"):
        moment = clock()
    return moment


def new_state(seed: int) -> np.ndarray:
    """Generator state for a seed (splitmix64 of it, so nearby seeds give unrelated streams)."""
    z = (int(seed) + 0x9E3779B97F4A7C15) % 2**64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) % 2**64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) % 2**64
    z ^= z >> 31
    return np.array([z or 1], dtype=np.uint64)


@jit
def uniform(state: np.ndarray) -> float:
    """Next uniform number in ``[0, 1)``."""
    x = state[0]
    x ^= x >> np.uint64(12)
    x ^= x << np.uint64(25)
    x ^= x >> np.uint64(27)
    state[0] = x
    return float((x * np.uint64(0x2545F4914F6CDD1D)) >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@jit
def integer(state: np.ndarray, low: int, high: int) -> int:
    """Uniform integer in ``[low, high)``."""
    return low + min(high - low - 1, int(uniform(state) * (high - low)))

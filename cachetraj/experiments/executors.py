"""Where runs execute: local processes or a Dask cluster, behind one interface.

An executor applies a module-level function to run specs (plain dicts) and yields the rows in
the order they finish. At most ``window`` runs are in flight at a time, so a sweep of
thousands of runs neither floods the scheduler nor loses more than the in-flight runs when it
is killed. Dask is imported only when a :class:`DaskExecutor` is made.
"""

from __future__ import annotations

import contextlib
import itertools
import os
import signal
import threading
import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, InvalidStateError, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from cachetraj import interrupt
from cachetraj.errors import InputError, check_positive_integer

Row = dict[str, Any]
Spec = dict[str, Any]


class WorkerLost(RuntimeError):
    """A worker process ended (was killed) during a run."""


class Executor(ABC):
    """Runs ``fn(spec) -> row`` for many specs; use as a context manager."""

    #: number of runs that can execute at once
    workers: int

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @abstractmethod
    def submit(self, fn: Callable[[Spec], Row], spec: Spec) -> Any:
        """Start one run; returns a future (``result()`` gives the row)."""

    @abstractmethod
    def map_unordered(self, fn: Callable[[Spec], Row], specs: Iterable[Spec]) -> Iterator[Row]:
        """Rows of ``fn`` over ``specs``, as they finish; an exception in a run is re-raised."""

    @abstractmethod
    def close(self) -> None:
        """Release the workers."""

    def terminate(self) -> None:
        """Stop every run now and release the workers (after an interrupt)."""
        self.close()

    @property
    def window(self) -> int:
        """Runs kept in flight: enough to keep every worker busy between completions."""
        return 2 * self.workers


class LocalExecutor(Executor):
    """Runs on local worker processes (``workers=1``: in this process, no pool).

    Parameters
    ----------
    workers
        Number of processes; ``None`` means ``os.cpu_count()``.
    """

    def __init__(self, workers: int | None = None):
        workers = (os.cpu_count() or 1) if workers is None else workers
        check_positive_integer(workers, field="workers")
        self.workers = workers
        self._pool = (
            ProcessPoolExecutor(max_workers=workers, initializer=_worker_started)
            if workers > 1
            else None
        )

    def submit(self, fn: Callable[[Spec], Row], spec: Spec) -> Any:
        if self._pool is None:
            return _Done(fn(spec))
        return self._pool.submit(fn, spec)

    def map_unordered(self, fn: Callable[[Spec], Row], specs: Iterable[Spec]) -> Iterator[Row]:
        if self._pool is None:
            for spec in specs:
                yield fn(spec)
            return
        pending: set = set()
        specs = iter(specs)
        try:
            while True:
                for spec in specs:
                    pending.add(self._pool.submit(fn, spec))
                    if len(pending) >= self.window:
                        break
                if not pending:
                    return
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    try:
                        row = future.result()
                    except BrokenProcessPool:
                        time.sleep(0.2)  # a SIGTERM to the process group: ours comes next
                        raise WorkerLost(
                            "a worker process ended without finishing its run (killed?)"
                        ) from None
                    yield row
        finally:
            for future in pending:
                future.cancel()

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def terminate(self) -> None:
        """Kill the worker processes (their runs are lost) and release the pool: waiting
        for a pool whose workers were interrupted can hang (seen with Ctrl-C)."""
        if self._pool is None:
            return
        pool, self._pool = self._pool, None
        processes = list((getattr(pool, "_processes", None) or {}).values())
        manager = getattr(pool, "_executor_manager_thread", None)
        # The pool's manager thread then marks the runs in flight broken, and on Python 3.11
        # raises InvalidStateError for those already cancelled (printed as a traceback).
        previous = threading.excepthook

        def quiet(args):
            if not issubclass(args.exc_type, InvalidStateError):
                previous(args)

        threading.excepthook = quiet
        try:
            for process in processes:
                with contextlib.suppress(Exception):
                    process.kill()
            for process in processes:
                with contextlib.suppress(Exception):
                    process.join(timeout=2.0)
            with contextlib.suppress(Exception):
                pool.shutdown(wait=False, cancel_futures=True)
            if manager is not None:
                manager.join(timeout=2.0)
        finally:
            threading.excepthook = previous


def _worker_started() -> None:
    # Ctrl-C reaches the whole process group: the parent alone handles it (it kills the
    # workers); a worker's solve is never cut short into a row (cachetraj.interrupt), and
    # SIGTERM ends a worker quietly (the parent's handler, inherited by fork, would raise)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    interrupt.leave_signals_alone()


class DaskExecutor(Executor):
    """Runs on a Dask distributed cluster.

    Parameters
    ----------
    address
        Scheduler address (``tcp://host:8786``), or a ``distributed.Client`` to use as it is.
    timeout
        Seconds to wait for the scheduler.
    """

    def __init__(self, address: Any, *, timeout: float = 30.0):
        try:
            import distributed
        except ImportError:
            raise InputError(
                "needs Dask: pip install 'cachetraj[dask]'", field="--scheduler"
            ) from None
        self._distributed = distributed
        self._own_client = not isinstance(address, distributed.Client)
        try:
            self.client = (
                distributed.Client(address, timeout=timeout) if self._own_client else address
            )
        except (OSError, TimeoutError, ValueError) as error:
            raise InputError(
                f"cannot reach the scheduler {address!r}: {error}", field="--scheduler"
            ) from None
        self.workers = max(1, sum(self.client.nthreads().values()))

    def submit(self, fn: Callable[[Spec], Row], spec: Spec) -> Any:
        # pure=False: a spec is one run to execute, not a value Dask may share between keys.
        return self.client.submit(fn, spec, pure=False)

    def map_unordered(self, fn: Callable[[Spec], Row], specs: Iterable[Spec]) -> Iterator[Row]:
        specs = iter(specs)
        first = [self.submit(fn, spec) for spec in itertools.islice(specs, self.window)]
        if not first:
            return
        running = self._distributed.as_completed(first)
        try:
            for future in running:
                row = future.result()
                future.release()
                for spec in specs:
                    running.add(self.submit(fn, spec))
                    break
                yield row
        finally:
            for future in list(running.futures):
                future.cancel()

    def close(self) -> None:
        if self._own_client:
            self.client.close()

    def terminate(self) -> None:
        with contextlib.suppress(Exception):
            self.close()


class _Done:
    """A finished future, for the in-process executor."""

    def __init__(self, value: Row):
        self._value = value

    def result(self) -> Row:
        return self._value


def make_executor(workers: int | None = None, scheduler: Any = None) -> Executor:
    """The executor the CLI options ask for: Dask when given a scheduler, else local."""
    if scheduler is not None:
        return DaskExecutor(scheduler)
    return LocalExecutor(workers)

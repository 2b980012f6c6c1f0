"""Executors for independent units of work (search blocks, Monte Carlo samples).

A unit of work is a pure function of its arguments, mapped with
``executor.map``; nothing relies on module globals or a pool initializer, so
any ``concurrent.futures.Executor`` (this module's process pool, or a Dask
client's ``get_executor()``) gives bit-identical results.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import sys
from concurrent.futures import Executor, Future, ProcessPoolExecutor

from ..errors import ConfigError


class InlineExecutor(Executor):
    """Runs each call at once in this process (one worker: no pool to start)."""

    def submit(self, fn, /, *args, **kwargs):
        future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:  # delivered through the future, as a pool would
            future.set_exception(exc)
        return future

    def map(self, fn, *iterables, timeout=None, chunksize=1):
        # lazily, in order, like Executor.map
        return (fn(*args) for args in zip(*iterables))


def check_workers(workers: int | None, name: str = "--workers") -> tuple[int, str]:
    """Validate a worker count: >= 1, capped at the cores (with a note saying so).

    Returns
    -------
    workers : int
    note : str
        Empty unless the count was capped.

    Raises
    ------
    ConfigError
        For a count below 1.
    """
    cores = os.cpu_count() or 1
    if workers is None:
        return cores, ""
    if workers < 1:
        raise ConfigError(f"{name}: expected a number of worker processes >= 1, got {workers}")
    if workers > cores:
        return cores, f"{name} {workers} capped at the {cores} cores of this machine"
    return workers, ""


def _quiet_worker() -> None:
    # Signals only, no state: Ctrl-C (and a container stop) reaches the whole
    # process group, and the parent is the one that handles it: it cancels the
    # queued work, lets the running blocks end, cleans up and prints one line.
    # A worker that died or printed its own traceback would break that.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)


class ProcessPool(ProcessPoolExecutor):
    """A process pool whose ``with`` block cancels the pending work when it ends in an exception.

    (``ProcessPoolExecutor`` would otherwise run every queued block to the end
    before an interrupted search could exit.)
    """

    def __exit__(self, exc_type, exc, tb):
        # Interrupted: cancel the queued blocks and let the running ones end (a
        # block takes well under a second). The workers ignore SIGINT and SIGTERM
        # (see _quiet_worker), so none dies half way through writing a result;
        # killing them instead can leave the executor's manager thread waiting
        # on a half-written message, and the interpreter hanging at exit.
        self.shutdown(wait=True, cancel_futures=exc_type is not None)
        return False


def default_executor(workers: int) -> Executor:
    """A process pool of ``workers`` (fork where available: no re-import per worker), or inline for 1."""
    if workers <= 1:
        return InlineExecutor()
    ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() and sys.platform != "darwin" else None
    return ProcessPool(max_workers=workers, mp_context=ctx, initializer=_quiet_worker)

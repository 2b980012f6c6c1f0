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
        if exc_type is None:
            self.shutdown(wait=True)
            return False
        # Interrupted: the queued blocks are cancelled and the running ones are
        # of no use, so the workers are stopped rather than waited for (a
        # graceful shutdown racing the interrupt was seen to hang at exit).
        terminate = getattr(self, "terminate_workers", None)  # public from Python 3.14
        if terminate is not None:
            terminate()
            return False
        # before 3.14: the worker handles, taken before shutdown drops them
        processes = list((getattr(self, "_processes", None) or {}).values())
        self.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            process.kill()  # they ignore SIGTERM (see _quiet_worker) and hold nothing to clean up
        for process in processes:
            process.join()
        return False


def default_executor(workers: int) -> Executor:
    """A process pool of ``workers`` (fork where available: no re-import per worker), or inline for 1."""
    if workers <= 1:
        return InlineExecutor()
    ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() and sys.platform != "darwin" else None
    return ProcessPool(max_workers=workers, mp_context=ctx, initializer=_quiet_worker)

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
import time
from concurrent.futures import Executor, Future, ProcessPoolExecutor

from ..errors import ArmDrakeError, ConfigError, SimulationError, one_line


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


class WorkerStopped(Exception):
    """A unit of work cut short in its worker because the run is stopping (never reaches a user)."""


#: A worker's state: whether it runs a unit of work, and whether the run is stopping.
_WORKER = {"busy": False, "stopping": False}


def _on_worker_sigterm(signum, frame):
    # SIGTERM cuts the running unit short (it ends as an exception the parent ignores) and every later one;
    # an idle worker just waits for the pool's end-of-work sentinel. A worker never dies half way through
    # sending a result, which could leave the pool's manager thread waiting on a half-written message.
    _WORKER["stopping"] = True
    if _WORKER["busy"]:
        raise WorkerStopped("stopped")


#: How often a worker without Linux's parent-death signal looks whether its parent is still there [s].
ORPHAN_POLL_S = 0.5


def _die_with_parent(parent: int) -> None:
    """End this worker when the process that made it dies, even by SIGKILL (which no cleanup of the parent
    survives): Linux's ``PR_SET_PDEATHSIG``, else a daemon thread that watches the parent's pid.

    Written by hand: neither ``concurrent.futures`` nor ``multiprocessing`` ends a pool's workers when their
    parent is killed; they wait for work that never comes (an idle worker also ignores SIGTERM, see
    :func:`_on_worker_sigterm`).
    """
    if sys.platform.startswith("linux"):
        import ctypes

        try:
            PR_SET_PDEATHSIG = 1
            if ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0:
                if os.getppid() != parent:  # the parent died before the signal was set
                    os._exit(1)
                return
        except (OSError, AttributeError):
            pass
    import threading
    import time

    def watch():
        while os.getppid() == parent:
            time.sleep(ORPHAN_POLL_S)
        os._exit(1)

    threading.Thread(target=watch, name="arm_drake-orphan-watch", daemon=True).start()


def _quiet_worker(parent: int) -> None:
    # Signals and the BLAS thread count only, no state that results depend on: Ctrl-C (and a container stop)
    # reaches the whole process group, and the parent is the one that handles it: it cancels the queued work,
    # stops the running units (SIGTERM, see _on_worker_sigterm), cleans up and prints one line. A parent killed
    # outright takes its workers with it.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _on_worker_sigterm)
    _die_with_parent(parent)
    _one_blas_thread()


def _one_blas_thread() -> None:
    """One BLAS thread in this worker (threadpoolctl), whatever its parent had: the pool already runs a worker
    on every core, and OpenBLAS's own threads (one per core in each worker, spinning while they wait for work)
    would compete with the other workers for the same cores. The matrices here are small (at most 18 x 18): one
    thread computes them in the same order, so a pool still gives the inline results exactly (tested)."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1, user_api="blas")


def _guarded(fn, *args, **kwargs):
    if _WORKER["stopping"]:
        raise WorkerStopped("stopped")
    _WORKER["busy"] = True
    try:
        return fn(*args, **kwargs)
    finally:
        _WORKER["busy"] = False


#: How long [s] a stopping pool's workers have to end after SIGTERM before they are killed.
STOP_GRACE_S = 0.5


class ProcessPool(ProcessPoolExecutor):
    """A process pool whose ``with`` block stops its work at once when it ends in an exception.

    (``ProcessPoolExecutor`` would otherwise run every queued unit to the end
    before an interrupted search could exit.)  When the block ends in an
    exception (Ctrl-C, SIGTERM, a worker killed by the out-of-memory killer)
    the queued units are cancelled and the running ones are cut short in their
    workers; the pool is gone in well under a second.
    """

    def __init__(self, *args, **kwargs):
        self._others = set(mp.active_children())
        super().__init__(*args, **kwargs)

    def submit(self, fn, /, *args, **kwargs):
        return super().submit(_guarded, fn, *args, **kwargs)

    def lost_worker(self) -> bool:
        """Whether a worker process has died (killed, or exited with an error) while the pool runs."""
        # the stdlib pool's own table of its processes: it notices a death only when it next reads a result,
        # and a worker killed half way through sending one leaves that read waiting for ever
        processes = getattr(self, "_processes", None) or {}
        return any(p.exitcode not in (None, 0) for p in list(processes.values()))

    def __exit__(self, exc_type, exc, tb):
        if exc_type is not None and self.lost_worker():
            # a worker killed mid-message leaves the pool's manager thread in a read that only the end of the
            # pipe ends: drop this process's copy of the writing end, so that once the workers are gone the
            # read ends (EOFError: the pool breaks) and the shutdown below can join that thread
            writer = getattr(getattr(self, "_result_queue", None), "_writer", None)
            if writer is not None:
                writer.close()
        if exc_type is not None:
            # stop the running units first (a stopping worker also refuses every unit still queued for it) ...
            children = set(mp.active_children()) - self._others
            for child in children:
                try:
                    os.kill(child.pid, signal.SIGTERM)
                except (ProcessLookupError, TypeError):
                    pass  # already gone
            # ... and end outright a worker that is still there after a grace period: one blocked on a queue's
            # lock that a killed worker held (it died half way through sending) never returns to its loop, and
            # ignores SIGTERM there (it is not running a unit); the stdlib pool would wait for it for ever
            deadline = time.monotonic() + STOP_GRACE_S
            for child in children:
                while child.is_alive() and time.monotonic() < deadline:
                    time.sleep(0.01)
                if child.is_alive():
                    try:
                        os.kill(child.pid, signal.SIGKILL)
                    except (ProcessLookupError, TypeError):
                        pass
        # ... then one shutdown that cancels the rest and joins the manager thread: a first shutdown(wait=False)
        # would forget that thread, which then races the interpreter's exit ("Bad file descriptor" at exit)
        self.shutdown(wait=True, cancel_futures=exc_type is not None)
        return False


def default_executor(workers: int) -> Executor:
    """A process pool of ``workers`` (fork where available: no re-import per worker), or inline for 1."""
    if workers <= 1:
        return InlineExecutor()
    ctx = mp.get_context("fork") if "fork" in mp.get_all_start_methods() and sys.platform != "darwin" else None
    return ProcessPool(max_workers=workers, mp_context=ctx, initializer=_quiet_worker, initargs=(os.getpid(),))


def start_workers(executor, modules=()) -> bool:
    """Import ``modules`` here, then start a local process pool's workers at once (forked from this thread, with
    those modules loaded, before any other thread of this process runs work: a fork while another thread holds
    a module's import lock would leave the worker waiting on that lock for ever).

    Returns whether ``executor`` is such a pool, so that :func:`ahead` may hand it work from other threads.
    """
    import importlib

    if not isinstance(executor, ProcessPool):
        return False
    for name in modules:
        importlib.import_module(name)
    executor.submit(int).result()  # the stdlib pool forks every worker at its first submit
    return True


class Ahead:
    """``fn(*args, **kwargs)`` started now, in a thread of this process, its result (or its exception) taken
    later with :meth:`result`: for work that hands its units to a process pool and waits for them, so that the
    pool's workers run it while this process goes on with work of its own.

    The thread is a daemon: a run that stops (Ctrl-C, SIGTERM and errors are raised in the main thread) does
    not wait for it; the pool's own stop ends its units, and the thread's waits end with them.
    """

    def __init__(self, fn, *args, **kwargs):
        import threading

        self._done = threading.Event()
        self._outcome: tuple = (None, None)

        def run():
            try:
                self._outcome = (fn(*args, **kwargs), None)
            except BaseException as exc:  # noqa: BLE001 - handed to the caller of result(), as a future does
                self._outcome = (None, exc)
            finally:
                self._done.set()

        threading.Thread(target=run, name=f"arm_drake-ahead-{getattr(fn, '__name__', 'work')}", daemon=True).start()

    def result(self):
        """The return value of the call, once it has ended; its exception is raised here."""
        self._done.wait()
        value, exc = self._outcome
        if exc is not None:
            raise exc
        return value


class Deferred:
    """``fn(*args, **kwargs)``, run when :meth:`result` is first asked for (:func:`ahead` without a pool)."""

    def __init__(self, fn, *args, **kwargs):
        self._call = (fn, args, kwargs)
        self._value = None
        self._ran = False

    def result(self):
        """The return value of the call (run now, the first time)."""
        if not self._ran:
            fn, args, kwargs = self._call
            self._value, self._ran = fn(*args, **kwargs), True
        return self._value


def ahead(started: bool, fn, *args, **kwargs):
    """``fn(*args, **kwargs)`` as an :class:`Ahead` when ``started`` (:func:`start_workers` said the executor
    is a local pool), else :class:`Deferred`: run inline when its result is asked for, in the caller's order,
    as before (an inline run has no idle worker to give it to, and a Dask client's is not shared with threads
    here)."""
    return Ahead(fn, *args, **kwargs) if started else Deferred(fn, *args, **kwargs)


def map_units(executor, fn, job, units, *, kept: str):
    """``fn(job, unit)`` for every unit, in order, on ``executor``; a worker or scheduler lost on the way is
    one line.

    Parameters
    ----------
    executor : Executor
        Inline, a process pool or a Dask client's executor.
    fn : callable
        A module-level function (picklable), a pure function of its arguments.
    kept : str
        What the error says of the finished work ("the finished blocks are kept in DIR ...").

    Raises
    ------
    SimulationError
        A worker process died or the Dask scheduler was lost: ``executor: <what>; <kept>``. A domain error
        of the work itself (an ``ArmDrakeError``) passes through as it is.
    """
    from concurrent.futures import BrokenExecutor, CancelledError

    died = "a worker process died (killed, e.g. by the out-of-memory killer)"
    results = (_polled(executor, fn, job, units) if isinstance(executor, ProcessPool)
               else executor.map(fn, [job] * len(units), units))
    while True:
        try:
            out = next(results)
        except StopIteration:
            return
        except ArmDrakeError:  # a domain error of the work itself (its own one line), not a lost worker
            raise
        except (BrokenExecutor, CancelledError, OSError, TimeoutError) as exc:
            what = (died if isinstance(exc, BrokenExecutor) else
                    f"the Dask scheduler or the connection to it was lost ({type(exc).__name__})")
            raise SimulationError(f"executor: {what}; {kept}") from None
        yield out


def _polled(pool, fn, job, units):
    """The units' results in order, asking ``pool`` twice a second whether it lost a worker: the stdlib pool's
    own notice of a death can hang (a worker killed half way through sending a result)."""
    from concurrent.futures import BrokenExecutor
    from concurrent.futures import TimeoutError as WaitTimeout

    futures = [pool.submit(fn, job, unit) for unit in units]  # all at once, as the pool's map does
    for future in futures:
        while True:
            try:
                yield future.result(timeout=0.5)
                break
            except WaitTimeout:
                if not future.done() and pool.lost_worker():
                    raise BrokenExecutor("a worker process died") from None


#: Seconds to reach a Dask scheduler before giving up: room for a loaded machine (5 s was too little for a
#: real scheduler on two busy cores), below distributed's own 30 s.
SCHEDULER_TIMEOUT_S = 20.0


class DaskExecutor:
    """A Dask ``distributed`` client's executor, as a context manager that closes the client.

    ``with DaskExecutor("tcp://host:8786") as executor: executor.map(fn, ...)``.
    The scheduler's workers need arm_drake installed (the same version): every
    unit of work is a module-level function of picklable arguments.
    """

    def __init__(self, address: str, timeout_s: float = SCHEDULER_TIMEOUT_S):
        self.address = address
        self.timeout_s = timeout_s
        self.client = None
        self._checked = False

    def check(self) -> None:
        """Raise a ConfigError at once for a malformed address, and within the timeout for one where no
        scheduler answers; call it before any work (``with`` calls it too, once)."""
        if not self._checked:
            self._silent_check()  # before importing distributed, which takes seconds on a loaded machine
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise ConfigError("--scheduler: needs Dask's distributed scheduler; expected "
                              "pip install 'arm_drake[distributed]'") from None
        if not self._checked:
            self._probe()
            self._checked = True

    def __enter__(self):
        import logging

        from distributed import Client

        self.check()
        # a scheduler lost mid-run is one line from the sweep; distributed would add its own tracebacks
        # (its loggers carry their own levels and propagate to its handlers: quiet the handlers)
        self._quieted = [(h, h.level) for h in logging.getLogger("distributed").handlers]
        for handler, _ in self._quieted:
            handler.setLevel(logging.CRITICAL + 1)
        try:
            self.client = Client(self.address, timeout=f"{self.timeout_s}s", set_as_default=False)
        except Exception as exc:  # noqa: BLE001 - whatever answered there, it is not a scheduler we can use
            for handler, level in self._quieted:  # __exit__ will not run: restore here
                handler.setLevel(level)
            raise self._error(exc) from None
        return self.client.get_executor()

    def _error(self, exc) -> ConfigError:
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        return ConfigError(f"--scheduler: cannot reach a Dask scheduler at {self.address!r} within "
                           f"{self.timeout_s:g} s ({reason}); expected a running scheduler's address, "
                           "e.g. tcp://host:8786")

    def _silent_check(self) -> None:
        """A ConfigError within the timeout when a plain ``tcp://`` address accepts and says nothing.

        A Dask scheduler speaks first on a connection: it sends its handshake the moment it accepts
        (``distributed.comm.core.Listener.on_connection`` writes before it reads), so a listener silent for
        the whole timeout is no scheduler. Only the standard library runs here; an address this parse does not
        take is left to distributed's own (``_probe``).
        """
        import socket
        from urllib.parse import urlsplit

        try:
            parts = urlsplit(self.address)
            host, port = parts.hostname, parts.port
        except ValueError:
            return
        if parts.scheme != "tcp" or not host or port is None:
            return
        try:
            with socket.create_connection((host, port), timeout=self.timeout_s) as sock:
                sock.settimeout(self.timeout_s)
                first = sock.recv(1)
        except TimeoutError:
            raise self._error(TimeoutError("connected, but nothing answered")) from None
        except OSError as exc:
            raise self._error(exc) from None
        if not first:
            raise self._error(ConnectionError("the connection was closed before any answer"))

    def _probe(self) -> None:
        """Connect once in a child process first: whatever fails there (no scheduler, something else
        answering, a bad address) fails here with its reason, and leaves no half-connected Client in this
        process (one lingers and blocks the interpreter's exit while it tries to close)."""
        import socket
        import subprocess

        from distributed.comm import parse_address
        from distributed.comm.addressing import parse_host_port

        try:
            scheme, loc = parse_address(self.address)
        except Exception as exc:  # noqa: BLE001 - one line whatever the cause
            raise ConfigError(f"--scheduler: {self.address!r} is not an address ({one_line(exc)}); expected "
                              "tcp://host:port") from None
        if scheme not in ("tcp", "tls") or not loc:
            raise ConfigError(f"--scheduler: {self.address!r} is not a network address a Dask scheduler listens "
                              "on; expected tcp://host:port (or tls://host:port)")
        try:  # a bad host or port, or a refused connection: say so at once
            socket.create_connection(parse_host_port(loc), timeout=self.timeout_s).close()
        except Exception as exc:  # noqa: BLE001 - one line whatever the cause
            raise self._error(exc) from None
        code = ("import sys\nfrom distributed import Client\n"
                "Client(sys.argv[1], timeout=sys.argv[2], set_as_default=False).close()\n")
        try:
            done = subprocess.run([sys.executable, "-c", code, self.address, f"{self.timeout_s}s"],
                                  capture_output=True, text=True, timeout=self.timeout_s + 1.5)
        except subprocess.TimeoutExpired:
            raise self._error(TimeoutError("no answer")) from None
        if done.returncode != 0:
            lines = [ln for ln in done.stderr.strip().splitlines() if ln.strip()]
            raise self._error(RuntimeError(lines[-1] if lines else f"exit status {done.returncode}"))

    def __exit__(self, exc_type, exc, tb):
        try:
            if self.client is not None:
                self.client.close(timeout=self.timeout_s)
        except Exception:  # noqa: BLE001 - a lost scheduler cannot be told goodbye; the run's error says why
            pass
        finally:
            for handler, level in self._quieted:
                handler.setLevel(level)
        return False

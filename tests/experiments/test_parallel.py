"""Search blocks through any executor: identical results, validated worker counts."""

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from arm_drake.config import Search
from arm_drake.errors import ConfigError
from arm_drake.experiments.parallel import InlineExecutor, check_workers
from arm_drake.search.batched import run_fast_search

SPEC = Search(alpha1=[4.0, 5.0, 0.1], alpha2=[7.0, 7.5, 0.1], alpha3=[7.0, 7.5, 0.1])


def _table(res):
    return np.array([res.landscape[k] for k in sorted(res.landscape)])


def test_identical_for_any_executor_and_worker_count(eq15_model, tmp_path):
    runs = {
        "inline": run_fast_search(eq15_model, SPEC, tmp_path / "a.csv", block=64, executor=InlineExecutor()),
        "pool 1": run_fast_search(eq15_model, SPEC, tmp_path / "b.csv", block=64, workers=1),
        "pool 2": run_fast_search(eq15_model, SPEC, tmp_path / "c.csv", block=64, workers=2),
        "threads": run_fast_search(eq15_model, SPEC, tmp_path / "d.csv", block=64,
                                   executor=ThreadPoolExecutor(3)),
    }
    ref = runs["inline"]
    texts = {name: (tmp_path / f"{c}.csv").read_bytes() for name, c in zip(runs, "abcd")}
    for name, res in runs.items():
        assert res.best.alpha == ref.best.alpha, name
        assert np.array_equal(_table(res), _table(ref)), name
        assert np.array_equal(res.K, ref.K), name
        assert texts[name] == texts["inline"], name


def test_workers_validated_and_capped():
    with pytest.raises(ConfigError, match=r"--workers: expected a number of worker processes >= 1, got 0"):
        check_workers(0)
    n, note = check_workers(10_000)
    assert n >= 1 and "capped at the" in note
    assert check_workers(1) == (1, "")


def _alive(pid: int) -> bool:
    import os

    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split(") ")[-1].split()[0] != "Z"  # a zombie is gone, only not yet reaped
    except FileNotFoundError:
        return False
    except OSError:
        return os.path.exists(f"/proc/{pid}")


@pytest.mark.parametrize("busy", [True, False], ids=["busy workers", "idle workers"])
def test_a_parent_killed_outright_takes_its_pool_workers_with_it(tmp_path, busy):
    # SIGKILL of the parent (no cleanup of its own runs): its pool's workers, busy or idle, end too, instead of
    # staying alive, reparented, waiting for work that never comes (they also ignore SIGTERM while idle)
    import os
    import signal
    import subprocess
    import sys
    import time

    pids = tmp_path / "pids"
    script = (
        "import os, sys, time\n"
        "from arm_drake.experiments.parallel import default_executor\n"
        "pool = default_executor(2)\n"
        f"futures = [pool.submit(time.sleep, {60 if busy else 0}) for _ in range(2)]\n"
        "time.sleep(1.0)\n"
        "open(sys.argv[1], 'w').write(' '.join(str(p) for p in pool._processes))\n"
        "time.sleep(120)\n")
    proc = subprocess.Popen([sys.executable, "-c", script, str(pids)])
    try:
        deadline = time.monotonic() + 60
        while not (pids.exists() and pids.read_text().strip()) and time.monotonic() < deadline:
            time.sleep(0.1)
        workers = [int(p) for p in pids.read_text().split()]
        assert len(workers) == 2 and all(_alive(p) for p in workers)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
        deadline = time.monotonic() + 20
        while any(_alive(p) for p in workers) and time.monotonic() < deadline:
            time.sleep(0.1)
        left = [p for p in workers if _alive(p)]
        for p in left:  # do not leave them to the next test
            os.kill(p, signal.SIGKILL)
        assert left == [], f"workers {left} outlived their parent"
    finally:
        if proc.poll() is None:
            proc.kill()


def test_a_silent_scheduler_is_refused_before_distributed_is_imported():
    # a listener that accepts and never speaks is refused by the standard library alone: distributed's
    # import (seconds on a loaded machine) is not part of the time to the refusal. A scheduler speaks first.
    import socket
    import subprocess
    import sys

    with socket.socket() as silent:
        silent.bind(("127.0.0.1", 0))
        silent.listen(8)
        port = silent.getsockname()[1]
        code = ("import sys\n"
                "from arm_drake.errors import ConfigError\n"
                "from arm_drake.experiments.parallel import DaskExecutor\n"
                "try:\n"
                "    DaskExecutor(sys.argv[1], timeout_s=1.0).check()\n"
                "except ConfigError as exc:\n"
                "    print(exc)\n"
                "print('distributed' in sys.modules)\n")
        done = subprocess.run([sys.executable, "-c", code, f"tcp://127.0.0.1:{port}"], capture_output=True,
                              text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines() == [
        f"--scheduler: cannot reach a Dask scheduler at 'tcp://127.0.0.1:{port}' within 1 s (connected, but nothing "
        "answered); expected a running scheduler's address, e.g. tcp://host:8786", "False"]


def test_a_worker_stuck_on_a_killed_workers_lock_does_not_hang_the_pools_end():
    # a worker killed half way through sending a result leaves the result queue's write lock taken: the other
    # worker then blocks on it, outside any unit, where it ignores SIGTERM, and the stdlib pool's end waited
    # for it for ever (seen once in CI). The lock is taken here by the test, as the killed worker would hold it.
    import os
    import signal
    import threading
    import time

    from arm_drake.experiments.parallel import default_executor

    pool = default_executor(2)
    ended = threading.Event()

    def run():
        try:
            with pool:
                pool.submit(abs, 1).result()  # the workers are up
                pool._result_queue._wlock.acquire()  # noqa: SLF001 - the state a killed sender leaves
                for _ in range(4):
                    pool.submit(time.sleep, 0.01)
                time.sleep(0.5)  # both workers finish a unit and block on the lock
                os.kill(next(iter(pool._processes.values())).pid, signal.SIGKILL)  # noqa: SLF001
                raise RuntimeError("the run stops")  # as map_units' one line does
        except RuntimeError:
            ended.set()

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    thread.join(timeout=20)
    survivors = [p for p in pool._processes.values() if p.is_alive()] if pool._processes else []  # noqa: SLF001
    for p in survivors:  # a hung pool would leave them: do not leave them to the rest of the suite
        os.kill(p.pid, signal.SIGKILL)
    assert ended.is_set(), "the pool's end hung on a worker blocked on the dead worker's lock"


def _square_on(executor, x):
    return list(executor.map(pow, [x, x + 1], [2, 2]))


def _this_thread():
    import threading

    t = threading.current_thread()
    return t.name, t.daemon, t is threading.main_thread()


def _fail(message):
    raise ConfigError(message)


def test_work_started_ahead_runs_on_the_pool_beside_this_thread_and_hands_back_its_result_or_error():
    import sys

    from arm_drake.experiments.parallel import Ahead, Deferred, ahead, default_executor, start_workers

    assert start_workers(InlineExecutor(), ["json"]) is False  # inline: nothing to start, nothing ahead
    assert isinstance(ahead(False, _square_on, InlineExecutor(), 3), Deferred)
    with default_executor(2) as pool:
        sys.modules.pop("colorsys", None)
        assert start_workers(pool, ["colorsys"]) is True
        assert "colorsys" in sys.modules  # imported here first, so the forked workers have it
        assert len(pool._processes) == 2 and all(p.is_alive() for p in pool._processes.values())
        work = ahead(True, _square_on, pool, 3)
        assert isinstance(work, Ahead) and work.result() == [9, 16] and work.result() == [9, 16]
        # in a daemon thread of its own, not this one: a stop (raised in the main thread) does not wait for it
        assert ahead(True, _this_thread).result() == ("arm_drake-ahead-_this_thread", True, False)
        failing = ahead(True, _fail, "alpha: expected 3 numbers")
        with pytest.raises(ConfigError, match=r"^alpha: expected 3 numbers$"):
            failing.result()


def test_deferred_work_runs_once_when_its_result_is_first_asked_for():
    from arm_drake.experiments.parallel import Deferred

    calls = []
    work = Deferred(lambda x: calls.append(x) or x * 2, 21)
    assert calls == []
    assert work.result() == 42 and work.result() == 42 and calls == [21]


@pytest.mark.slow
def test_experiments_started_ahead_side_by_side_on_one_pool_give_their_inline_results(eq15_model):
    # three experiments in threads of their own handing units to one pool, while this thread runs a search:
    # each gives its inline result, bit for bit (reproduce runs its sections 7, 9 and 10 this way)
    import json

    import arm_drake as ad
    from arm_drake.experiments.parallel import ahead, default_executor, start_workers
    from arm_drake.experiments.suite import run_experiment

    s = ad.load_scenario(text="digital: {sample_rates_hz: [50], velocity_sources: [difference], "
                              "designs: [pole_placement], coarse_rate_hz: 50.0}\n"
                              "workspace: {cells: [2, 2], designs: [pole_placement, computed_torque]}")
    calls = [("margins", {"only": ("pole_placement", "pole_placement+kalman")}), ("digital", {}), ("workspace", {})]

    def payload(name, executor, **kwargs):
        return json.loads(ad.to_json(run_experiment(name, s, executor=executor, **kwargs).payload))

    inline = [payload(name, InlineExecutor(), **kw) for name, kw in calls]
    with default_executor(2) as pool:
        assert start_workers(pool)
        started = [ahead(True, payload, name, pool, **kw) for name, kw in calls]
        searched = run_fast_search(eq15_model, SPEC, block=64, executor=InlineExecutor())  # meanwhile, here
        pooled = [work.result() for work in started]
    assert pooled == inline
    assert searched.best.alpha == run_fast_search(eq15_model, SPEC, block=64, executor=InlineExecutor()).best.alpha


def _blas_threads(_=None):
    import numpy  # noqa: F401 - OpenBLAS is loaded with numpy
    from threadpoolctl import threadpool_info

    return sorted({p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"})


def test_a_pools_workers_run_one_blas_thread_whatever_the_parent_has():
    # the pool runs a worker on every core: OpenBLAS's own threads in each would compete with the other workers
    from threadpoolctl import threadpool_limits

    from arm_drake.experiments.parallel import default_executor

    with threadpool_limits(limits=2, user_api="blas"):  # a parent with two threads, as an API user's may have
        assert _blas_threads() == [2]
        with default_executor(2) as pool:
            assert list(pool.map(_blas_threads, range(4))) == [[1]] * 4
        assert _blas_threads() == [2]  # the parent keeps its own

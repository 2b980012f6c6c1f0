"""Samples per second of ``arm-drake robustness`` against the straightforward sweep, in the same run.

Straightforward (the baseline): for every sample, a plant and closed loop
rebuilt from the perturbed arm's URDF and the three steps simulated with the
scenario's own settings (``simulation``: 6 s, 1 ms samples, RK5 at 1e-9).
The sweep: one diagram per worker, the sample's parameters written into the
plant's Context, the sweep's settings (``robustness.simulation``: 4 s, 2 ms,
RK5 at 1e-7), inline (1 worker), on a local process pool of 2, and on a
2-worker Dask ``LocalCluster`` (started before the clock runs, warmed up).
Every sample is 3 nonlinear step runs; the last lines say how far the sweep's
settling times and overshoots are from the baseline's on the same samples.
Absolute rates drift by 2x within a day on these machines: the ratios are the
result.

    python benchmarks/robustness.py [--samples N]
"""

from __future__ import annotations

import argparse
import time


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=64, help="samples per measurement (default 64)")
    args = ap.parse_args(argv)
    n = args.samples

    from distributed import Client, LocalCluster

    from arm_drake.config import load_scenario
    from arm_drake.experiments.metrics import PAIRS
    from arm_drake.experiments.parallel import InlineExecutor, default_executor
    from arm_drake.experiments.robustness import make_job, run_sweep, sample_arm
    from arm_drake.experiments.simulate import simulate_steps
    from arm_drake.systems.diagrams import MakeClosedLoopDiagram

    scenario = load_scenario()
    job = make_job(scenario)
    sf = job.designs[0][1]
    block = scenario.robustness.block

    def straightforward(count):
        out = []
        for k in range(count):
            arm, _, _ = sample_arm(job.arm, job.uncertainty, job.seed, k)
            cd = MakeClosedLoopDiagram(job.model, sf, plant="nonlinear", arm=arm)
            out.append(simulate_steps(cd, scenario))
        return out

    rows = []

    def timed(label, fn, cores):
        t0 = time.perf_counter()
        result = fn()
        dt = time.perf_counter() - t0
        rows.append((label, n / dt, n / dt / cores))
        return result

    straightforward(2)  # warm up imports and the first plant
    run_sweep(job, 2, block=block, executor=InlineExecutor())
    base = timed("straightforward: rebuilt per sample, 6 s / 1 ms / 1e-9 (baseline)", lambda: straightforward(n), 1)
    fast = timed("sweep, 1 worker (inline)", lambda: run_sweep(job, n, block=block, executor=InlineExecutor()), 1)
    with default_executor(2) as ex:
        timed("sweep, 2 local processes", lambda: run_sweep(job, n, block=block, executor=ex), 2)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        ex = client.get_executor()
        run_sweep(job, 2 * block, block=block, executor=ex)  # warm the workers (imports, diagrams)
        timed("sweep, Dask LocalCluster of 2 workers", lambda: run_sweep(job, n, block=block, executor=ex), 2)
    b = rows[0][1]
    print(f"{'measurement':68s} {'samples/s':>9s} {'per core':>9s} {'ratio':>7s}")
    for label, rate, per_core in rows:
        print(f"{label:68s} {rate:9.1f} {per_core:9.1f} {rate / b:7.1f}")
    dts = max(abs(fast.arrays["settling"][k, 0, p] - base[k].metrics[q].settling_time_s)
              for k in range(n) for p, q in enumerate(PAIRS))
    dos = max(abs(fast.arrays["overshoot"][k, 0, p] - base[k].metrics[q].overshoot_pct)
              for k in range(n) for p, q in enumerate(PAIRS))
    print(f"{n} samples x 3 nonlinear step runs each; target 20 samples/s per core")
    print(f"sweep vs baseline on the same samples: max |settling difference| {dts:.2e} s, "
          f"max |overshoot difference| {dos:.2e} pp")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

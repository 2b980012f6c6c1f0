"""Benchmark of the alpha search: the straightforward loop vs the batched fast path.

For the report's grid (3:0.1:5 x 6:0.1:8 x 6:0.1:8, 9261 combinations) and a
denser one (step 0.05, 68921 combinations) it prints the number of
combinations, the straightforward loop's time (``control.place`` +
``step_response`` + metrics per combination, measured on a random subset and
scaled to the grid), the fast path's wall time on the whole grid (CSV
included), their ratio, and the largest settling-time and overshoot
differences between the two on the subset.  Both run in this process on the
same model (Eq15), so the ratio is what to compare across machines.

    python benchmarks/search.py [--subset 200] [--workers N] [--skip-dense]
"""

from __future__ import annotations

import argparse
import csv
import os
import tempfile
import time

import numpy as np


def _loop(model, alphas, imag, dt=1e-3):
    from arm_drake.experiments.metrics import PAIRS
    from arm_drake.search.reference import evaluate_straightforward

    A, B, C = model.A, model.B, model.C
    t0 = time.perf_counter()
    rows = {}
    for a in alphas:
        m = evaluate_straightforward(A, B, C, tuple(a), imag=imag, dt=dt)
        rows[tuple(a)] = ([m[p].overshoot_pct for p in PAIRS], [m[p].settling_time_s for p in PAIRS])
    return time.perf_counter() - t0, rows


def _read_table(path):
    out = {}
    with open(path, newline="") as fh:
        rd = csv.reader(fh)
        header = next(rd)
        i_os = [k for k, h in enumerate(header) if h.startswith("overshoot_pct_")]
        i_ts = [k for k, h in enumerate(header) if h.startswith("settling_s_")]
        for r in rd:
            key = (round(float(r[0]), 9), round(float(r[1]), 9), round(float(r[2]), 9))
            out[key] = ([float(r[k]) for k in i_os], [float(r[k]) for k in i_ts])
    return out


def run(label, step, subset, workers, repeat, seed=0):
    from arm_drake.design.placement import pole_imaginary_parts
    from arm_drake.model.linearize import eq15_model
    from arm_drake.search.batched import run_fast_search
    from arm_drake.search.grid import SearchConfig

    model = eq15_model()
    imag = pole_imaginary_parts(model.A)
    spec = SearchConfig(alpha1=(3.0, 5.0, step), alpha2=(6.0, 8.0, step), alpha3=(6.0, 8.0, step))
    g = spec.grids()
    grid = np.stack(np.meshgrid(*g, indexing="ij"), axis=-1).reshape(-1, 3)
    n = grid.shape[0]
    rng = np.random.default_rng(seed)
    pick = grid[rng.choice(n, size=min(subset, n), replace=False)]
    t_loop, loop_rows = _loop(model, pick, imag)
    t_loop_full = t_loop / pick.shape[0] * n
    t_plain, _ = _loop(model, pick, imag, dt=None)
    t_plain_full = t_plain / pick.shape[0] * n
    times = []
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "table.csv")
        for _ in range(repeat):
            t0 = time.perf_counter()
            res = run_fast_search(model, spec, path, workers=workers)
            times.append(time.perf_counter() - t0)
        table = _read_table(path)
    t_fast = float(np.median(times))
    d_ts = d_os = 0.0
    for a, (los, lts) in loop_rows.items():
        fos, fts = table[tuple(round(float(x), 9) for x in a)]
        d_ts = max(d_ts, max(abs(x - y) for x, y in zip(fts, lts)))
        d_os = max(d_os, max(abs(x - y) for x, y in zip(fos, los)))
    return {
        "grid": label,
        "combinations": n,
        "loop_s": t_loop_full,
        "plain_loop_s": t_plain_full,
        "loop_measured_on": pick.shape[0],
        "fast_s": t_fast,
        "fast_min_s": float(np.min(times)),
        "ratio": t_loop_full / t_fast,
        "plain_ratio": t_plain_full / t_fast,
        "max_settling_diff_s": d_ts,
        "max_overshoot_diff_pp": d_os,
        "best_alpha": res.best.alpha,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--subset", type=int, default=200, help="combinations the loop is timed on (>= 200)")
    ap.add_argument("--workers", type=int, default=None, help="processes for the fast path (default: all cores)")
    ap.add_argument("--skip-dense", action="store_true", help="only the report's grid")
    ap.add_argument("--repeat", type=int, default=3, help="fast-path runs per grid (the median is printed)")
    args = ap.parse_args(argv)
    runs = [("report 0.1", 0.1)] + ([] if args.skip_dense else [("dense 0.05", 0.05)])
    rows = [run(label, step, max(args.subset, 200), args.workers, args.repeat) for label, step in runs]
    head = (f"{'grid':11s} {'combos':>7s} {'loop s':>8s} {'plain s':>8s} {'fast s':>7s} {'(min)':>6s} "
            f"{'ratio':>6s} {'plain':>6s} {'max dTs s':>10s} {'max dOS pp':>11s}  best alpha")
    print(head)
    for r in rows:
        print(f"{r['grid']:11s} {r['combinations']:7d} {r['loop_s']:8.1f} {r['plain_loop_s']:8.1f} "
              f"{r['fast_s']:7.3f} {r['fast_min_s']:6.3f} {r['ratio']:6.0f} {r['plain_ratio']:6.0f} "
              f"{r['max_settling_diff_s']:10.2e} {r['max_overshoot_diff_pp']:11.2e}  {r['best_alpha']}")
    print(f"loop: control.place + step_response sampled every 1 ms + metrics, the accuracy reference; "
          f"plain: the same with python-control's own time vector. Both timed on {rows[0]['loop_measured_on']} "
          f"random combinations per grid and scaled to the grid. fast: whole grid, CSV included, median of "
          f"{args.repeat} runs, {os.cpu_count()} cores. max dTs / dOS: fast vs loop on the timed combinations.")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""Benchmark of the model stage: symbolic derivation (cold and cached in the process) and a Drake linearization.

Prints each figure and its ratio to the cold derivation measured in the same
process (the baseline), so numbers from different machines compare by ratio.

    python benchmarks/model.py [--repeat N]
"""

from __future__ import annotations

import argparse
import statistics
import time


def _time(fn, repeat):
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)


    import sympy

    from arm_drake.config import default_scenario as default_config
    from arm_drake.model import symbolic as S
    from arm_drake.model.linearize import linear_model

    cfg = default_config()
    def cold():
        sympy.core.cache.clear_cache()
        S.derive("corrected", "full", use_cache=False)

    t_cold = _time(cold, args.repeat)
    S.derive("corrected", "full")
    t_mem = _time(lambda: S.derive("corrected", "full"), args.repeat * 100)
    t_sym_lin = _time(lambda: linear_model(cfg, "symbolic", "report"), args.repeat * 10)
    t_drake = _time(lambda: linear_model(cfg, "drake", "report"), args.repeat * 10)
    t_drake_eq = _time(lambda: linear_model(cfg, "drake", "equilibrium"), args.repeat * 10)

    rows = [
        ("symbolic derivation, cold (baseline)", t_cold),
        ("symbolic derivation, in-process cache", t_mem),
        ("symbolic linearization (cached derivation)", t_sym_lin),
        ("Drake FirstOrderTaylorApproximation (incl. plant build)", t_drake),
        ("Drake Linearize at equilibrium (incl. plant build)", t_drake_eq),
    ]
    print(f"{'measurement':58s} {'seconds':>10s} {'ratio to cold':>14s}")
    for name, t in rows:
        print(f"{name:58s} {t:10.4f} {t / t_cold:14.4f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

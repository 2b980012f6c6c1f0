"""The time of ``arm-drake experiment compare-designs`` against the report's own nonlinear simulation.

Baseline, measured in the same run: ``arm-drake simulate --plant nonlinear``'s
work (the report's state feedback, three 0.05 rad steps on the
MultibodyPlant).  ``compare-designs`` runs every registered design through the same
steps, the disturbance, the seeded noise (1 kHz random samples, so ~6000
integrator restarts a run) and the steps again under torque limits: n x (3 + 1
+ 1 + 3) nonlinear runs.  Each line is the median of ``--repeat`` interleaved
in-process runs; absolute times drift by 2x within a day on these machines,
the ratios are the result.  The per-part lines time one design's part alone.

With ``--processes`` it times whole commands instead, as a user runs them, each a fresh process, against
the process ``arm-drake simulate --plant nonlinear --json`` measured in the same run (interleaved, the
median of ``--repeat``): ``experiment margins``, ``experiment digital``, ``experiment workspace --workers
2`` and ``reproduce`` (into a temporary folder).

    python benchmarks/experiments.py [--repeat N] [--processes]
"""

from __future__ import annotations

import argparse

from interleaved import median_times, print_ratios


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs per measurement (the median is printed)")
    ap.add_argument("--processes", action="store_true", help="time whole commands, each a fresh process")
    args = ap.parse_args(argv)
    if args.processes:
        return processes(args.repeat)

    from arm_drake.config import load_scenario
    from arm_drake.experiments.closed_loops import build_for
    from arm_drake.experiments.simulate import simulate_steps
    from arm_drake.experiments.suite import run_experiment

    scenario = load_scenario()
    # the noise runs with the steps' tight integrator instead of noise.simulator (RK3 at 1e-6)
    tight = load_scenario(text="noise: {simulator: {integration_scheme: runge_kutta5, accuracy: 1.0e-9}}")

    def baseline():
        simulate_steps(build_for(scenario, "sf", "nonlinear"), scenario)

    from arm_drake.systems.kinds import controller_kinds

    n = len(controller_kinds())  # every registered kind: 3 steps, the disturbance, the noise, 3 limited steps
    jobs = [
        ("simulate --plant nonlinear (baseline: 3 runs)", baseline),
        (f"experiment compare-designs ({n} designs, {8 * n} runs)", lambda: run_experiment("compare-designs", scenario)),
        ("  part: lqr, 3 steps", lambda: run_experiment("lqr", scenario, only=("lqr",))),
        ("  part: pole placement, disturbance", lambda: run_experiment("disturbance", scenario,
                                                                       only=("pole_placement",))),
        ("  part: pole placement + Kalman, noise", lambda: run_experiment("kalman", scenario,
                                                                          only=("pole_placement+kalman",))),
        ("  part: pole placement, steps + limited steps", lambda: run_experiment("torque-limits", scenario,
                                                                                 only=("pole_placement",))),
        ("  noise part at RK5 1e-9 (the steps' integrator)", lambda: run_experiment("kalman", tight,
                                                                                     only=("pole_placement+kalman",))),
    ]
    baseline()  # warm up: imports, the symbolic model, Drake's first plant
    print_ratios(jobs, median_times(jobs, args.repeat), 50)
    print(f"ratios against the baseline (first line); medians of {args.repeat} interleaved in-process runs")
    a = run_experiment("kalman", scenario, only=("pole_placement+kalman",)).payload["designs"][0]["noise"]
    b = run_experiment("kalman", tight, only=("pole_placement+kalman",)).payload["designs"][0]["noise"]
    rel = abs(a["rms_estimation_error_total"] / b["rms_estimation_error_total"] - 1)
    print(f"noise.simulator (RK3 1e-6) vs RK5 1e-9: rms estimation error differs by {rel:.1e} (relative)")
    return 0


def processes(repeat: int) -> int:
    """Whole commands against ``simulate --plant nonlinear --json``, each a fresh process."""
    import subprocess
    import sys
    import tempfile

    def command(*argv):
        def run():
            subprocess.run([sys.executable, "-m", "arm_drake.cli", *argv], check=True, stdout=subprocess.DEVNULL,
                           stderr=subprocess.DEVNULL)
        return run

    with tempfile.TemporaryDirectory() as tmp:
        jobs = [("simulate --plant nonlinear --json (baseline)", command("simulate", "--plant", "nonlinear", "--json")),
                ("experiment margins --json", command("experiment", "margins", "--json")),
                ("experiment digital --json", command("experiment", "digital", "--json")),
                ("experiment workspace --json --workers 2", command("experiment", "workspace", "--json", "--workers",
                                                                    "2")),
                ("reproduce", command("reproduce", "--quiet", "--out", f"{tmp}/out"))]
        print_ratios(jobs, median_times(jobs, repeat), 46)
    print(f"ratios against the baseline (first line); medians of {repeat} interleaved runs, each a fresh process")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

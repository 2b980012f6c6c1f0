"""The tracking experiment and the workspace map, each against a baseline run in the same process.

Tracking. Baseline: the report's three 0.05 rad steps of its state feedback on the nonlinear arm
(``simulate_steps``). Against it: the tracking experiment of the default scenario (its designs along
the 3 s motion) and each design alone, each run cold (the gain table's poses designed again).

Workspace. Baseline: the default map (64 targets, 4 designs) inline, each design's diagram built once and
reused for every target, as ``arm-drake experiment workspace`` runs it. Against it: the same map on a pool
of ``--workers`` processes, and the straightforward loop, one diagram rebuilt per target and design. Every
run starts cold (no diagram, no gain table kept from the one before). The map's wall time on the pool is
printed too: the bound is a minute on 2 cores.

Each line is the median of ``--repeat`` interleaved in-process runs; absolute times drift by 2x within a
day on these machines, the ratios are the result.

    python benchmarks/large_motions.py [--repeat N] [--workers N] [--part tracking|workspace|both]
"""

from __future__ import annotations

import argparse

from interleaved import median_times, print_ratios


def tracking_jobs(ad):
    from arm_drake.experiments.workspace import clear_caches

    scenario = ad.default_scenario()
    model = ad.linear_model(scenario, "drake", "equilibrium")
    sf = ad.design_controller(model, scenario.design).sf

    def cold(scenario):
        def run():
            clear_caches()  # the gain table's poses are designed again
            ad.run_experiment("tracking", scenario)
        return run

    def one(kind):
        return cold(ad.load_scenario(text=f"trajectory: {{designs: [{kind}]}}"))

    return [("3 steps of the report's design (baseline)",
             lambda: ad.simulate_steps(ad.MakeClosedLoopDiagram(model, sf, plant="nonlinear", arm=scenario.arm),
                                       scenario)),
            (f"tracking experiment, {len(scenario.trajectory.designs)} designs", cold(scenario)),
            *[(f"tracking, {kind} alone", one(kind)) for kind in scenario.trajectory.designs]]


def workspace_jobs(ad, workers: int):
    import numpy as np

    from arm_drake.experiments.parallel import InlineExecutor, default_executor
    from arm_drake.experiments.integrator import simulator_config_of
    from arm_drake.experiments.simulate import run_reference
    from arm_drake.experiments.workspace import clear_caches, make_workspace_job, move_metrics, run_workspace

    scenario = ad.default_scenario()
    job = make_workspace_job(scenario)

    def mapped(executor_of):
        def run():
            clear_caches()
            with executor_of() as ex:
                run_workspace(job, executor=ex, block=scenario.workspace.block)
        return run

    def rebuilt():
        # the loop a user writes first: for every target and design, build the diagram with its reference in it
        clear_caches()
        sim = job.simulation
        config = simulator_config_of(sim["simulator"])
        for target in job.targets:
            r = target - job.model.q0
            for _, sf in job.designs:
                cd = ad.MakeClosedLoopDiagram(job.model, sf, plant="nonlinear", arm=job.arm)
                run = run_reference(cd, r, sim["t_final"], simulator_config=config, log_period=sim["log_period"],
                                    divergence_bound=sim["divergence_bound"])
                move_metrics(run.t, run.y, np.asarray(r), job.spec)

    return [(f"map of {len(job.targets)} targets, inline (baseline)", mapped(InlineExecutor)),
            (f"the same map on {workers} processes", mapped(lambda: default_executor(workers))),
            ("one diagram rebuilt per target and design", rebuilt)]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1, help="runs per measurement (the median is printed)")
    ap.add_argument("--workers", type=int, default=2, help="processes of the pooled map (default 2)")
    ap.add_argument("--part", choices=("tracking", "workspace", "both"), default="both")
    args = ap.parse_args(argv)

    import arm_drake as ad

    if args.part in ("tracking", "both"):
        jobs = tracking_jobs(ad)
        jobs[0][1]()  # warm up: Drake's first diagram
        print_ratios(jobs, median_times(jobs, args.repeat), 46)
    if args.part in ("workspace", "both"):
        jobs = workspace_jobs(ad, args.workers)
        ad.run_experiment("workspace", ad.load_scenario(text="workspace: {cells: [2, 2]}"))  # warm up: imports
        medians = median_times(jobs, args.repeat)
        print_ratios(jobs, medians, 46)
        print(f"the map on {args.workers} processes took {medians[jobs[1][0]]:.1f} s of wall time "
              f"({'under' if medians[jobs[1][0]] < 60 else 'over'} a minute)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

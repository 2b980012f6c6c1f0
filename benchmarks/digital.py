"""The time of a sampled controller's run against the continuous one's, on the nonlinear arm.

Baseline, measured in the same run: the report's state feedback, continuous,
through the three 0.05 rad steps on the MultibodyPlant. Against it the same
design sampled at 1 kHz (every sample restarts the integrator: 6000 restarts a
6 s step) with ideal, differenced and observed velocities, and a 5 kHz run, each with the
experiment's integrator (fixed-step RK3 landing on every sample); the last line
is the 1 kHz run with the continuous runs' error-controlled RK5 instead, which
restarts its step-size control at every sample.
Each line is the median of ``--repeat`` interleaved in-process runs; absolute
times drift by 2x within a day on these machines, the ratios are the result.

    python benchmarks/digital.py [--repeat N]
"""

from __future__ import annotations

import argparse
import dataclasses

from interleaved import median_times, print_ratios


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs per measurement (the median is printed)")
    args = ap.parse_args(argv)

    import numpy as np

    import arm_drake as ad
    from arm_drake.config.schema import Implementation
    from arm_drake.experiments.robustness import simulator_config_of, simulator_fields

    scenario = ad.default_scenario()
    model = ad.linear_model(scenario, "drake", "equilibrium")
    sf = ad.design_controller(model, scenario.design).sf
    arm = dataclasses.replace(scenario.arm, effort_limits=None)
    poles = 5.0 * np.asarray(sf.estimate_poles(model.A, model.B))

    def sampled(rate, source, scheme=None):
        im = Implementation(sample_period_s=1.0 / rate, velocity_source=source)
        # a sampled loop's own integrator (fixed-step RK3 landing on the samples, what simulate_steps picks for
        # the default settings), or the continuous runs' RK5 with error control, set explicitly
        rk5 = simulator_config_of({**simulator_fields(scenario.simulation.simulator), "max_step_size": 0.1 - 1e-12})
        s = scenario if scheme != "rk5" else dataclasses.replace(
            scenario, simulation=dataclasses.replace(scenario.simulation, simulator=rk5))
        return lambda: ad.simulate_steps(ad.MakeClosedLoopDiagram(model, sf, plant="nonlinear", arm=arm,
                                                                  implementation=im, observer_poles=poles), s)

    jobs = [("continuous (baseline: 3 steps)",
             lambda: ad.simulate_steps(ad.MakeClosedLoopDiagram(model, sf, plant="nonlinear", arm=arm), scenario)),
            ("sampled 1 kHz, ideal velocities", sampled(1000, "ideal")),
            ("sampled 1 kHz, differenced velocities", sampled(1000, "difference")),
            ("sampled 1 kHz, discrete observer", sampled(1000, "observer")),
            ("sampled 5 kHz, ideal velocities", sampled(5000, "ideal")),
            ("sampled 1 kHz, ideal, RK5 error control", sampled(1000, "ideal", "rk5"))]
    jobs[0][1]()  # warm up
    print_ratios(jobs, median_times(jobs, args.repeat), 42)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

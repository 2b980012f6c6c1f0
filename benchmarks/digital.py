"""The time of a sampled controller's run against the continuous one's, on the nonlinear arm.

Baseline, measured in the same run: the report's state feedback, continuous,
through the three 0.05 rad steps on the MultibodyPlant. Against it the same
design sampled at 1 kHz (every sample restarts the integrator: 6000 restarts a
6 s step) with ideal, differenced and observed velocities, and a 5 kHz run, each with the
experiment's integrator (fixed-step RK3 landing on every sample); the last line
is the 1 kHz run with the continuous runs' error-controlled RK5 instead, which
restarts its step-size control at every sample. The last two lines are the floor of any sampled loop in
Drake: the plant and the report's law as Drake's own MatrixGain, Adder and ZeroOrderHold, on the same
fixed-step RK3, nothing else.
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
    from arm_drake.experiments.integrator import simulator_config_of, simulator_fields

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

    def plain_drake(rate):
        # the floor of any sampled loop in Drake: the arm's MultibodyPlant, the report's affine law as Drake's
        # MatrixGain and Adder behind a ZeroOrderHold, the same fixed-step RK3 landing on every sample; no
        # arm_drake system, no log, no dense output, no divergence check, and the diagrams built beforehand
        from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
        from pydrake.systems.framework import DiagramBuilder
        from pydrake.systems.primitives import Adder, ConstantVectorSource, MatrixGain, ZeroOrderHold

        from arm_drake.experiments.simulate import sampled_simulator_config

        T = 1.0 / rate
        loops = []  # built once, outside the timing: the floor is the simulation alone
        for i in range(3):
            builder = DiagramBuilder()
            plant = builder.AddSystem(ad.MakeArmPlant(arm))
            idx = ad.arm_indexing(plant)
            Sx, Su = idx.state_selector, idx.actuator_selector
            r = np.zeros(3)
            r[i] = scenario.simulation.nonlinear_step
            x0, u0 = np.asarray(model.x0, dtype=float), np.asarray(model.u0, dtype=float)
            feedback = builder.AddSystem(MatrixGain(-Su @ sf.K @ Sx))
            offset = builder.AddSystem(ConstantVectorSource(Su @ (u0 + sf.G @ r + sf.K @ x0)))
            total = builder.AddSystem(Adder(2, 3))
            hold = builder.AddSystem(ZeroOrderHold(T, 3))
            builder.Connect(plant.get_state_output_port(), feedback.get_input_port())
            builder.Connect(feedback.get_output_port(), total.get_input_port(0))
            builder.Connect(offset.get_output_port(), total.get_input_port(1))
            builder.Connect(total.get_output_port(), hold.get_input_port())
            builder.Connect(hold.get_output_port(), plant.get_actuation_input_port())
            loops.append((builder.Build(), plant, hold, Sx.T @ x0, Su @ u0))

        def run():
            for diagram, plant, hold, x_plant, u_plant in loops:
                simulator = Simulator(diagram)
                ApplySimulatorConfig(sampled_simulator_config(T), simulator)
                context = simulator.get_mutable_context()
                plant.SetPositionsAndVelocities(plant.GetMyMutableContextFromRoot(context), x_plant)
                hold.GetMyMutableContextFromRoot(context).SetDiscreteState(u_plant)
                simulator.AdvanceTo(scenario.simulation.t_final)
        return run

    jobs = [("continuous (baseline: 3 steps)",
             lambda: ad.simulate_steps(ad.MakeClosedLoopDiagram(model, sf, plant="nonlinear", arm=arm), scenario)),
            ("sampled 1 kHz, ideal velocities", sampled(1000, "ideal")),
            ("sampled 1 kHz, differenced velocities", sampled(1000, "difference")),
            ("sampled 1 kHz, discrete observer", sampled(1000, "observer")),
            ("sampled 5 kHz, ideal velocities", sampled(5000, "ideal")),
            ("sampled 1 kHz, ideal, RK5 error control", sampled(1000, "ideal", "rk5")),
            ("plain Drake loop at 1 kHz (the floor, see above)", plain_drake(1000)),
            ("plain Drake loop at 5 kHz", plain_drake(5000))]
    jobs[0][1]()  # warm up
    print_ratios(jobs, median_times(jobs, args.repeat), 48)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

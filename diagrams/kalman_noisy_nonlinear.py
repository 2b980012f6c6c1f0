"""State feedback on a steady-state Kalman filter's estimate, under seeded sensor and torque noise, on the nonlinear arm.

Designs the scenario's controller at the gravity-compensated equilibrium and
the Kalman gain (Drake's SteadyStateKalmanFilter) for the scenario's noise
intensities; arm_drake.MakeClosedLoopDiagram wires the MultibodyPlant, white
measurement noise on the joint angles and white torque noise on the joints
(Drake RandomSources), a state estimator that sees the noisy angles and the
applied torque, the controller on its estimate, and Drake loggers. Simulates
the loop regulating its operating point with the scenario's noise seed and
writes into --out the graphviz export (kalman_noisy_nonlinear.dot, .svg with
graphviz) and the estimation error of the joint angles
(kalman_noisy_nonlinear_estimation_error.png/.svg).

    python diagrams/kalman_noisy_nonlinear.py --out out/
"""

from pathlib import Path

import arm_drake as ad


def main(argv=None) -> int:
    args = ad.script_parser(__doc__).parse_args(argv)
    scenario = ad.scenario_of(args)
    noise = scenario.noise
    model = ad.linear_model(scenario, "drake", "equilibrium")
    design = ad.design_controller(model, scenario.design, noise=noise).sf
    kalman = ad.observer_gain(model, ad.Kalman(), design, noise=noise)

    cd = ad.MakeClosedLoopDiagram(model, design, plant="nonlinear", arm=scenario.arm, L=kalman.L, noise=noise,
                                  loggers=noise.sample_period_s, reference=[0.0, 0.0, 0.0],
                                  name="kalman_noisy_nonlinear")
    run = ad.run_noise(cd, noise, scenario.simulation.t_final)
    out = Path(args.out)
    info = ad.export_graphviz(cd.diagram, out / cd.name)
    paths = [p for p in (info["dot"], info["svg"]) if p]
    paths += ad.joint_traces({"Kalman filter": (run.t, (run.x_hat - run.dx)[:3])}, out / f"{cd.name}_estimation_error",
                             f"estimation error of the joint angles, noise seed {noise.seed}", "x_hat - x [rad]")
    metrics = run.metrics()
    print(f"rms estimation error {metrics['rms_estimation_error_total']:.3g}, rms torque "
          f"{[round(v, 4) for v in metrics['rms_torque_Nm']]} N m")
    print("wrote " + ", ".join(map(str, paths)))
    return 0


if __name__ == "__main__":
    ad.run_script(main)

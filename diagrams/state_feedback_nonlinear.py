"""State feedback u = u0 + G r - K (x - x0) on the nonlinear MultibodyPlant, designed at the gravity-compensated equilibrium.

Designs the scenario's controller on Drake's linearization at u0 = g(q0)
(report erratum E3: the report's own point is not an equilibrium), builds the
closed loop explicitly with Drake's DiagramBuilder (the controller, the URDF's
MultibodyPlant behind report-order ports, the exported reference and
torque_disturbance inputs), simulates a step on each reference channel and
writes into --out the graphviz export (state_feedback_nonlinear.dot, .svg with
graphviz) and the step responses (state_feedback_nonlinear_steps.png/.svg).

    python diagrams/state_feedback_nonlinear.py --out out/
"""

from pydrake.systems.framework import DiagramBuilder

import arm_drake as ad


def main(argv=None) -> int:
    args = ad.script_parser(__doc__).parse_args(argv)
    scenario = ad.scenario_of(args)
    model = ad.linear_model(scenario, "drake", "equilibrium")
    design = ad.design_controller(model, scenario.design, noise=scenario.noise).sf
    x0, u0 = ad.operating_point(model, "nonlinear")

    builder = DiagramBuilder()
    controller, affine = ad.MakeControllerFor(design, C=model.C, x0=x0, u0=u0)  # the design's kind chooses it
    loop = ad.AddClosedLoop(builder, controller, plant="nonlinear", model=model, arm=scenario.arm)
    ad.ExportClosedLoopPorts(builder, loop)
    diagram = builder.Build()
    diagram.set_name("state_feedback_nonlinear")

    cd = ad.ControlDiagram(diagram=diagram, loop=loop, model=model, design=design, affine_u=affine)
    paths = ad.write_diagram_outputs(cd, ad.simulate_steps(cd, scenario), scenario, args.out)
    print("wrote " + ", ".join(map(str, paths)))
    return 0


if __name__ == "__main__":
    ad.run_script(main)

"""State feedback u = G r - K x on the linear model (the report's Eq15 by default; --source picks another).

Designs the scenario's controller, builds the closed loop explicitly with
Drake's DiagramBuilder (the controller, the LinearSystem plant, the exported
reference and torque_disturbance inputs), simulates a step on each reference
channel with Drake's Simulator, and writes into --out the graphviz export
(state_feedback_linear.dot, .svg with graphviz) and the step responses
(state_feedback_linear_steps.png/.svg).

    python diagrams/state_feedback_linear.py --out out/
"""

from pydrake.systems.framework import DiagramBuilder

import arm_drake as ad


def main(argv=None) -> int:
    parser = ad.script_parser(__doc__)
    parser.add_argument("--source", default="eq15", help="linear model: eq15, symbolic-as-printed, symbolic, drake")
    args = parser.parse_args(argv)
    scenario = ad.scenario_of(args)
    model = ad.linear_model(scenario, args.source, "report")
    design = ad.design_controller(model, scenario.design, noise=scenario.noise).sf
    x0, u0 = ad.operating_point(model, "linear")  # zero: the linear plant runs in deviation coordinates

    builder = DiagramBuilder()
    controller = ad.MakeStateFeedbackController(design, x0, u0)
    loop = ad.AddClosedLoop(builder, controller, plant="linear", model=model)
    ad.ExportClosedLoopPorts(builder, loop)
    diagram = builder.Build()
    diagram.set_name("state_feedback_linear")

    cd = ad.ControlDiagram(diagram=diagram, loop=loop, model=model, design=design, affine_u=True)
    paths = ad.write_diagram_outputs(cd, ad.simulate_steps(cd, scenario), scenario, args.out)
    print("wrote " + ", ".join(map(str, paths)))
    return 0


if __name__ == "__main__":
    ad.run_script(main)

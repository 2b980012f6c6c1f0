"""State feedback u = u0 + G r - K (x - x0), on the nonlinear MultibodyPlant, designed at the gravity-compensated equilibrium.

Designs the scenario's controller, builds the closed loop explicitly with
Drake's DiagramBuilder (controller, plant, exported reference and
torque_disturbance inputs), simulates a step on each reference channel with
Drake's Simulator, and writes into --out the graphviz export
(state_feedback_nonlinear.dot, and .svg when graphviz is installed) and the step
responses (state_feedback_nonlinear_steps.png/.svg).

    python diagrams/state_feedback_nonlinear.py --out out/
"""

import argparse
import sys

from pydrake.systems.framework import DiagramBuilder

from arm_drake.config import load_scenario
from arm_drake.design.controller import design_controller
from arm_drake.errors import ArmDrakeError
from arm_drake.experiments.simulate import simulate_steps
from arm_drake.model.linearize import linear_model
from arm_drake.report.plotting import write_diagram_outputs
from arm_drake.systems.closed_loop import (
    AddClosedLoop,
    ControlDiagram,
    ExportClosedLoopPorts,
)
from arm_drake.systems.controllers import MakeStateFeedbackController


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out", help="output folder (default ./out)")
    parser.add_argument("--config", help="YAML scenario merged over the defaults")
    parser.add_argument("--scenario", help="a named scenario (of --config, or the packaged ones)")

    args = parser.parse_args(argv)

    scenario = load_scenario(args.config, args.scenario)
    # the nonlinear arm needs a design at an equilibrium, u0 = g(q0) (report erratum E3, docs/report-errata.md)
    model = linear_model(scenario, "drake", "equilibrium")
    x0, u0 = model.x0, model.u0
    comp = design_controller(model, scenario.design)

    builder = DiagramBuilder()
    controller = MakeStateFeedbackController(comp.sf, x0, u0, "state_feedback")
    loop = AddClosedLoop(builder, controller, "nonlinear", model, scenario.arm)
    ExportClosedLoopPorts(builder, loop)  # reference, torque_disturbance -> y, u, x
    diagram = builder.Build()
    diagram.set_name("state_feedback_nonlinear")

    cd = ControlDiagram(diagram, loop, model, comp.sf)
    paths = write_diagram_outputs(cd, simulate_steps(cd, scenario), scenario, args.out)
    print("wrote " + ", ".join(map(str, paths)))
    return 0

if __name__ == "__main__":
    try:
        sys.exit(main())
    except ArmDrakeError as exc:
        print(f"{sys.argv[0]}: error: {exc}", file=sys.stderr)
        sys.exit(2)

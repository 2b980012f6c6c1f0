"""The report's observer-based compensator (Eq20) on the linear model: Drake's LuenbergerObserver, u = G r - K x_hat.

The observer runs inside the controller on the linear model and is fed the
controller's own command; the loop is the report's Eq20 (report erratum E2:
the report's code builds another matrix). Built with
arm_drake.MakeClosedLoopDiagram (observer_form="compensator"); simulates a step
on each reference channel and writes into --out the graphviz export
(observer_compensator_linear.dot, .svg with graphviz) and the step responses
(observer_compensator_linear_steps.png/.svg), which equal state feedback's
(the separation principle: the estimate starts exact).

    python diagrams/observer_compensator_linear.py --out out/
"""

import arm_drake as ad


def main(argv=None) -> int:
    parser = ad.script_parser(__doc__)
    parser.add_argument("--source", default="eq15", help="linear model: eq15, symbolic-as-printed, symbolic, drake")
    args = parser.parse_args(argv)
    scenario = ad.scenario_of(args)
    model = ad.linear_model(scenario, args.source, "report")
    comp = ad.design_controller(model, scenario.design, noise=scenario.noise)

    cd = ad.MakeClosedLoopDiagram(model, comp.sf, plant="linear", L=comp.L, observer_form="compensator")
    paths = ad.write_diagram_outputs(cd, ad.simulate_steps(cd, scenario), scenario, args.out)
    print("wrote " + ", ".join(map(str, paths)))
    return 0


if __name__ == "__main__":
    ad.run_script(main)

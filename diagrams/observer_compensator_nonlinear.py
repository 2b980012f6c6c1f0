"""The report's observer-based compensator on the nonlinear MultibodyPlant, from an initial estimation error.

The observer (Drake's LuenbergerObserver on the linear model at the
gravity-compensated equilibrium) is fed y - y0 and the command u - u0; here its
estimate starts off by the scenario's design.estimation_error, so the
responses show what the observer costs (with an exact start they would equal
state feedback's). Built with arm_drake.MakeClosedLoopDiagram
(observer_form="compensator"); writes into --out the graphviz export
(observer_compensator_nonlinear.dot, .svg with graphviz) and the step responses
(observer_compensator_nonlinear_steps.png/.svg).

    python diagrams/observer_compensator_nonlinear.py --out out/
"""

import arm_drake as ad


def main(argv=None) -> int:
    args = ad.script_parser(__doc__).parse_args(argv)
    scenario = ad.scenario_of(args)
    model = ad.linear_model(scenario, "drake", "equilibrium")
    comp = ad.design_controller(model, scenario.design, noise=scenario.noise)

    cd = ad.MakeClosedLoopDiagram(model, comp.sf, plant="nonlinear", arm=scenario.arm, L=comp.L,
                                  observer_form="compensator")
    res = ad.simulate_steps(cd, scenario, estimation_error=scenario.design.estimation_error)
    paths = ad.write_diagram_outputs(cd, res, scenario, args.out)
    print("wrote " + ", ".join(map(str, paths)))
    return 0


if __name__ == "__main__":
    ad.run_script(main)

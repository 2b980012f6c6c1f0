"""``arm-drake compare``: state feedback against the observer-based compensator (the report's Fig5)."""

from __future__ import annotations

from .base import Command, at_option, json_option, print_result, scenario, scenario_options, source_option


def arguments(p) -> None:
    scenario_options(p)
    source_option(p, "eq15")
    at_option(p)
    p.add_argument("--alpha", type=float, nargs=3, metavar="A", help="override the pole-placement alpha")
    json_option(p)


def run(args) -> int:
    from ..design.controller import design_report_controller, luenberger_factor
    from ..experiments.compare import compare
    from ..experiments.sections import check_sections
    from ..model.linearize import linear_model
    from ..report.text import compare_text, used

    cfg = scenario(args)
    check_sections(cfg, "compare")
    dcfg, simcfg = cfg.design, cfg.simulation
    pp = dcfg.pole_placement
    alpha = tuple(args.alpha) if args.alpha else pp.alpha
    model = linear_model(cfg, args.source, args.at)
    comp = design_report_controller(model, alpha, luenberger_factor(dcfg), pp.allow_unstable)
    res = compare(model, comp, dcfg.estimation_error, max(simcfg.t_final, 8.0), log_period=simcfg.log_period,
                  simulator_config=simcfg.simulator)
    payload = {**res.payload(), **used(args.source, model.at, "linear")}
    return print_result(args, payload, lambda: compare_text(payload))


COMMAND = Command(name="compare", help="state feedback vs observer-based compensator (Fig5), 4 variants",
                  arguments=arguments, run=run)

"""``arm-drake simulate``: one controller diagram, three step runs, their metrics."""

from __future__ import annotations

from pathlib import Path

from ..config.constants import REPORT_DIAGRAMS
from .base import (
    Command,
    at_option,
    check_figures,
    json_option,
    out_option,
    plant_option,
    print_result,
    scenario,
    scenario_options,
    source_option,
)

#: What ``--out DIR`` writes: the diagram, and its step responses as a table and a figure.
WRITES = ("DIR/<diagram>/<diagram>.dot", "DIR/<diagram>/<diagram>.svg (with graphviz)",
          "DIR/<diagram>/<diagram>_steps.csv", "DIR/<diagram>/<diagram>_steps.png", "DIR/<diagram>/<diagram>_steps.svg")


def arguments(p) -> None:
    scenario_options(p)
    source_option(p)
    at_option(p, None, "default: report for the linear plant (the report's point), equilibrium for the nonlinear one "
                       "(the arm is held only where gravity is compensated)")
    p.add_argument("--diagram", choices=REPORT_DIAGRAMS, default="sf", help="state feedback or observer-based")
    plant_option(p, "linear", "linear: the linear model as the plant (default, the report's own setting; unit steps, "
                              "as the report's); nonlinear: Drake's MultibodyPlant of the URDF (steps of "
                              "simulation.nonlinear_step, small enough for the linear design to hold; the "
                              "experiments' default)")
    p.add_argument("--alpha", type=float, nargs=3, metavar="A", help="override the pole-placement alpha")
    out_option(p, WRITES, lead="also write", note="the folder whole or not at all")
    json_option(p)


def run(args) -> int:
    from ..experiments.closed_loops import build_for
    from ..experiments.simulate import simulate_steps
    from ..fileio import atomic_folder, check_folder_name, check_replaceable_dir
    from ..report.text import simulate_text, used

    if args.out:
        check_folder_name(args.out, "--out", "DIR/<diagram>/ with the diagram, its step responses and their CSV")
        check_figures()
    cfg = scenario(args)
    cd = build_for(cfg, args.diagram, args.plant, source=args.source, alpha=args.alpha and tuple(args.alpha),
                   at=args.at)
    folder = Path(args.out) / cd.name if args.out else None
    if folder is not None:  # before the simulation: a folder of the user's is refused now
        check_replaceable_dir(folder, "--out")
    res = simulate_steps(cd, cfg)
    alpha = cd.design.alpha
    payload = {"diagram": cd.name, **used(args.source, cd.model.at, args.plant),
               "alpha": list(alpha) if alpha is not None else None, "step_rad": res.runs[0].amplitude,
               "placement": cd.design.placement, **res.payload()}
    if args.out:
        from ..report.plotting import write_diagram_outputs
        from ..report.tables import write_steps_csv

        with atomic_folder(folder, "--out") as tmp:  # whole, or the old folder stays; one writer at a time
            written = write_diagram_outputs(cd, res, cfg, tmp)  # graphviz and the step-response figure
            written.append(write_steps_csv(res, tmp / f"{cd.name}_steps.csv"))
        payload["files"] = [str(folder / p.name) for p in written]
    return print_result(args, payload, lambda: simulate_text(payload))


COMMAND = Command(name="simulate", help="simulate one controller diagram (3 step runs) and print its metrics",
                  arguments=arguments, run=run, writes=WRITES)

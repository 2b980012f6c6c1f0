"""``arm-drake experiment NAME``: a registered experiment, each design side by side."""

from __future__ import annotations

import contextlib
from pathlib import Path

from ..errors import ConfigError
from ..experiments.registry import experiment, experiment_names
from .base import (
    Command,
    check_figures,
    executor_context,
    json_option,
    out_option,
    plant_option,
    print_result,
    scenario,
    scenario_options,
    scheduler_option,
    workers_option,
)

#: What ``--out DIR`` writes: the JSON, the report as Markdown and as one page, its figures.
WRITES = ("DIR/<name>/results.json", "DIR/<name>/report.md", "DIR/<name>/report.html",
          "DIR/<name>/<name>_<figure>.png", "DIR/<name>/<name>_<figure>.svg")


def _parallel() -> list[str]:
    """The experiments whose independent work ``--workers`` and ``--scheduler`` run."""
    return [n for n in experiment_names() if experiment(n).executor and not experiment(n).samples]


def arguments(p) -> None:
    p.add_argument("name", metavar="NAME",
                   help="; ".join(f"{e}: {experiment(e).summary}" for e in experiment_names()))
    scenario_options(p)
    plant_option(p, "nonlinear", "nonlinear: Drake's MultibodyPlant of the URDF, designs at the gravity-compensated "
                                 "equilibrium (default: the experiments ask how the design does on the real arm, "
                                 "where simulate defaults to the report's linear plant); linear: the linear model at "
                                 "the scenario's point")
    out_option(p, WRITES, lead="also write", note="the folder whole or not at all")
    json_option(p)
    sampled = [n for n in experiment_names() if experiment(n).samples]
    p.add_argument("--samples", type=int, metavar="N",
                   help=f"{', '.join(sampled)}: also run every design on N arms of robustness.uncertainty "
                        "(seed robustness.seed)")
    takers = ", ".join(_parallel() + [f"{n} --samples" for n in sampled])
    workers_option(p, f"{takers}: local processes (default: all cores)")
    scheduler_option(p, f"the independent work of {takers}")


def run(args) -> int:
    from ..experiments.suite import run_experiment
    from ..fileio import check_output_dir, check_replaceable_dir

    exp = experiment(args.name)  # a registered one (a plugin's too): one line otherwise, before any work
    if args.out:
        check_output_dir(args.out, "--out")
        check_replaceable_dir(Path(args.out) / args.name, "--out")
        check_figures()
    # the executor runs an experiment's independent work: its designs, the digital sweep's runs, the workspace
    # map's cells, the tracking samples
    parallel = exp.executor and (not exp.samples or args.samples is not None)
    for option, given in (("--workers", args.workers is not None), ("--scheduler", args.scheduler is not None)):
        if given and not parallel:
            raise ConfigError(f"{option}: runs the independent work of {', '.join(_parallel())} and tracking "
                              f"--samples; expected no {option} with {args.name}"
                              + (" without --samples" if exp.samples else ""))
    if args.samples is not None and not exp.samples:
        raise ConfigError(f"--samples: the tracking experiment's runs on perturbed arms; expected no --samples "
                          f"with {args.name}")
    if args.samples is not None:
        from ..config.schema import check_sweep_samples

        check_sweep_samples(args.samples, "--samples")
    context = executor_context(args) if parallel else None
    cfg = scenario(args)
    with context if context is not None else contextlib.nullcontext() as executor:
        # a bar on stderr, on a terminal only; stdout stays the JSON alone
        result = run_experiment(args.name, cfg, args.plant, executor=executor, samples=args.samples,
                                progress=not args.json)
        if args.out:  # the figures drawn side by side on the same workers
            from ..report.experiments import write_experiment

            write_experiment(result, cfg, Path(args.out), executor=executor)
    from ..report.experiments import experiment_text
    from ..report.tables import terminal_width

    return print_result(args, result.payload, lambda: experiment_text(result.payload, terminal_width()))


COMMAND = Command(name="experiment", help="run an experiment beyond the report (each design side by side)",
                  arguments=arguments, run=run, writes=WRITES)

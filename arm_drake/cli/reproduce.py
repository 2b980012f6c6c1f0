"""``arm-drake reproduce``: the report reproduced into a folder."""

from __future__ import annotations

from pathlib import Path

from .base import Command, check_figures, note, out_option, scenario_options, workers_option

#: What ``--out DIR`` writes: the report as Markdown and as one page, its JSON, figures, search tables, diagrams.
WRITES = ("DIR/report.md", "DIR/report.html", "DIR/results.json", "DIR/<figure>.png", "DIR/<figure>.svg",
          "DIR/search_<source>.csv", "DIR/diagrams/<diagram>.dot", "DIR/diagrams/<diagram>.svg (with graphviz)")


def arguments(p) -> None:
    scenario_options(p)
    out_option(p, WRITES, note="DIR is ./arm_drake_report by default, written whole or not at all",
               default="arm_drake_report")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.add_argument("--allow-large", action="store_true",
                   help="run a search grid of more than 1,000,000 combinations (refused otherwise)")
    workers_option(p, "local processes for the experiments' independent parts (default: all cores)")


def run(args) -> int:
    from ..experiments.parallel import check_workers, default_executor
    from ..fileio import check_replaceable_dir
    from ..report.reproduce import reproduce

    check_replaceable_dir(args.out, "--out")
    check_figures()
    workers, said = check_workers(args.workers)
    note(said)
    with default_executor(workers) as executor:
        reproduce(args.config, Path(args.out), progress=not args.quiet, scenario_name=args.scenario,
                  overrides=args.set, allow_large=args.allow_large, executor=executor)
    return 0


COMMAND = Command(name="reproduce", help="reproduce the report into a folder (report.md, results.json)",
                  arguments=arguments, run=run, writes=WRITES)

"""``arm-drake search``: the report's alpha search over the pole pattern."""

from __future__ import annotations

from ..config.search import SEARCH_PLACEMENTS
from .base import Command, at_option, json_option, note, print_result, scenario, scenario_options, source_option


def arguments(p) -> None:
    scenario_options(p)
    source_option(p, "eq15")
    at_option(p)
    p.add_argument("--csv", metavar="FILE", help="write the full table to FILE (one row a combination)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--slow", action="store_true", help="the straightforward per-combination loop (reference)")
    p.add_argument("--placement", choices=SEARCH_PLACEMENTS,
                   help=f"override search.placement: one of {', '.join(SEARCH_PLACEMENTS)} (robust: Tits-Yang, "
                        "the report's)")
    p.add_argument("--workers", type=int, default=None, help="processes for the fast search (default: all cores)")
    p.add_argument("--allow-large", action="store_true",
                   help="run a grid of more than 1,000,000 combinations (refused otherwise)")
    json_option(p)


def run(args) -> int:
    from ..experiments.parallel import check_workers
    from ..experiments.sections import check_sections
    from ..fileio import check_output_file
    from ..model.linearize import linear_model
    from ..report.text import search_text, used
    from ..search import search

    workers, said = check_workers(args.workers)
    note(said)
    if args.csv:
        check_output_file(args.csv, "--csv")
    cfg = scenario(args)
    check_sections(cfg, "search")
    if args.placement:
        cfg.search.placement = args.placement
    model = linear_model(cfg, args.source, args.at)
    res = search(model, cfg.search, args.csv, progress=not (args.no_progress or args.json), fast=not args.slow,
                 workers=workers, allow_large=args.allow_large)
    payload = {**res.payload(), **used(args.source, model.at, "linear")}
    return print_result(args, payload, lambda: search_text(payload, message=res.message, csv=args.csv))


COMMAND = Command(name="search", help="the report's alpha search over the pole pattern", arguments=arguments, run=run)

"""``arm-drake model``: the linear model, its operating point and its analysis (prints only)."""

from __future__ import annotations

from ..config.constants import SOURCES
from ..errors import ConfigError
from .base import Command, at_option, json_option, print_result, scenario, scenario_options, source_option


def arguments(p) -> None:
    scenario_options(p)
    source_option(p)
    at_option(p)
    json_option(p, "print one JSON object")
    p.add_argument("--versus", choices=SOURCES, help="compare the dynamic blocks with another source")
    p.add_argument("--markdown", action="store_true", help="with --versus: a Markdown table")


def run(args) -> int:
    from ..design.analysis import analyze
    from ..model.linearize import linear_model
    from ..report.tables import format_table, model_payload, model_text, versus_rows

    if args.markdown and not args.versus:
        raise ConfigError("--markdown: formats the --versus table; expected --versus SOURCE with it")
    cfg = scenario(args)
    m = linear_model(cfg, args.source, args.at)
    if args.versus:
        rows = versus_rows(m, linear_model(cfg, args.versus, args.at))
        payload = {"a": args.source, "b": args.versus, "at": args.at,
                   "rows": [{"quantity": r[0], "a": r[1], "b": r[2], "b_minus_a": r[3]} for r in rows]}
        return print_result(args, payload, lambda: format_table(["quantity", args.source, args.versus, "difference"],
                                                                rows, markdown=args.markdown))
    an = analyze(m.A, m.B, m.C)
    return print_result(args, model_payload(m, an), lambda: model_text(m, an))


COMMAND = Command(name="model", help="print the linear model, its operating point and analysis", arguments=arguments,
                  run=run)

"""The ``arm-drake`` command line."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from .analysis import analyze
from .errors import ConfigError, DesignError, ModelError
from .linearize import POINTS, SOURCES, linear_model
from .parameters import load_config
from .reporting import format_table, model_payload, model_text, to_json, versus_rows


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", metavar="FILE", help="YAML configuration merged over the default (Eq14)")


def _source(p: argparse.ArgumentParser, default: str = "drake") -> None:
    p.add_argument("--source", choices=SOURCES, default=default, help=f"linear model to use (default {default})")


def cmd_model(args) -> int:
    cfg = load_config(args.config)
    m = linear_model(cfg, args.source, args.at)
    an = analyze(m.A, m.B, m.C)
    if args.versus:
        other = linear_model(cfg, args.versus, args.at)
        rows = versus_rows(m, other)
        if args.json:
            print(to_json({"a": args.source, "b": args.versus, "at": args.at,
                           "rows": [{"quantity": r[0], "a": r[1], "b": r[2], "b_minus_a": r[3]} for r in rows]}))
        else:
            print(format_table(["quantity", args.source, args.versus, "difference"], rows, markdown=args.markdown))
        return 0
    if args.json:
        print(to_json(model_payload(m, an)))
    else:
        print(model_text(m, an))
    return 0


def cmd_reproduce(args) -> int:
    from .reproduce import reproduce

    reproduce(args.config, Path(args.out), progress=not args.quiet)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="arm-drake",
        description="Model, linearize and control a geared 3-DOF planar arm with Drake.",
    )
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("model", help="print the linear model, its operating point and analysis")
    _common(p)
    _source(p)
    p.add_argument("--at", choices=POINTS, default="report",
                   help="report: configured point and torques (tau=0, not an equilibrium); "
                        "equilibrium: same q0 with u0 = g(q0)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--versus", choices=SOURCES, help="compare the dynamic blocks with another source")
    p.add_argument("--markdown", action="store_true", help="with --versus: a Markdown table")
    p.set_defaults(func=cmd_model)

    p = sub.add_parser("reproduce", help="reproduce the report into a folder (report.md, results.json)")
    _common(p)
    p.add_argument("--out", default="arm_drake_report", help="output folder (default ./arm_drake_report)")
    p.add_argument("--quiet", action="store_true", help="no progress output")
    p.set_defaults(func=cmd_reproduce)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ConfigError, ModelError, DesignError) as exc:
        print(f"arm-drake: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

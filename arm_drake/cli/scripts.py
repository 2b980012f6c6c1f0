"""What a script in ``diagrams/`` shares with the command line: its parser, its scenario and its exit."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import ArmDrakeError
from .app import exit_status
from .base import OneLineParser, scenario, scenario_options


def script_parser(doc: str) -> argparse.ArgumentParser:
    """The argument parser of a script in ``diagrams/``: ``--out`` and the scenario options.

    Parameters
    ----------
    doc : str
        The script's docstring; its first line is the description, the rest the epilog.

    Returns
    -------
    argparse.ArgumentParser
        With ``--out DIR`` (default ``./out``), ``--config``, ``--scenario``,
        ``--set``; :func:`scenario_of` turns its result into a Scenario.

    Examples
    --------
    >>> import arm_drake as ad
    >>> args = ad.script_parser("A script.").parse_args(["--out", "here", "--scenario", "Lqr"])
    >>> args.out, ad.scenario_of(args).name
    ('here', 'Lqr')
    """
    first, _, rest = (doc or "").strip().partition("\n")
    parser = OneLineParser(description=first, epilog=rest.strip() or None,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default="out", metavar="DIR", help="output folder (default ./out)")
    scenario_options(parser)
    return parser


def scenario_of(args):
    """The scenario a :func:`script_parser` (or CLI) result names: ``--config``, ``--scenario``, ``--set``."""
    return scenario(args)


def run_script(main) -> None:
    """Run a script's ``main()`` the way the CLI runs a command, then exit.

    An :class:`~arm_drake.errors.ArmDrakeError` is one line on stderr and exit
    status 2; Ctrl-C is one line and 130 (as the command line ends, by
    :func:`~arm_drake.cli.app.exit_status`); otherwise ``main()``'s return value
    (0 by default) is the exit status.
    """
    prog = Path(sys.argv[0]).name
    try:
        status = int(main() or 0)
    except (ArmDrakeError, KeyboardInterrupt, OSError) as exc:
        status = exit_status(exc, prog)
        if status is None:
            raise
    sys.exit(status)


__all__ = ["run_script", "scenario_of", "script_parser"]

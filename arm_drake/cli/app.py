"""The ``arm-drake`` parser, built from the registered commands, and ``main``: every error one line."""

from __future__ import annotations

import signal
import sys

from ..errors import STOP, ArmDrakeError
from .base import OneLineParser, Terminated, on_sigint, on_sigterm, scenario


def build_parser(commands) -> OneLineParser:
    """The parser of ``commands`` (:class:`~arm_drake.cli.base.Command`), each a subcommand."""
    from .. import __version__

    parser = OneLineParser(prog="arm-drake",
                           description="Model, linearize and control a geared 3-DOF planar arm with Drake.")
    parser.add_argument("--version", action="version", version=f"arm-drake {__version__}")
    parser.add_argument("--plugin", metavar="MODULE", action="append", default=[],
                        help="import MODULE first: its controller kinds, parts and experiments are then known to "
                             "every command (repeatable; installed packages' entry points of the group "
                             "arm_drake.plugins load too)")
    sub = parser.add_subparsers(dest="command", required=True)
    for command in commands:
        p = sub.add_parser(command.name, help=command.help)
        command.arguments(p)
        p.set_defaults(func=command.run)
    return parser


def _silence_stdout() -> None:
    """Point stdout at /dev/null: what is still buffered for it cannot fail again at exit."""
    import os

    os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())


def exit_status(exc: BaseException, prog: str) -> int | None:
    """What ``prog`` says of ``exc`` on stderr (one line) and the exit status it ends with; None for an exception
    that is not the user's to see in one line (a bug: its traceback).

    0 for a reader that went away (``| head``), 2 for a domain error or a stdout that refused its bytes, 130
    interrupted (SIGINT, Ctrl-C), 143 terminated (SIGTERM). The command line and the scripts in ``diagrams/``
    (:func:`~arm_drake.cli.scripts.run_script`) end the same way.
    """
    import errno

    if isinstance(exc, ArmDrakeError):
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    if isinstance(exc, Terminated):
        print(f"{prog}: terminated (SIGTERM); earlier outputs are unchanged", file=sys.stderr)
        return 143
    if isinstance(exc, KeyboardInterrupt):
        print(f"{prog}: interrupted; earlier outputs are unchanged", file=sys.stderr)
        return 130
    if isinstance(exc, BrokenPipeError):
        # the reader went away: nothing more to say, and nothing to say it to
        _silence_stdout()
        return 0
    if isinstance(exc, OSError) and exc.errno in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EIO):
        # stdout refused its bytes (``> /dev/full``, a full disk behind a redirection); files go through
        # fileio, whose errors are OutputErrors above
        _silence_stdout()
        print(f"{prog}: error: stdout: cannot write the output ({exc.strerror}); expected room for it on the "
              "disk it is redirected to", file=sys.stderr)
        return 2
    return None


def load_plugins(modules) -> None:
    """The user's kinds, parts and experiments: ``--plugin`` modules and the installed entry points (only where
    there are any, so a plain run imports no Drake system for them)."""
    from importlib.metadata import entry_points

    from ..config.design import PLUGIN_GROUP

    if modules or entry_points(group=PLUGIN_GROUP):
        from ..systems.kinds import load_plugins as load

        load(modules)


def plugins_of(argv) -> list[str]:
    """The ``--plugin`` modules ``argv`` names (read before the parser is built: a plugin may add a command)."""
    import argparse

    pre = argparse.ArgumentParser(add_help=False, allow_abbrev=False)
    pre.add_argument("--plugin", action="append", default=[])
    return pre.parse_known_args(argv)[0].plugin


def main(commands, argv: list[str] | None = None) -> int:
    """Run one of ``commands()``; every error a user can provoke is one line on stderr.

    Exit status: 0 done, 2 a domain error (bad input, a design or simulation
    that cannot be done), 130 interrupted (SIGINT, Ctrl-C), 143 terminated
    (SIGTERM). Interrupted runs leave earlier output files as they were.
    """
    import logging

    # the library's notes (a long search's estimate) go to stderr, one line each
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("arm-drake: %(message)s"))
    root = logging.getLogger("arm_drake")
    root.addHandler(handler)
    root.setLevel(logging.INFO)
    previous = signal.signal(signal.SIGTERM, on_sigterm)
    # Python's own SIGINT handler, unless the shell that started us ignores SIGINT (a background job)
    previous_int = (signal.signal(signal.SIGINT, on_sigint)
                    if signal.getsignal(signal.SIGINT) is signal.default_int_handler else None)
    STOP["asked"] = None
    try:
        # the plugins first: their kinds, parts, experiments and commands are then known to the parser
        load_plugins(plugins_of(sys.argv[1:] if argv is None else argv))
        args = build_parser(commands()).parse_args(argv)
        if hasattr(args, "set"):  # a command of a scenario: refused here if bad, before the command's imports
            scenario(args)
        status = int(args.func(args) or 0)
        sys.stdout.flush()  # a refused write of the output surfaces here, inside the one-line handling
        return status
    except (ArmDrakeError, KeyboardInterrupt, OSError) as exc:
        status = exit_status(exc, "arm-drake")
        if status is None:
            raise
        return status
    finally:
        signal.signal(signal.SIGTERM, previous)
        if previous_int is not None:
            signal.signal(signal.SIGINT, previous_int)
        STOP["asked"] = None
        root.removeHandler(handler)


__all__ = ["build_parser", "exit_status", "load_plugins", "main", "plugins_of"]

"""What every command shares: the one-line parser, the signals, the command registry and the options.

Only ``argparse`` and the light registries are imported here, so ``arm-drake --help`` costs little more than
Python; each command imports what it needs when it runs.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass
from typing import Callable

from ..config.constants import PLANTS, POINTS, SOURCES
from ..errors import STOP, ConfigError


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread so every cleanup runs as for Ctrl-C."""


def on_sigterm(signum, frame):
    """SIGTERM's handler: :class:`Terminated`, kept in ``STOP`` should a library swallow the first."""
    STOP["asked"] = Terminated  # raised again should a library swallow the first (errors.raise_if_stopped)
    raise Terminated()


def on_sigint(signum, frame):
    """SIGINT's handler: ``KeyboardInterrupt``, kept in ``STOP`` as SIGTERM's is."""
    STOP["asked"] = KeyboardInterrupt
    raise KeyboardInterrupt()


class OneLineParser(argparse.ArgumentParser):
    """argparse whose refusals are one line, as every other refusal of arm-drake is: the error, what was
    expected where argparse knows it, and where the usage is (status 2)."""

    def error(self, message):
        hint = ""
        if "invalid int value" in message:
            hint = "; expected a whole number"
        elif "invalid float value" in message:
            hint = "; expected a number"
        self.exit(2, f"{self.prog}: error: {message}{hint} (see {self.prog} --help)\n")


@dataclass(frozen=True, kw_only=True)
class Command:
    """One ``arm-drake`` command: its module defines it, :data:`~arm_drake.cli.BUILTIN` lists it (or a plugin registers it).

    Attributes
    ----------
    name : str
    help : str
        One line for ``arm-drake --help``.
    arguments : callable
        ``arguments(parser)`` adds the command's options (the shared ones from this module).
    run : callable
        ``run(args) -> int``: the exit status.
    writes : tuple of str
        The files ``--out DIR`` writes, ``DIR`` standing for the folder and ``<name>`` for a name (a remark in
        parentheses after a path: ``(with graphviz)``); its help lists them (:func:`out_option`), and a test
        runs the command and compares.
    """

    name: str
    help: str
    arguments: Callable
    run: Callable
    writes: tuple = ()


def scenario(args):
    """The scenario of ``--config``, ``--scenario`` and ``--set``, loaded once (``main`` loads it before the
    command, so a bad configuration is refused before anything heavy is imported)."""
    if getattr(args, "loaded_scenario", None) is None:
        from ..config.load import load_scenario

        args.loaded_scenario = load_scenario(args.config, args.scenario, args.set)
    return args.loaded_scenario


def scenario_options(p: argparse.ArgumentParser) -> None:
    """``--config``, ``--scenario``, ``--set``: the scenario every command of one reads."""
    p.add_argument("--config", metavar="FILE",
                   help="YAML scenario merged over the defaults (with --scenario: a file of named scenarios)")
    p.add_argument("--scenario", metavar="NAME",
                   help="a named scenario of --config, or of the packaged scenarios.yaml")
    p.add_argument("--set", metavar="YAML", action="append",
                   help="YAML merged last, e.g. --set 'arm: {gravity: 1.62}' (repeatable)")


#: Why each command's default model source is what it is (the defaults differ between commands).
SOURCE_WHY = {"eq15": "the report's printed model, which the report's own search and Fig5 used",
              "drake": "Drake's linearization of the URDF, the corrected model"}

#: ``--at``'s help where the report's point is the default.
AT_REPORT = ("report: the configured point and torques (tau = 0, not an equilibrium, default); "
             "equilibrium: the same q0 with u0 = g(q0)")


def source_option(p: argparse.ArgumentParser, default: str = "drake") -> None:
    """``--source``: the linear model."""
    p.add_argument("--source", choices=SOURCES, default=default,
                   help=f"linear model to use (default {default}: {SOURCE_WHY[default]})")


def at_option(p: argparse.ArgumentParser, default: str | None = "report", help: str = AT_REPORT) -> None:
    """``--at``: the operating point of the linear model."""
    p.add_argument("--at", choices=POINTS, default=default, help=help)


def plant_option(p: argparse.ArgumentParser, default: str, help: str) -> None:
    """``--plant``: the plant the loops run on."""
    p.add_argument("--plant", choices=PLANTS, default=default, help=help)


def json_option(p: argparse.ArgumentParser, help: str = "print one JSON object instead of the tables") -> None:
    """``--json``."""
    p.add_argument("--json", action="store_true", help=help)


def out_option(p: argparse.ArgumentParser, writes: tuple, *, lead: str = "write", note: str = "", **kw) -> None:
    """``--out DIR``, its help saying what it writes where: ``lead``, the paths of ``writes`` (the command's
    :attr:`Command.writes`), then ``note``."""
    p.add_argument("--out", metavar="DIR", help=f"{lead} " + ", ".join(writes) + (f"; {note}" if note else ""), **kw)


def workers_option(p: argparse.ArgumentParser, help: str = "local processes (default: all cores)") -> None:
    """``--workers N``."""
    p.add_argument("--workers", type=int, default=None, help=help)


def scheduler_option(p: argparse.ArgumentParser, what: str) -> None:
    """``--scheduler ADDRESS``: a Dask scheduler to run ``what`` on."""
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help=f"a Dask scheduler (tcp://host:8786) to run {what} on (pip install 'arm_drake[distributed]')")


def check_figures() -> None:
    """Before any work of a command that writes figures: Matplotlib must import (it refuses an invalid
    ``MPLBACKEND`` at import, which would otherwise fail after the work). The figures themselves need no
    backend (they are written to files without pyplot)."""
    import os

    try:
        import matplotlib  # noqa: F401
    except ValueError:
        raise ConfigError(f"MPLBACKEND: {os.environ.get('MPLBACKEND')!r} is not a Matplotlib backend; expected a "
                          "valid one such as Agg, or MPLBACKEND unset (figures are written to files)") from None


def print_json(payload) -> None:
    """One JSON object on stdout."""
    from ..report.tables import to_json

    print(to_json(payload))


def print_result(args, payload, text: Callable[[], str]) -> int:
    """What a command prints: with ``--json`` its ``payload`` as one JSON object, else ``text()`` (rendered only
    then, in the report layer); the exit status 0."""
    if args.json:
        print_json(payload)
    else:
        print(text())
    return 0


def note(text: str | None) -> None:
    """A note of the library's on stderr, one line (a capped --workers, say)."""
    if text:
        print(f"arm-drake: {text}", file=sys.stderr)


def executor_options(args):
    """Check ``--scheduler`` and ``--workers``: (a Dask executor context whose scheduler answered, or None;
    the local workers; a note on them). Before any work: a bad or silent scheduler costs only its probe."""
    from ..experiments.parallel import DaskExecutor, check_workers

    if args.scheduler is not None and not args.scheduler.strip():
        raise ConfigError("--scheduler: expected a Dask scheduler address (tcp://host:8786), got an empty one")
    if args.scheduler and args.workers is not None:
        raise ConfigError("--workers: the Dask scheduler's workers do the work; expected --workers or --scheduler")
    workers, said = check_workers(args.workers)
    dask = None
    if args.scheduler:
        dask = DaskExecutor(args.scheduler)
        dask.check()
    return dask, workers, said


def executor_context(args):
    """The executor ``--scheduler`` or ``--workers`` ask for, as a context manager: a Dask client, a process
    pool, or inline for one worker."""
    from ..experiments.parallel import default_executor

    dask, workers, said = executor_options(args)
    note(said)
    return dask if dask is not None else default_executor(workers)


__all__ = ["AT_REPORT", "Command", "OneLineParser", "SOURCE_WHY", "Terminated", "at_option", "check_figures",
           "executor_context", "executor_options", "json_option", "note", "on_sigint", "on_sigterm", "out_option",
           "plant_option", "print_json", "print_result", "scenario", "scenario_options", "scheduler_option", "source_option",
           "workers_option"]

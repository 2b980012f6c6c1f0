"""The ``arm-drake`` command line: one module a command, each defining its :class:`~.base.Command`, and one
registration, a line of :data:`COMMANDS`.

Only ``argparse`` and the light registries are imported at start-up; each command imports what it needs when
it runs, so ``arm-drake --help`` costs little more than Python.
"""

from __future__ import annotations

from . import animate, compare, experiment, identification, model, reproduce, robustness, scenarios, search, simulate
from .base import Command, Terminated
from .app import build_parser as _build
from .app import main as _main
from .scripts import run_script, scenario_of, script_parser

#: The commands, in the order ``arm-drake --help`` lists them.
COMMANDS = (model.COMMAND, search.COMMAND, simulate.COMMAND, compare.COMMAND, reproduce.COMMAND, experiment.COMMAND,
            robustness.COMMAND, animate.COMMAND, identification.EXCITE, identification.IDENTIFY, scenarios.COMMAND)


def build_parser():
    """The ``arm-drake`` parser of :data:`COMMANDS`."""
    return _build(COMMANDS)


def main(argv: list[str] | None = None) -> int:
    """Run one command; every error a user can provoke is one line on stderr (see :func:`.app.main`)."""
    return _main(COMMANDS, argv)


__all__ = ["COMMANDS", "Command", "Terminated", "build_parser", "main", "run_script", "scenario_of", "script_parser"]

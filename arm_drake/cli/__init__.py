"""The ``arm-drake`` command line: one module a command, each defining its :class:`~.base.Command`, and one
registration, a line of :data:`BUILTIN` (or :func:`register_command` from a ``--plugin`` module).

Only ``argparse`` and the light registries are imported at start-up; each command imports what it needs when
it runs, so ``arm-drake --help`` costs little more than Python.
"""

from __future__ import annotations

from ..errors import ConfigError
from . import animate, compare, experiment, identification, model, reproduce, robustness, scenarios, search, simulate
from .app import build_parser as _build
from .app import main as _main
from .base import Command, Terminated
from .scripts import run_script, scenario_of, script_parser

#: The built-in commands, in the order ``arm-drake --help`` lists them.
BUILTIN = (model.COMMAND, search.COMMAND, simulate.COMMAND, compare.COMMAND, reproduce.COMMAND, experiment.COMMAND,
           robustness.COMMAND, animate.COMMAND, identification.EXCITE, identification.IDENTIFY, scenarios.COMMAND)
_COMMANDS = list(BUILTIN)


def register_command(command: Command) -> Command:
    """Add ``command`` to ``arm-drake`` (a ``--plugin`` module's, say: plugins load before the arguments are
    parsed); ``--help`` lists it after the built-in ones.

    Raises
    ------
    ConfigError
        For an object that is not a :class:`~arm_drake.cli.base.Command`, or a name already taken.
    """
    if not isinstance(command, Command):
        raise ConfigError(f"command: expected a Command, got {type(command).__name__}")
    if any(c.name == command.name for c in _COMMANDS):
        raise ConfigError(f"command.name: {command.name!r} is a command already; expected a new name")
    _COMMANDS.append(command)
    return command


def unregister_command(name: str) -> None:
    """Remove a command of the user's (a test's, say); the built-in ones stay.

    Raises
    ------
    ConfigError
        For a built-in command.
    """
    if any(c.name == name for c in BUILTIN):
        raise ConfigError(f"command: {name!r} is built in; expected a command registered by you")
    _COMMANDS[:] = [c for c in _COMMANDS if c.name != name]


def commands() -> tuple:
    """The commands: the built-in ones, then the registered ones."""
    return tuple(_COMMANDS)


def build_parser():
    """The ``arm-drake`` parser of :func:`commands`."""
    return _build(commands())


def main(argv: list[str] | None = None) -> int:
    """Run one command; every error a user can provoke is one line on stderr (see :func:`.app.main`)."""
    return _main(commands, argv)


__all__ = ["BUILTIN", "Command", "Terminated", "build_parser", "commands", "main", "register_command", "run_script",
           "scenario_of", "script_parser", "unregister_command"]

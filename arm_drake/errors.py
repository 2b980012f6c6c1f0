"""Domain exceptions of arm_drake: one family.

Every exception a user can provoke is an :class:`ArmDrakeError`; each kind also
subclasses the matching built-in, so callers can catch either the precise error
or the built-in family (``except ValueError``).  The CLI turns any of them into
a one-line message and exit status 2.
"""


class ArmDrakeError(Exception):
    """Base of every arm_drake error."""


class ConfigError(ArmDrakeError, ValueError):
    """A configuration value is missing, of the wrong type or non-physical.

    The message always starts with the offending field's dotted path and says
    what was expected.
    """


class ArgumentError(ArmDrakeError, ValueError, TypeError):
    """An argument of a public function is not what the function expects (a ``None``, a shape, a sign).

    The message starts with the function (and the argument, where it is known: ``run_step(t_final)``)
    and says what was expected. Raised by the functions' own checks and by the API's boundary
    (:mod:`arm_drake.boundary`), which also turns Drake's assertions into it.
    """


class ModelError(ArmDrakeError, ValueError):
    """A model cannot be built or linearized as asked."""


class DesignError(ArmDrakeError, ValueError):
    """A controller or observer cannot be designed from the given data."""


class SimulationError(ArmDrakeError, RuntimeError):
    """A simulation cannot be run or its result is not a result (diverged, not finite)."""


class OutputError(ArmDrakeError, OSError):
    """An output cannot be written where it was asked (a full disk, a path in the way).

    Whatever was there before is left as it was.
    """


def one_line(exc: BaseException) -> str:
    """A library's message on one line (Drake's span several), for a domain error that wraps it."""
    return " ".join(str(exc).split()) or type(exc).__name__


#: A stop a signal asked for: the exception the CLI's handler raised (KeyboardInterrupt for SIGINT, its
#: subclass for SIGTERM), or None. A library may swallow that exception (a pybind11 overload that catches a
#: failed conversion and tries the next one clears whatever was raised), so long loops call
#: :func:`raise_if_stopped` and the stop is raised again within a step.
STOP: dict = {"asked": None}


def raise_if_stopped() -> None:
    """Raise the stop a signal asked for (:data:`STOP`), if any."""
    asked = STOP["asked"]
    if asked is not None:
        raise asked()

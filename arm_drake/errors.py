"""Domain exceptions of arm_drake.

Each subclasses a built-in so callers can catch either the precise error or the
built-in family (``except ValueError``).
"""


class ConfigError(ValueError):
    """A configuration value is missing, of the wrong type or non-physical.

    The message always names the offending field (dotted path) and what was
    expected.
    """


class ModelError(ValueError):
    """A model cannot be built or linearized as asked."""


class DesignError(ValueError):
    """A controller or observer cannot be designed from the given data."""

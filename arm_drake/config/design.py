"""The ``design`` section: the controller (a tagged union of the registered kinds' schemas) and the observer
(``!Luenberger`` or ``!Kalman``), with their validation and the registration of a kind's schema.
"""

import dataclasses
from dataclasses import dataclass, field
from typing import Optional, Union

from ..errors import ConfigError, one_line
from .checks import check_list, check_positive
from .constants import NUM_JOINTS
from .controllers import BUILTIN_SCHEMAS, CONTROLLER_SCHEMAS, PolePlacement, controller_kind_name
from .remedies import DisturbanceObserver, FrictionCompensation


#: Controller kinds, a tagged union in YAML (``controller: !Lqr {}``) of the registered schemas: the built-in
#: ones (:data:`~arm_drake.config.controllers.BUILTIN_SCHEMAS`, known here statically) and the users' kinds,
#: which register their schemas with themselves (``arm_drake.systems.kinds.register_controller_kind``);
#: :func:`load_registered_kinds` brings the installed plugins in when a scenario names a tag of none of them.
Controller = PolePlacement


@dataclass
class Luenberger:
    """The report's observer: poles at ``factor`` x the controller poles.

    Attributes
    ----------
    factor : float
        > 0 (the report's 5).
    """

    factor: float = 5.0

    def validate(self, path: str) -> None:
        """Check the factor; ConfigError naming ``path.factor``."""
        check_positive(self.factor, f"{path}.factor", "a factor")


@dataclass
class Kalman:
    """Drake's ``SteadyStateKalmanFilter`` gain, with the scenario's ``noise`` intensities.

    W = B diag(noise.process_intensity) B^T (the torque noise enters through B),
    V = diag(noise.measurement_intensity); the filter runs as a Luenberger
    observer with that gain.  No fields of its own: the noise the experiment
    injects is the noise the filter is designed for.
    """

    def validate(self, path: str) -> None:
        """Nothing of its own (``noise`` is checked with the scenario)."""


#: Observer kinds, a tagged union (untagged means ``!Luenberger``).
Observer = Union[Luenberger, Kalman]


@dataclass(kw_only=True)
class Design:
    """Controller and observer design.

    Attributes
    ----------
    controller : a registered controller kind
        ``!PolePlacement`` (default), ``!Lqr``, ``!Decoupling``, ``!Integral``,
        or one registered by a user (see :data:`CONTROLLER_SCHEMAS`).
    observer : Luenberger or Kalman
    estimation_error : list of 6 float
        x_hat(0) - x(0) of the Fig5 variant [rad, rad/s].
    friction_compensation : FrictionCompensation, optional
        A friction feedforward added to the kind's command (null: none).
    disturbance_observer : DisturbanceObserver, optional
        An observer of a lumped input disturbance that the law cancels; the law then acts on its estimate
        (null: none).
    alpha, observer_factor, allow_unstable : optional
        The flat keys of earlier configuration files; :func:`normalize` folds
        them into ``controller`` and ``observer`` and clears them.
    """

    controller: Controller = field(default_factory=PolePlacement)
    observer: Observer = field(default_factory=Luenberger)
    estimation_error: list[float] = field(default_factory=lambda: [0.05, 0.05, 0.05, 0.0, 0.0, 0.0])
    friction_compensation: Optional[FrictionCompensation] = None
    disturbance_observer: Optional[DisturbanceObserver] = None
    alpha: Optional[list[float]] = None
    observer_factor: Optional[float] = None
    allow_unstable: Optional[bool] = None

    @property
    def pole_placement(self) -> PolePlacement:
        """The controller when it is a :class:`PolePlacement` (the report's search and Fig5 need one).

        Raises
        ------
        ConfigError
            For another controller kind.
        """
        if not isinstance(self.controller, PolePlacement):
            raise ConfigError(
                f"design.controller: expected !PolePlacement for the report's pole pattern, "
                f"got !{type(self.controller).__name__}"
            )
        return self.controller


def register_controller_schema(name: str, schema: type) -> None:
    """Make ``schema`` (a dataclass with ``validate(self, path)``) the controller kind ``name``.

    Its YAML tag is its class name; the :data:`Controller` union and the
    ``Design.controller`` field's type follow, so ``yaml_load_typed`` and the
    loader's schema walk accept it.  Registering a name again replaces its schema.

    Raises
    ------
    TypeError
        ``schema`` is not a dataclass with a ``validate`` method (a caller's bug).
    """
    if not (dataclasses.is_dataclass(schema) and callable(getattr(schema, "validate", None))):
        raise TypeError(f"{name}: a controller schema is a dataclass with validate(self, path)")
    for other, cls in CONTROLLER_SCHEMAS.items():
        if other != name and cls.__name__ == schema.__name__:
            raise TypeError(f"{name}: the tag !{schema.__name__} is already kind {other!r}")
    CONTROLLER_SCHEMAS[name] = schema
    _controller_union_changed()


def unregister_controller_schema(name: str) -> None:
    """Remove the kind ``name`` (a test's kind, say); the built-in ones stay available to re-register."""
    CONTROLLER_SCHEMAS.pop(name, None)
    _controller_union_changed()


def _controller_union_changed() -> None:
    global Controller
    schemas = tuple(CONTROLLER_SCHEMAS.values())
    Controller = Union[schemas] if len(schemas) > 1 else schemas[0]
    # yaml_load_typed reads dataclasses.fields(); the loader's walk reads the annotations
    Design.__dataclass_fields__["controller"].type = Controller
    Design.__annotations__["controller"] = Controller


#: The entry-point group of users' plugins: each entry is a module that registers kinds when imported, or a
#: ``ControllerKind``.
PLUGIN_GROUP = "arm_drake.plugins"
_loaded_plugins = False


def load_registered_kinds() -> None:
    """Import the installed plugins of :data:`PLUGIN_GROUP` once per process, so their kinds' schemas are
    registered before a scenario's tags are read.

    The loader calls this only for a tag that no registered kind has: the built-in kinds are known
    statically, so a scenario of theirs loads without scanning the installed packages or importing a
    plugin (which may import Drake). A plugin that is a ``ControllerKind`` object (not a module) has its
    schema registered here and the rest when the systems layer loads it. A plugin that fails to load is left
    to the command line, which says so in one line (``arm-drake``), so reading a scenario never fails on
    someone else's package.
    """
    global _loaded_plugins
    if _loaded_plugins:
        return
    _loaded_plugins = True
    import types
    from importlib.metadata import entry_points

    for ep in entry_points(group=PLUGIN_GROUP):
        try:
            obj = ep.load()
        except Exception:  # noqa: BLE001 - reported by the command line's own plugin loading
            continue
        if not isinstance(obj, types.ModuleType) and hasattr(obj, "schema") and hasattr(obj, "name"):
            if obj.name not in CONTROLLER_SCHEMAS:
                register_controller_schema(obj.name, obj.schema)


def known_tags() -> set:
    """The YAML tags a scenario may use today: the registered controller kinds' and the observers'."""
    return {cls.__name__ for cls in CONTROLLER_SCHEMAS.values()} | {Luenberger.__name__, Kalman.__name__}


for _name, _schema in BUILTIN_SCHEMAS.items():  # every scenario's kinds, before any plugin's
    register_controller_schema(_name, _schema)


def validate_design(d: Design) -> None:
    """Check the ``design`` section: a registered controller kind checking its own values, an observer."""
    controller_kind_name(d.controller)  # a kind that is registered ...
    try:
        d.controller.validate("design.controller")  # ... checks its own values
    except ConfigError:
        raise
    except Exception as exc:  # noqa: BLE001 - a user's kind: its bug is one line naming it, not a traceback
        raise ConfigError(f"design.controller: its validate raised {type(exc).__name__} ({one_line(exc)}); "
                          "expected a ConfigError naming the field") from None
    if type(d.observer) not in (Luenberger, Kalman):
        raise ConfigError(f"design.observer: unknown kind {type(d.observer).__name__}; "
                          "expected !Luenberger or !Kalman")
    d.observer.validate("design.observer")
    check_list(d.estimation_error, 2 * NUM_JOINTS, "design.estimation_error", "numbers (x_hat(0) - x(0))")
    if d.friction_compensation is not None:
        d.friction_compensation.validate("design.friction_compensation")
    if d.disturbance_observer is not None:
        d.disturbance_observer.validate("design.disturbance_observer")

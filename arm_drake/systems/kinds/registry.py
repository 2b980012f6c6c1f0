"""The registry of controller kinds: one :class:`ControllerKind` per kind, everything about it in one place.

A kind declares its schema (a config dataclass with ``validate(path)``; its YAML
tag is the class name), its design function, the controller it runs as (a
``Make...Controller`` with the standard ports: inputs ``reference`` [rad] and
``estimated_state`` [rad, rad/s], output ``actuation`` [N m]) and what it adds to an
experiment's JSON.  :func:`design_controller`, the experiments, the sweep and
the CLI take the kinds from here; nothing else tells them apart.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Callable

from ...boundary import instance, positive
from ...config import register_controller_schema, unregister_controller_schema
from ...config.design import PLUGIN_GROUP
from ...config.schema import Design, Scenario
from ...design.controller import Compensator, observer_gain
from ...design.discrete import discrete_design
from ...design.placement import StateFeedbackDesign
from ...errors import ArmDrakeError, ConfigError, DesignError, ModelError, one_line
from ...model.linearize import LinearModel
from ..controllers import MakeStateFeedbackController


def affine_state_feedback(design, *, C, x0, u0, torque_limits=None):
    """The report's controller u = u0 + G r - K (x - x0) (:func:`MakeStateFeedbackController`) for any design.

    The default ``make_controller`` of a kind; ``C`` and ``torque_limits`` are
    not needed by it (the loop limits the torque after it).
    """
    return MakeStateFeedbackController(design, x0, u0)


def replace_alpha(spec, alpha):
    """``spec`` with its pole pattern ``alpha`` replaced (the default ``with_alpha`` of a kind).

    Raises
    ------
    DesignError
        When the kind has no ``alpha`` field.
    """
    if "alpha" not in {f.name for f in dataclasses.fields(spec)}:
        raise DesignError(f"alpha: applies to a kind with a pole pattern "
                          f"({', '.join('!' + k.schema.__name__ for k in _KINDS.values() if _has_alpha(k))}); "
                          f"the scenario's is !{type(spec).__name__}")
    return dataclasses.replace(spec, alpha=[float(a) for a in alpha])


def _has_alpha(kind) -> bool:
    return "alpha" in {f.name for f in dataclasses.fields(kind.schema)}


@dataclass(frozen=True, kw_only=True)
class ControllerKind:
    """Everything about one controller kind.

    Attributes
    ----------
    name : str
        ``pole_placement``: the ``kind`` in JSON, an entry of ``robustness.designs``.
    schema : type
        Its configuration: a dataclass with ``validate(self, path)`` raising a
        ``ConfigError`` that names ``path.field``; the YAML tag is its class name.
    design : callable
        ``design(model, spec) -> StateFeedbackDesign``: K, G (and Ki) on the
        linear model, deviation coordinates; raises ``DesignError``.
    make_controller : callable
        ``make_controller(design, *, C, x0, u0, torque_limits=None) -> Diagram``
        with inputs ``reference``, ``estimated_state`` and output ``actuation`` (absolute torque
        about the operating point x0, u0).  Default: the report's affine law.
    affine : bool
        The controller is exactly ``u = u0 + G r - K (x - x0)`` with no state of
        its own, so a simulation computes u from the sampled states in one
        product (otherwise it evaluates the diagram's ``actuation`` port per sample).
    entries : callable, optional
        ``entries(model, spec, design) -> dict``: what the kind adds to a
        design's JSON (its weights, its Riccati residual, ...).
    with_alpha : callable
        ``with_alpha(spec, alpha) -> spec``: the spec with another pole pattern
        (``--alpha``); the default replaces an ``alpha`` field or refuses.
    needs_arm : bool
        ``make_controller`` also takes ``arm=`` (the arm's parameters: a
        controller with a model of the arm's dynamics, computed torque).
    needs_trajectory : bool
        ``make_controller`` also takes ``trajectory=`` (the loop's q_d(t), a
        ``PiecewisePolynomial``, or None for a constant reference): a
        controller designed along the motion (time-varying LQR).
    continuous_state : bool
        The controller has a continuous state of its own that its torque
        depends on (integral action's integrator): it cannot be sampled by
        :func:`~arm_drake.systems.sampled.MakeSampledController`.
    accepts_estimate : bool
        The law may act on a state estimate (a Luenberger or Kalman observer
        designed on the linear model at the operating point). False for a law
        that cancels the arm's nonlinear dynamics over large motions (computed
        torque), where that observer's model does not hold: the combination is
        refused in one line.
    discrete_gain : callable or None
        ``discrete_gain(model, spec, design, T) -> K``: the gain designed on
        the zero-order-hold model (``implementation.gain: discrete``; the
        prescaler of the sampled loop follows);
        None: the kind has no discrete design (refused in one line).
    state_torque : callable or None
        ``state_torque(controller) -> f`` for a controller without state of
        its own (not ``affine``): ``f(x, r)`` is its ``actuation`` [N m] at many states
        at once, ``x`` (6, T) on its ``estimated_state`` input and ``r`` (3,) on its
        ``reference`` input, (3, T), equal to the port to rounding. A run on
        the controller's own state then takes its logged torque from it
        instead of evaluating the diagram at each sample. None: the diagram
        is evaluated.
    """

    name: str
    schema: type
    design: Callable
    make_controller: Callable = affine_state_feedback
    affine: bool = True
    entries: Callable | None = None
    with_alpha: Callable = replace_alpha
    needs_arm: bool = False
    needs_trajectory: bool = False
    continuous_state: bool = False
    accepts_estimate: bool = True
    discrete_gain: Callable | None = None
    state_torque: Callable | None = None


_KINDS: dict[str, ControllerKind] = {}
#: Names and YAML tags of the built-in kinds: never replaced or removed.
_BUILTIN_NAMES: set[str] = set()
_BUILTIN_TAGS: set[str] = set()


def register_controller_kind(kind: ControllerKind) -> ControllerKind:
    """Register ``kind`` (its schema too): scenarios, ``design_controller``, the experiments and the sweep know it.

    A name is a Python identifier (it is a JSON key and a ``robustness.designs``
    entry). A registered name, or a schema class name (the YAML tag) that
    another kind has, is refused: unregister the old kind first. The built-in
    kinds' names and tags cannot be replaced or removed.

    Raises
    ------
    ConfigError
        For a name that is not an identifier, or a name or tag already taken.

    Returns
    -------
    ControllerKind
        ``kind``.

    Examples
    --------
    >>> from dataclasses import dataclass
    >>> import arm_drake as ad
    >>> @dataclass
    ... class HalfLqr:
    ...     def validate(self, path):
    ...         pass
    >>> def design(model, spec):
    ...     sf = ad.controller_kind("lqr").design(model, ad.Lqr())
    ...     return ad.StateFeedbackDesign(K=sf.K / 2, G=sf.G, poles=sf.loop_poles(model.A, model.B))
    >>> _ = ad.register_controller_kind(ad.ControllerKind(name="half_lqr", schema=HalfLqr, design=design))
    >>> "half_lqr" in ad.controller_kinds()
    True
    >>> ad.unregister_controller_kind("half_lqr")
    """
    if _KINDS.get(getattr(kind, "name", None)) is kind:  # the same kind again (a plugin loaded twice): nothing to do
        return kind
    check_kind_name(kind)
    register_controller_schema(kind.name, kind.schema)
    _KINDS[kind.name] = kind
    return kind


def check_kind_name(kind) -> None:
    """A ConfigError unless ``kind`` may be registered: an identifier name, and a name and tag not taken."""
    if not isinstance(kind, ControllerKind):
        raise ConfigError(f"kind: expected a ControllerKind, got {type(kind).__name__}")
    name = kind.name
    if not (isinstance(name, str) and name.isidentifier()):
        raise ConfigError(f"kind.name: expected a Python identifier (letters, digits, _), got {name!r}")
    tag = getattr(kind.schema, "__name__", None)
    if name in _BUILTIN_NAMES or tag in _BUILTIN_TAGS:
        what = f"name {name!r}" if name in _BUILTIN_NAMES else f"tag !{tag}"
        raise ConfigError(f"kind.name: the {what} is a built-in kind's; expected a name and a schema class "
                          "of your own")
    if name in _KINDS:
        raise ConfigError(f"kind.name: {name!r} is registered already; expected a new name "
                          "(unregister_controller_kind it first)")
    for other in _KINDS.values():
        if other.schema.__name__ == tag:
            raise ConfigError(f"kind.schema: the tag !{tag} is kind {other.name!r}'s already; expected a schema "
                              "class of another name")


def load_plugins(modules=(), *, entry_points: bool = True) -> list[str]:
    """Import the plugin ``modules`` (``--plugin MODULE``) and the installed entry points of
    :data:`PLUGIN_GROUP`; their kinds are then registered. Returns what was loaded.

    A plugin is a module that calls :func:`register_controller_kind` when imported, or (an entry point
    only) a ``ControllerKind`` object. A package declares one in its ``pyproject.toml``::

        [project.entry-points."arm_drake.plugins"]
        my_kinds = "my_package.kinds"

    Raises
    ------
    ConfigError
        For a module that cannot be imported, an entry point that cannot be loaded or is neither a module
        nor a ControllerKind, or a kind that cannot be registered (one line naming it).
    """
    import importlib
    import types
    from importlib.metadata import entry_points as installed

    import contextlib
    import sys

    loaded = []
    for name in modules:
        try:
            with contextlib.redirect_stdout(sys.stderr):  # stdout is the results' (--json): a plugin's prints go aside
                importlib.import_module(name)
        except ArmDrakeError:
            raise
        except Exception as exc:  # noqa: BLE001 - a user's module: whatever it raises is one line
            raise ConfigError(f"--plugin: cannot import {name!r} ({type(exc).__name__}: {exc}); expected an "
                              "importable module that registers controller kinds") from None
        loaded.append(name)
    for ep in (installed(group=PLUGIN_GROUP) if entry_points else ()):
        try:
            with contextlib.redirect_stdout(sys.stderr):
                obj = ep.load()
        except Exception as exc:  # noqa: BLE001 - an installed package's code
            raise ConfigError(f"plugin {ep.name!r} ({ep.value}): cannot load it ({type(exc).__name__}: {exc})") \
                from None
        if isinstance(obj, ControllerKind):
            register_controller_kind(obj)
        elif not isinstance(obj, types.ModuleType):
            raise ConfigError(f"plugin {ep.name!r} ({ep.value}): expected a module or a ControllerKind, got "
                              f"{type(obj).__name__}")
        loaded.append(ep.value)
    return loaded


def register_builtin_kinds(kinds) -> None:
    """Register the package's own kinds (:data:`~arm_drake.systems.kinds.BUILTIN`) and protect their names
    and tags from replacement."""
    for kind in kinds:
        register_controller_kind(kind)
        _BUILTIN_NAMES.add(kind.name)
        _BUILTIN_TAGS.add(kind.schema.__name__)


def unregister_controller_kind(name: str) -> None:
    """Remove the kind ``name`` and its schema (a test's kind, say).

    Raises
    ------
    ConfigError
        For a built-in kind.
    """
    if name in _BUILTIN_NAMES:
        raise ConfigError(f"kind: {name!r} is built in; expected a kind registered by you")
    _KINDS.pop(name, None)
    unregister_controller_schema(name)


def controller_kinds() -> tuple[str, ...]:
    """The registered kinds' names, in registration order.

    Examples
    --------
    >>> import arm_drake as ad
    >>> ad.controller_kinds()
    ('pole_placement', 'lqr', 'decoupling', 'integral', 'computed_torque', 'gravity_compensated',
     'gain_scheduled', 'time_varying_lqr')
    """
    return tuple(_KINDS)


def controller_kind(name_or_spec) -> ControllerKind:
    """The kind of a name (``"lqr"``) or of a spec (an ``Lqr()``).

    Raises
    ------
    ConfigError
        For a name or an object of no registered kind.

    Examples
    --------
    >>> import arm_drake as ad
    >>> ad.controller_kind("integral").affine, ad.controller_kind(ad.Lqr()).name
    (False, 'lqr')
    """
    if isinstance(name_or_spec, str):
        if name_or_spec not in _KINDS:
            raise ConfigError(f"kind: expected one of {', '.join(_KINDS)}, got {name_or_spec!r}")
        return _KINDS[name_or_spec]
    for k in _KINDS.values():
        if type(name_or_spec) is k.schema:
            return k
    raise ConfigError(f"design.controller: unknown kind {type(name_or_spec).__name__}; expected one of "
                      f"{', '.join('!' + k.schema.__name__ for k in _KINDS.values())}")


def spec_for(name: str, scenario: Scenario):
    """The configuration of kind ``name`` an experiment runs beside the scenario's own.

    The scenario's controller if it is of that kind; else the kind's defaults,
    with the scenario's pole pattern where both have one (``alpha``).

    Examples
    --------
    >>> import arm_drake as ad
    >>> s = ad.load_scenario(text="design: {controller: {alpha: [4, 6, 6]}}")
    >>> ad.spec_for("decoupling", s).alpha, ad.spec_for("lqr", s).R
    ([4.0, 6.0, 6.0], [0.1, 0.1, 0.1])
    """
    k = controller_kind(name)
    own = scenario.design.controller
    if type(own) is k.schema:
        return own
    spec = k.schema()
    if _has_alpha(k) and "alpha" in {f.name for f in dataclasses.fields(own)}:
        spec = dataclasses.replace(spec, alpha=list(own.alpha))
    return spec


def design_state_feedback_of(model, spec, *, name_errors: bool = False) -> StateFeedbackDesign:
    """The state feedback of ``spec``'s kind on ``model``, marked with the kind's name.

    Raises
    ------
    DesignError
        When the model or the configuration does not admit the design; its
        message starts with the field, or with ``name_errors`` with the kind's
        name first (where several kinds are designed side by side).
    """
    k = controller_kind(spec)
    try:
        sf = k.design(model, spec)
    except ArmDrakeError as exc:  # one line, whatever the kind put in its message
        raise type(exc)(f"{k.name}: {one_line(exc)}" if name_errors else one_line(exc)) from None
    except Exception as exc:  # noqa: BLE001 - a user's kind: its bug is one line naming it, not a traceback
        raise DesignError(f"{k.name}: its design raised {type(exc).__name__} ({one_line(exc)}); expected a "
                          "StateFeedbackDesign or a DesignError") from None
    return dataclasses.replace(checked_design(sf, model, k.name), kind=k.name)


def checked_design(sf, model, name: str) -> StateFeedbackDesign:
    """``sf`` as the kind contract has it (a StateFeedbackDesign whose K is (inputs, states), G (inputs,
    outputs), Ki (inputs, outputs) or None, all finite, and poles numbers), its arrays as float arrays; a
    one-line DesignError naming the kind ``name`` otherwise. A plugin's wrong shape used to end in Drake's
    "Mismatched vector sizes", a NaN G in "Times must be at least 2.2e-16 apart"."""
    import numpy as np

    if not isinstance(sf, StateFeedbackDesign):
        raise DesignError(f"{name}: its design returned {type(sf).__name__}; expected a StateFeedbackDesign")
    n, m, p = model.A.shape[0], model.B.shape[1], model.C.shape[0]
    arrays = {}
    for key, shape in (("K", (m, n)), ("G", (m, p)), ("Ki", (m, p))):
        value = getattr(sf, key)
        if value is None and key == "Ki":
            continue
        try:
            a = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise DesignError(f"{name}: its design's {key} is {type(value).__name__}; expected a {shape} array of "
                              "numbers") from None
        if a.shape != shape:
            raise DesignError(f"{name}: its design's {key} has shape {a.shape}; expected {shape}")
        if not np.all(np.isfinite(a)):
            raise DesignError(f"{name}: its design's {key} is not finite; expected finite gains")
        arrays[key] = a
    try:
        poles = np.asarray(sf.poles, dtype=complex)
    except (TypeError, ValueError):
        raise DesignError(f"{name}: its design's poles are {type(sf.poles).__name__}; expected numbers") from None
    if poles.ndim != 1 or not np.all(np.isfinite(poles)):
        raise DesignError(f"{name}: its design's poles have shape {poles.shape}; expected a list of finite numbers")
    return dataclasses.replace(sf, **arrays)


def design_controller(model, design, *, alpha=None, noise=None) -> Compensator:
    """The scenario's controller and observer on ``model``.

    Parameters
    ----------
    model : LinearModel
    design : Design
        ``design.controller`` picks the kind; ``design.observer`` the observer
        (``!Luenberger``: poles at ``factor`` x the controller's on x; ``!Kalman``:
        the steady-state Kalman gain for ``noise``).
    alpha : sequence of 3 float, optional
        Replaces the controller's pole pattern (``--alpha``).
    noise : Noise, optional
        The scenario's noise; required by a ``!Kalman`` observer.

    Raises
    ------
    DesignError
        When the model or the poles do not admit the design.

    Examples
    --------
    >>> import arm_drake as ad
    >>> scenario = ad.load_scenario(scenario_name="Lqr")
    >>> model = ad.linear_model(scenario, "drake", "equilibrium")
    >>> comp = ad.design_controller(model, scenario.design, noise=scenario.noise)
    >>> comp.sf.kind, comp.sf.K.shape, comp.L.shape
    ('lqr', (3, 6), (6, 3))
    """
    instance(model, LinearModel, "design_controller(model)", "a LinearModel (arm_drake.linear_model)")
    instance(design, Design, "design_controller(design)", "a Design section (scenario.design)")
    spec = design.controller
    if alpha is not None:
        spec = controller_kind(spec).with_alpha(spec, alpha)
    sf = design_state_feedback_of(model, spec)
    obs = observer_gain(model, design.observer, sf, noise=noise,
                        allow_unstable=bool(getattr(spec, "allow_unstable", False)))
    return Compensator(sf, obs.L, obs.poles, obs)


def sampled_design(model, design, *, T: float, gain: str, spec=None):
    """The design a sampled controller runs at period ``T`` [s]: ``design`` itself (``gain="emulation"``),
    or its kind's gains on the zero-order-hold model (``discrete``: :attr:`ControllerKind.discrete_gain`).

    Raises
    ------
    ConfigError
        ``discrete`` for a kind with no discrete design (integral action, the model-based kinds).

    Examples
    --------
    >>> import arm_drake as ad
    >>> s = ad.load_scenario(scenario_name="Lqr")
    >>> model = ad.linear_model(s, "drake", "equilibrium")
    >>> sf = ad.design_controller(model, s.design).sf
    >>> ad.sampled_design(model, sf, T=0.01, gain="discrete", spec=s.design.controller).K.shape
    (3, 6)
    """
    positive(T, "sampled_design(T)", "a sample period [s]")
    if gain == "discrete":
        k = controller_kind(design.kind) if design.kind is not None else _KINDS["pole_placement"]
        if k.discrete_gain is None:
            raise ConfigError(f"implementation.gain: the kind {k.name!r} has no discrete design; expected emulation "
                              f"(discrete designs: {', '.join(n for n, v in _KINDS.items() if v.discrete_gain)})")
        spec = spec if spec is not None else k.schema()
        return discrete_design(model, design, T=T, gain=gain,
                               discrete_gain=lambda m, d, period: k.discrete_gain(m, spec, d, period))
    return discrete_design(model, design, T=T, gain=gain)


def kind_entries(model, spec, design) -> dict:
    """What the design's kind adds to its JSON (empty for a kind with no ``entries``)."""
    k = controller_kind(spec)
    return dict(k.entries(model, spec, design)) if k.entries is not None else {}


def MakeControllerFor(design, *, C, x0, u0, torque_limits=None, arm=None, trajectory=None):
    """The controller a design runs as: its kind's ``make_controller`` (the affine law for a design made by hand).

    Returns
    -------
    controller : Diagram
        Inputs ``reference``, ``estimated_state``; output ``actuation``.
    affine : bool
        See :attr:`ControllerKind.affine`.

    Raises
    ------
    ModelError
        A hand-made design with integral action (no kind to build its controller).

    Examples
    --------
    >>> import arm_drake as ad
    >>> s = ad.load_scenario(scenario_name="Integral")
    >>> model = ad.linear_model(s, "drake", "equilibrium")
    >>> sf = ad.design_controller(model, s.design).sf
    >>> ctrl, affine = ad.MakeControllerFor(sf, C=model.C, x0=model.x0, u0=model.u0)
    >>> ctrl.get_name(), affine
    ('integral_action', False)
    """
    if design.kind is None:
        if design.Ki is not None:
            raise ModelError("design.kind: a design with integral action needs its kind to build its controller; "
                             "design it with design_controller or set kind='integral'")
        return affine_state_feedback(design, C=C, x0=x0, u0=u0), True
    k = controller_kind(design.kind)
    extra = {"arm": arm} if k.needs_arm else {}
    if k.needs_trajectory:
        extra["trajectory"] = trajectory
    return k.make_controller(design, C=C, x0=x0, u0=u0, torque_limits=torque_limits, **extra), k.affine


__all__ = ["ControllerKind", "MakeControllerFor", "affine_state_feedback", "controller_kind", "controller_kinds",
           "check_kind_name", "design_controller", "design_state_feedback_of", "kind_entries",
           "PLUGIN_GROUP", "load_plugins", "register_builtin_kinds", "register_controller_kind",
           "replace_alpha", "sampled_design", "spec_for", "unregister_controller_kind"]

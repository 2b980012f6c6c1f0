"""Whole closed-loop diagrams: :func:`MakeClosedLoopDiagram`, the one builder every loop comes from.

The experiments, the sweep, the animation, the CLI and the ``diagrams/``
scripts all build their loops here: the design's kind gives the controller
(:mod:`arm_drake.systems.kinds`), the plant and the operating point come from
:mod:`.plants`, the sources and inserts from :mod:`.sources`, the wiring from
:mod:`.closed_loop`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder, ConstantVectorSource, Demultiplexer, LogVectorOutput, TrajectorySource

from ..boundary import instance
from ..config.constants import REPORT_DIAGRAMS
from ..config.implementation import Implementation, validate_implementation
from ..design.controller import closed_loop_poles
from ..design.observer import disturbance_observer_gain
from ..design.placement import StateFeedbackDesign
from ..errors import ModelError
from ..model.linearize import LinearModel
from .closed_loop import AddClosedLoop, ClosedLoop, ExportClosedLoopPorts
from .controllers import (
    MakeObserverBasedController,
    MakeObserverCompensator,
    MakeStateEstimator,
    MakeStateFeedbackController,
)
from .kinds import MakeControllerFor, controller_kind
from .linearized import linear_equivalent
from .plants import operating_point
from .drivetrain import ENCODERS
from .remedies import MakeDisturbanceCancelling, MakeDisturbanceObserver, MakeFrictionCompensated
from .sampled import MakeSampledController
from .sources import (
    AddLoggers,
    AddTorqueDisturbanceSource,
    AddWhiteNoiseSource,
    MeasurementNoise,
)

if TYPE_CHECKING:  # the annotations' types only (the module does not need them at run time)
    from pydrake.geometry import MeshcatVisualizer


#: How an observer gain is used: a state estimator feeding the design's own controller (it sees the
#: applied torque), or the report's observer-based compensator (Eq20: the observer inside the
#: controller, fed its own command).
OBSERVER_FORMS = ("estimator", "compensator")


@dataclass(kw_only=True)
class ControlDiagram:
    """A built closed-loop diagram with its handles.

    Attributes
    ----------
    diagram : Diagram
        Inputs ``reference`` [rad] and ``torque_disturbance`` [N m] unless a
        source drives them; outputs ``output`` [rad], ``actuation`` [N m] (commanded),
        ``applied_actuation`` [N m], ``state`` [rad, rad/s] (and ``estimated_deviation``).
    loop : ClosedLoop
        The port and subsystem handles.
    model : LinearModel
        The model the controller was designed on.
    design : StateFeedbackDesign
    L : ndarray or None
        The observer gain, for a loop with an observer.
    affine_u : bool
        The controller is the report's ``u = u0 + G r - K (x - x0 or x_hat)``, so
        simulations compute u from the sampled states in one product; otherwise
        they evaluate the diagram's ``actuation`` port at each sample.
    loggers : dict
        Port name -> Drake ``VectorLogSink`` (with ``loggers=`` only).
    visualizer : MeshcatVisualizer or None
        With ``meshcat=`` only.
    sample_period_s : float or None
        A sampled controller's period [s] (``implementation=``).
    held_torque_logs : dict
        With a sampled controller: ``actuation`` and ``applied_actuation`` -> a ``VectorLogSink`` publishing at each
        sample, so a run records the torque the plant was held at, not the law between samples.
    law : StateFeedbackDesign or None
        With ``affine_u``: the K and G the affine law runs (the design's, the default, or a model-based
        kind's linear equivalent on the linear model).
    state_torque : callable or None
        ``state_torque(x, r)``: the controller's ``actuation`` at many states at once, for a kind that gives it
        (:attr:`~arm_drake.systems.kinds.registry.ControllerKind.state_torque`) running on the plant's state
        (no observer, not sampled).
    delay_s : float
        A sampled controller's computation delay [s] (``delay_samples`` x the period): a run must be longer.
    design_model : LinearModel or None
        The model the design was made on when it is not ``model`` (the drivetrain's 12-state model,
        measuring the encoders' angles); ``model`` then gives the loop's operating point and output.
    """

    diagram: Diagram
    loop: ClosedLoop
    model: LinearModel
    design: StateFeedbackDesign
    L: np.ndarray | None = None
    affine_u: bool = False
    loggers: dict = field(default_factory=dict)
    visualizer: MeshcatVisualizer | None = None
    sample_period_s: float | None = None
    held_torque_logs: dict = field(default_factory=dict)
    law: StateFeedbackDesign | None = None
    state_torque: Callable | None = None
    delay_s: float = 0.0
    design_model: LinearModel | None = None

    def __post_init__(self):
        if self.law is None and self.affine_u:  # a loop wired by hand runs its design's own K and G
            self.law = self.design

    @property
    def designed_on(self) -> LinearModel:
        """The model the design was made on: ``design_model``, else ``model``."""
        return self.design_model if self.design_model is not None else self.model

    def linear_closed_loop_poles(self) -> np.ndarray:
        """Poles of the loop on its design model: the design's, and eig(A - L C) with an observer."""
        return closed_loop_poles(self.designed_on, self.design, self.L)

    @property
    def name(self) -> str:
        """The diagram's name (``state_feedback_nonlinear``, say)."""
        return self.diagram.get_name()


def check_loop_options(kind, *, L=None, sampled: bool = False) -> None:
    """A one-line ModelError for options that do not compose with ``kind`` (a ControllerKind, or None for a
    design made by hand, which runs the affine law): an observer in front of a kind that does not accept an
    estimate, sampling around a controller with a continuous state of its own, or sampling with an observer
    gain (the sampled controller estimates its velocities itself)."""
    name = kind.name if kind is not None else None
    if L is not None and kind is not None and not kind.accepts_estimate:
        raise ModelError(f"observer: the kind {name!r} cancels the arm's nonlinear dynamics over large motions, "
                         "where an observer's linear model at the operating point does not hold; expected it "
                         "without an observer (diagram sf, design.observer unused)")
    if sampled and L is not None:
        raise ModelError("implementation: a sampled controller estimates its velocities itself "
                         "(implementation.velocity_source); expected no observer (diagram sf)")
    if sampled and kind is not None and kind.continuous_state:
        raise ModelError(f"implementation: the kind {name!r} has a continuous state of its own (its integrator), "
                         "which a sampled controller cannot hold; expected a kind without one or "
                         "implementation.sample_period_s: null")


def check_remedies(kind, *, plant: str, L=None, sampled: bool = False, friction_compensation=None,
                   disturbance_observer=None) -> None:
    """A one-line ModelError for remedies that do not compose with the loop: friction compensation on the
    linear plant (it has no friction to cancel; a controller that gets no velocity is refused where it is
    wrapped, :func:`~arm_drake.systems.remedies.MakeFrictionCompensated`); a disturbance observer beside
    another observer, in a sampled controller (it estimates its velocities itself) or in front of a kind that
    does not accept an estimate."""
    name = kind.name if kind is not None else None
    if friction_compensation is not None and plant == "linear":
        raise ModelError("design.friction_compensation: the linear plant is the frictionless design model, with "
                         "no friction to cancel; expected plant nonlinear or no friction compensation")
    if disturbance_observer is None:
        return
    if L is not None:
        raise ModelError("design.disturbance_observer: it is the loop's observer, in place of design.observer's; "
                         "expected diagram sf (no other observer)")
    if sampled:
        raise ModelError("design.disturbance_observer: a sampled controller estimates its velocities itself "
                         "(implementation.velocity_source); expected implementation.sample_period_s: null")
    if kind is not None and not kind.accepts_estimate:
        raise ModelError(f"design.disturbance_observer: the kind {name!r} does not act on an estimate (it cancels "
                         "the arm's dynamics over large motions); expected a kind that accepts one")


def disturbance_gain(model, design, disturbance_observer) -> np.ndarray:
    """The disturbance observer's gain (9, 3) for ``design`` on ``model``: its state part's poles at
    ``state_factor`` x the design's loop poles, its disturbance poles at its bandwidth."""
    state_poles = float(disturbance_observer.state_factor) * np.asarray(design.estimate_poles(model.A, model.B))
    return disturbance_observer_gain(model.A, model.B, model.C, state_poles=state_poles,
                                     disturbance_poles=disturbance_observer.disturbance_poles())


@dataclass(kw_only=True)
class LoopController:
    """The controller of a loop, before it is wired (:func:`MakeLoopController`).

    Attributes
    ----------
    controller : Diagram
        Inputs ``reference`` and ``estimated_state`` (or ``measured_output`` in the compensator form), output
        ``actuation``.
    estimator : Diagram or None
        A state estimator between the measurement and ``controller`` (the estimator form).
    affine : bool
        The law is ``u0 + G r - K (x - x0 or x_hat)`` with ``law``'s K and G.
    law : StateFeedbackDesign or None
        The K and G of an affine law: the design's, or a model-based kind's linear equivalent.
    state_torque : callable or None
        The kind's torque at many states at once, for its own controller on the measured state (no observer).
    """

    controller: Diagram
    estimator: Diagram | None = None
    affine: bool = True
    law: StateFeedbackDesign | None = None
    state_torque: Callable | None = None


def MakeLoopController(model, design, *, plant: str, arm=None, L=None, observer_form: str = "estimator",
                       torque_limits=None, trajectory=None, sampled: bool = False, friction_compensation=None,
                       disturbance_observer=None) -> LoopController:
    """The controller that runs in the loop of ``design`` on ``plant``: the kind's own, composed with the options.

    The one place a kind's controller meets the options around it:

    * on the nonlinear arm, the kind's ``make_controller`` about the operating point;
    * on the linear model, a model-based kind (``needs_arm``) is its linear equivalent, the affine law of its
      controller linearized at the model's point (:func:`~arm_drake.systems.linearized.linear_equivalent`),
      so gravity compensation cancels the model's gravity stiffness there too;
    * with ``L``: a state estimator in front of it (``estimator``), or the compensator form (the observer fed
      the controller's command: the report's Eq20 for an affine law, :func:`MakeObserverCompensator` else);
    * with ``friction_compensation`` (:class:`~arm_drake.config.remedies.FrictionCompensation`): its
      feedforward added to the law's command (:func:`~arm_drake.systems.remedies.MakeFrictionCompensated`),
      its model from ``arm.drivetrain`` unless it has its own;
    * with ``disturbance_observer`` (:class:`~arm_drake.config.remedies.DisturbanceObserver`): the law on
      its estimate, less its disturbance estimate (the estimator form: the loop subtracts it; the compensator
      form: :func:`~arm_drake.systems.remedies.MakeDisturbanceCancelling`), in place of ``L``;
    * options that do not compose with the kind are refused in one line (:func:`check_loop_options`).

    ``sampled`` only checks that sampling composes; :func:`MakeClosedLoopDiagram` wraps the controller.

    Raises
    ------
    ModelError
        For a combination that is not meaningful, or a model-based kind on the linear model without ``arm``.

    Examples
    --------
    >>> import arm_drake as ad
    >>> s = ad.default_scenario()
    >>> model = ad.linear_model(s, "drake", "equilibrium")
    >>> comp = ad.design_controller(model, s.design, noise=s.noise)
    >>> made = ad.MakeLoopController(model, comp.sf, plant="nonlinear", arm=s.arm, L=comp.L,
    ...                              observer_form="compensator")
    >>> made.controller.get_name(), made.estimator, made.affine
    ('observer_compensator', None, True)
    """
    if observer_form not in OBSERVER_FORMS:
        raise ModelError(f"observer_form: expected one of {', '.join(OBSERVER_FORMS)}, got {observer_form!r}")
    kind = controller_kind(design.kind) if design.kind is not None else None
    check_loop_options(kind, L=L, sampled=sampled)
    check_remedies(kind, plant=plant, L=L, sampled=sampled, friction_compensation=friction_compensation,
                   disturbance_observer=disturbance_observer)
    x0, u0 = operating_point(model, plant)
    if plant == "linear" and kind is not None and kind.needs_arm:
        if arm is None:
            raise ModelError(f"arm: the kind {kind.name!r} runs on the linear model as its controller linearized "
                             "on the arm; expected the arm's parameters")
        own, _ = MakeControllerFor(design, C=model.C, x0=model.x0, u0=model.u0, arm=arm)
        design = linear_equivalent(design, own, x0=model.x0)
        law, affine = MakeStateFeedbackController(design, x0, u0, name=kind.name), True
    else:
        law, affine = MakeControllerFor(design, C=model.C, x0=x0, u0=u0, torque_limits=torque_limits, arm=arm,
                                        trajectory=trajectory)
    if friction_compensation is not None:
        if arm is None and friction_compensation.coulomb_Nm is None and friction_compensation.identification is None:
            raise ModelError("design.friction_compensation: its model is the arm's drivetrain; expected the arm "
                             "(arm=) or a model of its own (viscous_Nm_s_per_rad, coulomb_Nm)")
        viscous, coulomb, widths = friction_compensation.model(arm.drivetrain if arm is not None else None)
        law = MakeFrictionCompensated(law, viscous, coulomb, sign_width=widths,
                                      scale=friction_compensation.scale, velocity=friction_compensation.velocity)
        affine = False
    if disturbance_observer is not None:
        observer = MakeDisturbanceObserver(disturbance_gain(model, design, disturbance_observer), model, x0, u0)
        if observer_form == "compensator":
            return LoopController(controller=MakeDisturbanceCancelling(law, observer), affine=False)
        return LoopController(controller=law, estimator=observer, affine=False)
    gains = design if affine else None
    if L is None:
        own = kind.state_torque(law) if kind is not None and kind.state_torque is not None and not affine else None
        return LoopController(controller=law, affine=affine, law=gains, state_torque=own)
    if observer_form == "compensator":
        if affine:  # the report's Eq20: one linear system
            return LoopController(controller=MakeObserverBasedController(design, L, model, x0=x0, u0=u0,
                                                                         name="observer_compensator"), law=gains)
        # the kind's own law on the estimate, the estimator fed its command
        return LoopController(controller=MakeObserverCompensator(law, MakeStateEstimator(L, model, x0, u0)),
                              affine=False)
    return LoopController(controller=law, estimator=MakeStateEstimator(L, model, x0, u0), affine=affine, law=gains)


def _torque_input(builder, loop, noise, disturbance, t_final):
    """Drive ``torque_disturbance`` from the disturbance and the process noise; False if nothing drives it."""
    drivers = []
    if disturbance is not None:
        if t_final is None:
            raise ModelError("t_final: a disturbance source needs the run's horizon [s]")
        drivers.append(AddTorqueDisturbanceSource(builder, disturbance, t_final))
    if noise is not None:
        drivers.append(AddWhiteNoiseSource(builder, noise.process_intensity, noise.sample_period_s, "process_noise"))
    if not drivers:
        return False
    if len(drivers) == 1:
        builder.Connect(drivers[0], loop.torque_disturbance)
        return True
    total = builder.AddNamedSystem("external_torque_sum", Adder(len(drivers), 3))
    for k, port in enumerate(drivers):
        builder.Connect(port, total.get_input_port(k))
    builder.Connect(total.get_output_port(), loop.torque_disturbance)
    return True


def AddTrajectoryReference(builder: DiagramBuilder, loop, trajectory):
    """Drive ``loop`` along ``trajectory`` (q_d(t) [rad]): a Drake ``TrajectorySource`` with its first two
    derivatives; the reference gets q_d - y0, the controller's ``reference_derivatives`` (if it has that
    input) [qdot_d; qddot_d]. Returns the source."""
    source = builder.AddNamedSystem("trajectory", TrajectorySource(trajectory, output_derivative_order=2))
    split = builder.AddNamedSystem("trajectory_split", Demultiplexer([3, 6]))
    builder.Connect(source.get_output_port(), split.get_input_port())
    offset = builder.AddNamedSystem("trajectory_offset", ConstantVectorSource(-np.asarray(loop.y0, dtype=float)))
    deviation = builder.AddNamedSystem("trajectory_deviation", Adder(2, 3))
    builder.Connect(split.get_output_port(0), deviation.get_input_port(0))
    builder.Connect(offset.get_output_port(), deviation.get_input_port(1))
    builder.Connect(deviation.get_output_port(), loop.reference)
    if loop.reference_derivatives is not None:
        builder.Connect(split.get_output_port(1), loop.reference_derivatives)
    return source


def check_loop_arguments(model, design, implementation, t_final, *, where: str) -> None:
    """An ArgumentError (or the implementation's ConfigError) naming ``where`` before a loop is built of
    arguments that are not a model, a design and an implementation section."""
    instance(model, LinearModel, f"{where}(model)", "a LinearModel (arm_drake.linear_model)")
    instance(design, StateFeedbackDesign, f"{where}(design)",
             "a StateFeedbackDesign (arm_drake.design_controller(model, scenario.design).sf)")
    if implementation is not None:
        instance(implementation, Implementation, f"{where}(implementation)", "an Implementation section")
        validate_implementation(implementation, "implementation", t_final)


def MakeClosedLoopDiagram(model, design, *, plant: str, arm=None, L=None, observer_form: str = "estimator",
                          noise=None, disturbance=None, t_final: float | None = None, torque_limits=None,
                          loggers: float | None = None, reference=None, inserts=(), meshcat=None,
                          meshcat_publish_period: float = 1.0 / 30.0, name: str | None = None,
                          implementation=None, observer_poles=None, trajectory=None,
                          controller_arm=None, encoders: str | None = None, friction_compensation=None,
                          disturbance_observer=None) -> ControlDiagram:
    """The closed loop of ``design`` on ``plant``, built and named, with the usual ports.

    Parameters
    ----------
    model : LinearModel
        The design model: the linear plant itself (``plant="linear"``), or a
        model at an equilibrium (``plant="nonlinear"``: the operating point).
    design : StateFeedbackDesign
        Its kind (``design.kind``) gives the controller; a design made by hand
        runs as the report's ``u = u0 + G r - K (x - x0)``.
    plant : {"linear", "nonlinear"}
    arm : Arm
        The nonlinear arm's parameters.
    L : array_like (6, 3), optional
        An observer gain: the controller then acts on an estimate.
    observer_form : {"estimator", "compensator"}
        With ``L``: a state estimator feeding the kind's controller (it sees
        the applied torque), or the report's observer-based compensator (the
        observer fed the controller's own command: Eq20 for an affine law, the
        kind's own law on the estimate otherwise). Refused (one line) for a
        kind that does not accept an estimate (computed torque).
    noise : Noise, optional
        White measurement noise on y and torque noise on the joints (Drake
        ``RandomSource`` s; seed them with ``diagram.SetRandomContext``).
    disturbance : Disturbance, optional
        A joint-torque disturbance source (needs ``t_final``).
    t_final : float, optional
        The run's horizon [s], for a disturbance source.
    torque_limits : array_like (3,), optional
        Joint torque limits [N m] before the plant (and for integral action's anti-windup).
    loggers : float, optional
        A period [s]: Drake ``LogVectorOutput`` sinks on ``state``, ``estimated_deviation``, ``actuation``,
        ``applied_actuation`` and ``output`` (``ControlDiagram.loggers``).  Each publish
        forces an integrator step; :func:`arm_drake.simulate_steps` needs none.
    reference : array_like (3,), optional
        A constant reference [rad] inside the diagram instead of the exported input.
    inserts : sequence of callables
        ``insert(builder, port) -> port`` between the command and the torque limits.
    meshcat : Meshcat, optional
        Draw the nonlinear arm in it (Drake's ``MeshcatVisualizer``, ``ControlDiagram.visualizer``).
    meshcat_publish_period : float
        The visualizer's period [s].
    name : str, optional
        Default ``<controller>_<plant>`` (``state_feedback_nonlinear``,
        ``observer_compensator_linear``), ``<controller>_with_estimator_<plant>``
        when the law runs on an estimate (``L`` with the default
        ``observer_form``), with ``_disturbed`` / ``_noisy``.
    implementation : Implementation, optional
        With a ``sample_period_s``: the kind's controller runs sampled
        (:func:`~arm_drake.systems.sampled.MakeSampledController` wraps it:
        encoders, velocity source, hold or delay); any kind without a
        continuous state of its own, no ``L``. Loggers record the held torque.
    observer_poles : array_like, optional
        The sampled controller's observer poles (``velocity_source: observer``);
        default the report's 5 x the design's loop poles.
    trajectory : Trajectory, optional
        Joint angles q_d(t) [rad] (a Drake ``PiecewisePolynomial``, twice
        differentiable): a ``TrajectorySource`` inside the diagram drives the
        reference (q_d - q0) and, for a controller that takes them (computed
        torque), qdot_d and qddot_d.
    controller_arm : Arm, optional
        The arm a model-based controller (computed torque, gravity
        compensation, gain scheduling) believes it drives; default ``arm``. A
        perturbed plant with the nominal controller: ``arm`` perturbed,
        ``controller_arm`` nominal.
    encoders : {"motor", "link", "both"}, optional
        Where the encoders sit on an elastic drivetrain; default ``implementation.encoders`` (``motor``
        without one). A link encoder's counts are per link revolution.
    friction_compensation : FrictionCompensation, optional
        A friction feedforward added to the kind's command, its model from ``controller_arm``'s drivetrain
        unless it has its own (:func:`MakeLoopController`).
    disturbance_observer : DisturbanceObserver, optional
        The law on its estimate, less its disturbance estimate, in place of ``L``.

    Returns
    -------
    ControlDiagram

    Raises
    ------
    ModelError
        For an unknown plant or observer form, a nonlinear plant with a model
        away from an equilibrium, options that do not compose with the kind
        (:func:`check_loop_options`), or a disturbance without ``t_final``.

    Examples
    --------
    >>> import arm_drake as ad
    >>> scenario = ad.default_scenario()
    >>> model = ad.linear_model(scenario, "drake", "equilibrium")
    >>> design = ad.design_controller(model, scenario.design).sf
    >>> cd = ad.MakeClosedLoopDiagram(model, design, plant="nonlinear", arm=scenario.arm)
    >>> cd.name, sorted(cd.diagram.GetInputPort(n).get_name() for n in ("reference", "torque_disturbance"))
    ('state_feedback_nonlinear', ['reference', 'torque_disturbance'])
    """
    check_loop_arguments(model, design, implementation, t_final, where="MakeClosedLoopDiagram")
    x0, u0 = operating_point(model, plant)
    builder = DiagramBuilder()
    sampled = implementation is not None and implementation.sample_period_s is not None
    if encoders is None:
        encoders = implementation.encoders if implementation is not None else "motor"
    if encoders not in ENCODERS:
        raise ModelError(f"encoders: expected one of {', '.join(ENCODERS)}, got {encoders!r}")
    made = MakeLoopController(model, design, plant=plant, arm=arm if controller_arm is None else controller_arm,
                              L=L, observer_form=observer_form, torque_limits=torque_limits, trajectory=trajectory,
                              sampled=sampled, friction_compensation=friction_compensation,
                              disturbance_observer=disturbance_observer)
    controller, estimator, affine, controller_init = made.controller, made.estimator, made.affine, None
    if sampled:
        if observer_poles is None:
            observer_poles = 5.0 * np.asarray(design.estimate_poles(model.A, model.B))
        # a link encoder turns with the link: its counts are per link revolution
        gears = arm.gear_ratios if arm is not None and encoders == "motor" else [1.0, 1.0, 1.0]
        controller, controller_init = MakeSampledController(controller, model=model, implementation=implementation,
                                                            x0=x0, u0=u0, gear_ratios=gears,
                                                            observer_poles=observer_poles,
                                                            # a kind declares a state that matters
                                                            # (continuous_state, refused above)
                                                            inert_continuous_state=design.kind is not None)
    measurement = [] if noise is None else [MeasurementNoise(noise.measurement_intensity, noise.sample_period_s)]
    loop = AddClosedLoop(builder, controller, plant=plant, model=model, arm=arm, inserts=inserts,
                         torque_limits=torque_limits, estimator=estimator, measurement_inserts=measurement,
                         with_scene_graph=meshcat is not None, controller_init=controller_init,
                         encoders=encoders)
    if reference is not None and trajectory is not None:
        raise ModelError("reference: a constant reference or a trajectory, not both")
    if reference is not None:
        source = builder.AddNamedSystem("reference", ConstantVectorSource(np.asarray(reference, dtype=float)))
        builder.Connect(source.get_output_port(), loop.reference)
    if trajectory is not None:
        AddTrajectoryReference(builder, loop, trajectory)
    elif loop.reference_derivatives is not None:  # a step: the reference stands still
        still = builder.AddNamedSystem("reference_at_rest", ConstantVectorSource(np.zeros(6)))
        builder.Connect(still.get_output_port(), loop.reference_derivatives)
    driven = _torque_input(builder, loop, noise, disturbance, t_final)
    ExportClosedLoopPorts(builder, loop, reference=reference is None and trajectory is None,
                          torque_disturbance=not driven)
    sinks = {} if loggers is None else AddLoggers(builder, loop, loggers,
                                                  names=("state", "estimated_deviation", "actuation",
                                                         "applied_actuation", "output"))
    held = {}
    if sampled:  # the torque is a discrete state: record it at the samples (dense output has only x)
        for port_name in ("actuation", "applied_actuation"):
            held[port_name] = LogVectorOutput(getattr(loop, port_name), builder,
                                              publish_period=float(implementation.sample_period_s))
            held[port_name].set_name(f"held_{port_name}_log")
    visualizer = None
    if meshcat is not None:
        if plant != "nonlinear":
            raise ModelError("meshcat: only the nonlinear arm has geometry to draw; expected plant='nonlinear'")
        from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams

        visualizer = MeshcatVisualizer.AddToBuilder(builder, loop.scene_graph, meshcat,
                                                    MeshcatVisualizerParams(publish_period=meshcat_publish_period))
    diagram = builder.Build()
    suffix = ("_disturbed" if disturbance is not None else "") + ("_noisy" if noise is not None else "")
    # a law fed a state estimate says so: with L, "state_feedback_nonlinear" would read as the observer ignored
    estimated = "" if estimator is None else "_with_estimator"
    diagram.set_name(name or f"{controller.get_name()}{estimated}_{plant}{suffix}")
    return ControlDiagram(diagram=diagram, loop=loop, model=model, design=design,
                          L=None if L is None else np.asarray(L, dtype=float), affine_u=affine and not sampled, loggers=sinks, visualizer=visualizer,
                          sample_period_s=float(implementation.sample_period_s) if sampled else None,
                          law=made.law, state_torque=None if sampled else made.state_torque,
                          delay_s=implementation.delay_samples * float(implementation.sample_period_s) if sampled
                          else 0.0,
                          held_torque_logs=held)



def MakeReportDiagram(kind: str, model, comp, *, plant: str, arm=None, torque_limits=None,
                      implementation=None, encoders=None, friction_compensation=None,
                      disturbance_observer=None) -> ControlDiagram:
    """The report's two loops by name: ``sf`` (state feedback) or ``obc`` (the observer-based compensator, Eq20).

    ``comp`` is a :class:`~arm_drake.design.controller.Compensator`; ``implementation`` samples the ``sf``
    loop; ``encoders``, ``friction_compensation`` and ``disturbance_observer`` are
    :func:`MakeClosedLoopDiagram`'s (a disturbance observer is the ``sf`` loop's observer).

    Raises
    ------
    ModelError
        For another name.

    Examples
    --------
    >>> import arm_drake as ad
    >>> s = ad.default_scenario()
    >>> model = ad.linear_model(s, "eq15", "report")
    >>> ad.MakeReportDiagram("obc", model, ad.design_controller(model, s.design), plant="linear").name
    'observer_compensator_linear'
    """
    options = {"torque_limits": torque_limits, "implementation": implementation, "encoders": encoders,
               "friction_compensation": friction_compensation, "disturbance_observer": disturbance_observer}
    if kind == "sf":
        return MakeClosedLoopDiagram(model, comp.sf, plant=plant, arm=arm, **options)
    if kind == "obc":
        return MakeClosedLoopDiagram(model, comp.sf, plant=plant, arm=arm, L=comp.L, observer_form="compensator",
                                     **options)
    raise ModelError(f"diagram: expected one of {', '.join(REPORT_DIAGRAMS)}, got {kind!r}")


__all__ = ["OBSERVER_FORMS", "REPORT_DIAGRAMS", "ControlDiagram", "LoopController", "MakeLoopController",
           "check_loop_options", "check_remedies", "disturbance_gain", "MakeClosedLoopDiagram", "MakeReportDiagram"]

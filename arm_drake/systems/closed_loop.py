"""The closed loop: a plant, a controller, optional inserts, and the ports a user needs.

::

    reference --> [controller] --u--> [inserts...] --> [torque_saturation] --u_applied--> [plant] --x--> [output_C] --y-->
                        ^                                                                  ^    |                     |
                        |                                       torque_disturbance (generalized force)          [measurement inserts]
                        +------- state x (state feedback), or the state estimator's x0 + x_hat <------------------+
                        +------- y (observer-based controller) <--------------------------------------------------+

:func:`AddClosedLoop` adds everything to a caller's builder and returns a
:class:`ClosedLoop` with the port handles (the caller exports what it wants);
:func:`MakeClosedLoopDiagram` builds the usual diagram with the inputs
``reference`` [rad] and ``torque_disturbance`` [N m] and the outputs ``y``
[rad], ``u`` [N m] (commanded), ``x`` [rad, rad/s] and, with an observer,
``x_hat``.  Signals are in the report's order; ``x`` and ``y`` are absolute on
the nonlinear arm and deviations on a linear plant.  An insert is a function
``insert(builder, u_port) -> port``; a measurement insert (noise, say: see
:func:`MeasurementNoise`) goes between ``output_C`` and what measures it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder, LinearSystem, MatrixGain

from ..errors import ModelError
from ..model.plant import AddArmPlant, arm_indexing

PLANTS = ("linear", "nonlinear")


@dataclass
class ClosedLoop:
    """Handles to a closed loop inside a builder (see the module docstring).

    Attributes
    ----------
    plant : LinearSystem or MultibodyPlant
    plant_kind : {"linear", "nonlinear"}
    controller : Diagram
    reference, torque_disturbance : InputPort
        Not yet connected: export or connect them.
    y, u, x : OutputPort
        Measured joint angles [rad], commanded torque [N m], state [rad, rad/s].
    x_hat : OutputPort or None
    u_applied : OutputPort
        The torque the plant receives before the disturbance [N m]: ``u`` after
        the inserts and the torque limits (``u`` itself when there are none).
    estimator : Diagram or None
        A state estimator (:func:`~arm_drake.systems.controllers.MakeStateEstimator`)
        between the measurement and a state-feedback controller.
    measured_y : OutputPort
        What the controller or estimator measures [rad]: ``y`` after the
        measurement inserts (measurement noise, say).
    scene_graph : SceneGraph or None
        With ``with_scene_graph``: the arm's geometry, for a visualizer.
    x0, u0, y0 : ndarray
        The operating point the controller acts about (zero on a linear plant).
    state_selector : ndarray or None
        On the nonlinear arm, x_report = S x_plant (Drake's ``MakeStateSelectorMatrix``).
    """

    plant: object
    plant_kind: str
    controller: Diagram
    reference: object
    torque_disturbance: object
    y: object
    u: object
    x: object
    x_hat: object
    x0: np.ndarray
    u0: np.ndarray
    y0: np.ndarray
    state_selector: np.ndarray | None = None
    u_applied: object = None
    torque_limits: np.ndarray | None = None
    estimator: Diagram | None = None
    measured_y: object = None
    scene_graph: object = None
    extra: dict = field(default_factory=dict)

    def observer(self):
        """The ``LuenbergerObserver`` of the state estimator or of the controller, or None."""
        for owner in (self.estimator, self.controller):
            if owner is not None and owner.HasSubsystemNamed("luenberger_observer"):
                return owner.GetSubsystemByName("luenberger_observer")
        return None

    def set_initial_state(self, root_context, dx0=None, estimation_error=None) -> None:
        """Plant at x0 + dx0; the observer (if any) at dx0 + estimation_error.

        Parameters
        ----------
        root_context : Context
            The diagram's root context.
        dx0 : array_like (6,), optional
            x(0) - x0 [rad, rad/s] (default 0).
        estimation_error : array_like (6,), optional
            x_hat(0) - (x(0) - x0) (default 0).
        """
        dx0 = np.zeros(6) if dx0 is None else np.asarray(dx0, dtype=float)
        ctx = self.plant.GetMyMutableContextFromRoot(root_context)
        if self.plant_kind == "linear":
            ctx.SetContinuousState(dx0)
        else:
            self.plant.SetPositionsAndVelocities(ctx, self.state_selector.T @ (self.x0 + dx0))
        obs = self.observer()
        if obs is not None:
            e0 = np.zeros(6) if estimation_error is None else np.asarray(estimation_error, dtype=float)
            obs.GetMyMutableContextFromRoot(root_context).SetContinuousState(dx0 + e0)


@dataclass
class PlantPorts:
    """A plant added by :func:`AddPlant`, with report-order ports.

    Attributes
    ----------
    plant : LinearSystem or MultibodyPlant
    actuation : InputPort
        Joint torques the motors apply [N m].  The nonlinear arm clamps them to
        its actuators' effort limits (Drake 1.51's continuous ``MultibodyPlant``
        does, tested).
    external_torque : InputPort
        Joint torques from outside [N m]: on the nonlinear arm the plant's
        applied generalized force, which no motor limit touches; on a linear
        plant an adder in front of ``actuation`` (it has no limits).
    state : OutputPort
        x = [q; qdot] [rad, rad/s].
    selector : ndarray or None
        x_report = selector x_plant (nonlinear arm).
    """

    plant: object
    actuation: object
    external_torque: object
    state: object
    selector: np.ndarray | None = None
    scene_graph: object = None


def AddPlant(builder: DiagramBuilder, plant_kind: str, model, arm=None, with_scene_graph: bool = False) -> PlantPorts:
    """The plant with report-order ports (see :class:`PlantPorts`); the arm with a ``SceneGraph`` if asked
    (for a visualizer: the URDF's visual geometry)."""
    if plant_kind not in PLANTS:
        raise ModelError(f"plant: expected one of {', '.join(PLANTS)}, got {plant_kind!r}")
    n, m = model.A.shape[0], model.B.shape[1]
    if plant_kind == "linear":
        plant = builder.AddNamedSystem("plant_linear", LinearSystem(model.A, model.B, np.eye(n), np.zeros((n, m))))
        total = builder.AddNamedSystem("torque_disturbance_sum", Adder(2, m))
        builder.Connect(total.get_output_port(), plant.get_input_port())
        return PlantPorts(plant, total.get_input_port(0), total.get_input_port(1), plant.get_output_port())
    if arm is None:
        raise ModelError("arm: the nonlinear plant needs the arm's parameters")
    plant, scene_graph = AddArmPlant(builder, arm, with_scene_graph=with_scene_graph)
    index = arm_indexing(plant)  # Drake's selector matrices
    Sx, Su = index.state_selector, index.actuator_selector  # x_report = Sx x_plant, u_plant = Su u_report
    to_plant = builder.AddNamedSystem("to_plant_actuation", MatrixGain(Su))
    # generalized forces map like velocities: tau_plant = V^T tau_report
    to_forces = builder.AddNamedSystem("to_plant_generalized_force", MatrixGain(index.velocity_matrix().T))
    to_report = builder.AddNamedSystem("plant_state_to_report", MatrixGain(Sx))
    builder.Connect(to_plant.get_output_port(), plant.get_actuation_input_port())
    builder.Connect(to_forces.get_output_port(), plant.get_applied_generalized_force_input_port())
    builder.Connect(plant.get_state_output_port(), to_report.get_input_port())
    return PlantPorts(plant, to_plant.get_input_port(), to_forces.get_input_port(), to_report.get_output_port(), Sx,
                      scene_graph)


def AddTorqueSaturation(builder: DiagramBuilder, port, limits):
    """Drake's ``Saturation`` to +-``limits`` [N m] after ``port``, named ``torque_saturation``; returns its output."""
    from pydrake.systems.primitives import Saturation

    limits = np.asarray(limits, dtype=float)
    sat = builder.AddNamedSystem("torque_saturation", Saturation(-limits, limits))
    builder.Connect(port, sat.get_input_port())
    return sat.get_output_port()


def AddClosedLoop(builder: DiagramBuilder, controller: Diagram, plant_kind: str, model, arm=None,
                  inserts: Sequence[Callable] = (), x0=None, u0=None, torque_limits=None,
                  estimator: Diagram | None = None, measurement_inserts: Sequence[Callable] = (),
                  with_scene_graph: bool = False) -> ClosedLoop:
    """Add plant and ``controller`` to ``builder`` and connect them.

    Parameters
    ----------
    builder : DiagramBuilder
    controller : Diagram
        From :mod:`arm_drake.systems.controllers`: input ``reference`` and
        ``state`` or ``y``; output ``u``.
    plant_kind : {"linear", "nonlinear"}
    model : LinearModel
        The linear plant itself (``linear``) and the operating point.
    arm : Arm
        Required for ``nonlinear``.
    inserts : sequence of callables
        ``insert(builder, port) -> port`` between the commanded u and the plant.
    torque_limits : array_like (3,), optional
        Joint torque limits [N m], applied by a ``Saturation`` after the inserts
        (what the motors can give: the nonlinear arm's actuators clamp to the
        same ``arm.effort_limits`` themselves, and the Saturation makes the
        applied torque a port).  The external disturbance is not limited: it
        enters as a generalized force (see :class:`PlantPorts`).
    estimator : Diagram, optional
        Inputs ``y``, ``u``; outputs ``state``, ``x_hat``: the controller's
        ``state`` input then gets the estimate instead of the plant's state,
        and the estimator sees the applied torque (after the limits).
    measurement_inserts : sequence of callables
        ``insert(builder, port) -> port`` between ``y`` and what measures it.
    with_scene_graph : bool
        The nonlinear arm with a ``SceneGraph`` (``loop.scene_graph``), for a visualizer.
    x0, u0 : array_like, optional
        Operating point (default: the model's on the nonlinear arm, 0 on a linear plant).

    Raises
    ------
    ModelError
        For an unknown plant kind, a missing arm, a nonlinear plant with a
        controller designed away from an equilibrium (report erratum E3, docs/report-errata.md), or an
        estimator with a controller that has no ``state`` input.
    """
    if plant_kind == "nonlinear" and not model.is_equilibrium():
        raise ModelError(
            f"model: the nonlinear plant needs a controller designed at an equilibrium (|f0| = "
            f"{np.max(np.abs(model.f0)):.3g}); use the model at='equilibrium' (report erratum E3, docs/report-errata.md)"
        )
    if estimator is not None and not controller.HasInputPort("state"):
        raise ModelError("estimator: needs a state-feedback controller (an input 'state')")
    ports = AddPlant(builder, plant_kind, model, arm, with_scene_graph)
    plant, x_port, selector = ports.plant, ports.state, ports.selector
    linear = plant_kind == "linear"
    x0 = np.zeros(model.A.shape[0]) if linear else np.asarray(model.x0 if x0 is None else x0, dtype=float)
    u0 = np.zeros(model.B.shape[1]) if linear else np.asarray(model.u0 if u0 is None else u0, dtype=float)
    builder.AddSystem(controller)
    output_C = builder.AddNamedSystem("output_C", MatrixGain(model.C))
    builder.Connect(x_port, output_C.get_input_port())
    measured = output_C.get_output_port()
    for insert in measurement_inserts:
        measured = insert(builder, measured)
    if estimator is not None:
        builder.AddSystem(estimator)
        builder.Connect(measured, estimator.GetInputPort("y"))
        builder.Connect(estimator.GetOutputPort("state"), controller.GetInputPort("state"))
    elif controller.HasInputPort("state"):
        builder.Connect(x_port, controller.GetInputPort("state"))
    else:
        builder.Connect(measured, controller.GetInputPort("y"))
    u = controller.GetOutputPort("u")
    port = u
    for insert in inserts:
        port = insert(builder, port)
    if torque_limits is not None:
        port = AddTorqueSaturation(builder, port, torque_limits)
    if estimator is not None:
        builder.Connect(port, estimator.GetInputPort("u"))
    builder.Connect(port, ports.actuation)
    x_hat = next((d.GetOutputPort("x_hat") for d in (estimator, controller)
                  if d is not None and d.HasOutputPort("x_hat")), None)
    return ClosedLoop(plant, plant_kind, controller, controller.GetInputPort("reference"),
                      ports.external_torque, output_C.get_output_port(), u, x_port, x_hat,
                      x0, u0, model.C @ x0, selector, port,
                      None if torque_limits is None else np.asarray(torque_limits, dtype=float),
                      estimator, measured, ports.scene_graph)


def AddLoggers(builder: DiagramBuilder, loop: ClosedLoop, period: float, names=("y", "u", "x")) -> dict:
    """``LogVectorOutput`` sinks on the loop's ports, named ``log_<port>`` (only when a caller asks).

    Each publish forces an integrator step boundary: the step responses of
    :mod:`arm_drake.experiments.simulate` use the integrator's dense output
    instead, and loggers are for users who want Drake's own logs.

    Returns
    -------
    dict
        Port name -> ``VectorLogSink``.
    """
    from pydrake.systems.primitives import LogVectorOutput

    sinks = {}
    for name in names:
        port = getattr(loop, name)
        if port is None:
            continue
        sinks[name] = LogVectorOutput(port, builder, period)
        sinks[name].set_name(f"log_{name}")
    return sinks


def AddTorqueDisturbanceSource(builder: DiagramBuilder, disturbance, t_final: float):
    """A Drake ``TrajectorySource`` of the joint-torque disturbance [N m] (3 joints), named ``torque_disturbance``.

    Step and pulse are piecewise constant (zero-order hold, exact jumps); a sine
    starts at ``start_s`` and is piecewise linear through 256 samples a period
    (within 1e-4 of the sine, relative).

    Returns
    -------
    OutputPort
        Connect it to the loop's ``torque_disturbance`` input.
    """
    from pydrake.systems.primitives import TrajectorySource
    from pydrake.trajectories import PiecewisePolynomial

    d = disturbance
    e = np.zeros((3, 1))
    e[d.joint - 1, 0] = d.torque_Nm
    t_end = max(t_final, d.start_s) + 1.0
    if d.shape in ("step", "pulse"):
        # knots where the value changes (a start at 0 has no zero segment before it)
        stop = d.start_s + d.duration_s if d.shape == "pulse" else None
        knots = ([0.0] if d.start_s > 0 else []) + [d.start_s] + ([stop] if stop is not None else [])
        values = ([0 * e] if d.start_s > 0 else []) + [e] + ([0 * e] if stop is not None else [])
        knots.append(max(t_end, knots[-1] + 1.0))
        values.append(values[-1])
        traj = PiecewisePolynomial.ZeroOrderHold(knots, np.hstack(values))
    else:
        # piecewise linear through 256 samples a period: within 1e-4 of the sine (relative)
        n = max(8, int(np.ceil((t_end - d.start_s) * d.frequency_hz * 256)))
        ts = np.linspace(d.start_s, t_end, n + 1)
        vals = e * np.sin(2 * np.pi * d.frequency_hz * (ts - d.start_s))[None, :]
        if d.start_s > 0:
            ts, vals = np.concatenate([[0.0], ts]), np.hstack([0 * e, vals])
        traj = PiecewisePolynomial.FirstOrderHold(ts, vals)
    source = builder.AddNamedSystem("torque_disturbance", TrajectorySource(traj))
    return source.get_output_port()


def AddWhiteNoiseSource(builder: DiagramBuilder, intensity, sample_period_s: float, name: str):
    """Gaussian white noise of ``intensity`` [unit^2 s] per channel, held for ``sample_period_s``.

    Drake's ``RandomSource`` (standard normal, one sample per period, named
    ``<name>_random_source``) scaled by sqrt(intensity / dt) (``<name>_scale``):
    a held sample of variance S / dt has the spectrum S of the white noise
    below ~1 / (2 dt).  Its samples come from the context's random state: set
    it with ``diagram.SetRandomContext(context, RandomGenerator(seed))``.

    Returns
    -------
    OutputPort
        The noise [unit].
    """
    from pydrake.common import RandomDistribution
    from pydrake.systems.primitives import RandomSource

    intensity = np.asarray(intensity, dtype=float)
    source = builder.AddNamedSystem(f"{name}_random_source",
                                    RandomSource(RandomDistribution.kGaussian, intensity.size, sample_period_s))
    scale = builder.AddNamedSystem(f"{name}_scale", MatrixGain(np.diag(np.sqrt(intensity / sample_period_s))))
    builder.Connect(source.get_output_port(), scale.get_input_port())
    return scale.get_output_port()


def MeasurementNoise(intensity, sample_period_s: float):
    """A measurement insert for :func:`AddClosedLoop`: y + white noise (``measurement_noise_sum``)."""

    def insert(builder: DiagramBuilder, port):
        noise = AddWhiteNoiseSource(builder, intensity, sample_period_s, "measurement_noise")
        add = builder.AddNamedSystem("measurement_noise_sum", Adder(2, len(intensity)))
        builder.Connect(port, add.get_input_port(0))
        builder.Connect(noise, add.get_input_port(1))
        return add.get_output_port()

    return insert


@dataclass
class ControlDiagram:
    """A built closed-loop diagram with its handles.

    Attributes
    ----------
    diagram : Diagram
        Inputs ``reference``, ``torque_disturbance``; outputs ``y``, ``u``, ``x`` (and ``x_hat``).
    loop : ClosedLoop
    model : LinearModel
        The model the controller was designed on.
    design : StateFeedbackDesign
    L : ndarray or None
        The observer gain, for an observer-based loop.
    affine_u : bool
        The controller is the report's ``u = u0 + G r - K (x - x0 or x_hat)``, so
        simulations compute u from the sampled states in one product; otherwise
        they evaluate the diagram's ``u`` port at each sample.
    """

    diagram: Diagram
    loop: ClosedLoop
    model: object
    design: object
    L: np.ndarray | None = None
    affine_u: bool = False

    def linear_closed_loop_poles(self) -> np.ndarray:
        """Poles of the loop on its design model: eig(A - B K), and eig(A - L C) with an observer."""
        from ..design.controller import closed_loop_poles

        return closed_loop_poles(self.model, self.design, self.L)

    @property
    def name(self) -> str:
        return self.diagram.get_name()


def ExportClosedLoopPorts(builder: DiagramBuilder, loop: ClosedLoop) -> None:
    """Export the usual ports of ``loop`` under their usual names."""
    builder.ExportInput(loop.reference, "reference")
    builder.ExportInput(loop.torque_disturbance, "torque_disturbance")
    for name in ("y", "u", "u_applied", "x", "x_hat"):
        port = getattr(loop, name)
        if port is not None:
            builder.ExportOutput(port, name)


def MakeClosedLoopDiagram(controller: Diagram, plant_kind: str, model, design, arm=None,
                          inserts: Sequence[Callable] = (), name: str | None = None, L=None,
                          affine_u: bool = False, torque_limits=None) -> ControlDiagram:
    """:func:`AddClosedLoop` in a new builder, the usual ports exported, built and named.

    The name defaults to ``<controller name>_<plant kind>``
    (``state_feedback_nonlinear``, ``observer_compensator_linear``, ...).
    """
    builder = DiagramBuilder()
    loop = AddClosedLoop(builder, controller, plant_kind, model, arm, inserts, torque_limits=torque_limits)
    ExportClosedLoopPorts(builder, loop)
    diagram = builder.Build()
    diagram.set_name(name or f"{controller.get_name()}_{plant_kind}")
    return ControlDiagram(diagram, loop, model, design, None if L is None else np.asarray(L, dtype=float), affine_u)


def MakeStateFeedbackDiagram(model, design, plant_kind: str = "linear", arm=None, inserts=(),
                             torque_limits=None) -> ControlDiagram:
    """The report's state feedback loop, ``state_feedback_<plant>``: u = u0 + G r - K (x - x0).

    Parameters
    ----------
    model : LinearModel
        The linear plant itself (``linear``), or the model at an equilibrium (``nonlinear``).
    design : StateFeedbackDesign
    plant_kind : {"linear", "nonlinear"}
    arm : Arm
        For the nonlinear plant.
    """
    from .controllers import MakeStateFeedbackControllerFor

    x0, u0 = _operating_point(model, plant_kind)
    ctrl, affine = MakeStateFeedbackControllerFor(design, model.C, x0, u0, torque_limits)
    return MakeClosedLoopDiagram(ctrl, plant_kind, model, design, arm, inserts, affine_u=affine,
                                 torque_limits=torque_limits)


def MakeObserverCompensatorDiagram(model, design, L, plant_kind: str = "linear", arm=None,
                                   inserts=(), torque_limits=None) -> ControlDiagram:
    """The report's observer-based compensator, ``observer_compensator_<plant>`` (Eq20 as a diagram).

    Parameters as :func:`MakeStateFeedbackDiagram`, plus the observer gain ``L`` (6x3).
    """
    from .controllers import MakeObserverBasedController

    if design.Ki is not None:
        raise ModelError("diagram: integral action runs on the measured state (diagram sf); expected --diagram sf")
    x0, u0 = _operating_point(model, plant_kind)
    ctrl = MakeObserverBasedController(design, L, model, x0, u0, "observer_compensator")
    return MakeClosedLoopDiagram(ctrl, plant_kind, model, design, arm, inserts, L=L, affine_u=True,
                                 torque_limits=torque_limits)


def _operating_point(model, plant_kind):
    if plant_kind == "nonlinear":
        return model.x0, model.u0
    return np.zeros(model.A.shape[0]), np.zeros(model.B.shape[1])


def MakeReportDiagram(kind: str, plant_kind: str, model, comp, arm=None, inserts=(),
                      torque_limits=None) -> ControlDiagram:
    """The report's two loops by name: ``sf`` (state feedback) or ``obc`` (observer-based compensator).

    ``comp`` is a :class:`~arm_drake.design.controller.Compensator`.
    """
    if kind == "sf":
        return MakeStateFeedbackDiagram(model, comp.sf, plant_kind, arm, inserts, torque_limits)
    if kind == "obc":
        return MakeObserverCompensatorDiagram(model, comp.sf, comp.L, plant_kind, arm, inserts, torque_limits)
    raise ModelError(f"diagram: expected 'sf' or 'obc', got {kind!r}")


__all__ = ["PLANTS", "PlantPorts", "AddClosedLoop", "AddLoggers", "AddPlant", "AddTorqueDisturbanceSource", "AddTorqueSaturation",
           "AddWhiteNoiseSource", "MeasurementNoise", "ClosedLoop", "ControlDiagram", "ExportClosedLoopPorts",
           "MakeClosedLoopDiagram", "MakeObserverCompensatorDiagram", "MakeReportDiagram", "MakeStateFeedbackDiagram"]

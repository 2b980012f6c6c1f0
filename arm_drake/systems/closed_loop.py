"""The closed loop's wiring: a plant, a controller, optional inserts, and the ports a user needs.

::

    reference --> [controller] --actuation--> [inserts...] --> [torque_saturation] --applied_actuation--> [plant]
                        ^                                                                                   ^  |
                        |                                                 torque_disturbance (generalized force)  state
                        |                                                                                      |
                        |          output <-- [output_C] <--------------------------------------------------------+
                        |                         |
                        |                   [measurement inserts] --> measured_output
                        +------- estimated_state: the state (state feedback), or the state estimator's x0 + x_hat
                        +------- measured_output (observer-based controller)

:func:`AddClosedLoop` adds everything to a caller's builder and returns a
:class:`ClosedLoop` with the port handles (the caller exports or connects what
it wants; :func:`ExportClosedLoopPorts` exports the usual ones).  Signals are
in the report's order; ``state`` and ``output`` are absolute on the nonlinear arm and
deviations on a linear plant.  The ports are named one way, after Drake's controllers: what a controller acts
on is its ``estimated_state`` (the plant's state itself in state feedback), what it commands its
``actuation``, what it measures its ``measured_output``.  An insert is a function
``insert(builder, u_port) -> port``; a measurement insert (noise, say: see
:func:`~arm_drake.systems.sources.MeasurementNoise`) goes between ``output_C``
and what measures it.  The usual whole diagram comes from
:func:`arm_drake.systems.diagrams.MakeClosedLoopDiagram`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable, Sequence

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import MatrixGain

from ..errors import ModelError
from .plants import AddPlant, operating_point
from .remedies import AddDisturbanceCancellation, AddWithoutFeedforward
from .sources import AddTorqueSaturation

if TYPE_CHECKING:  # the annotations' types only (the module does not need them at run time)
    from pydrake.geometry import SceneGraph
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.systems.framework import InputPort, OutputPort
    from pydrake.systems.primitives import LinearSystem



@dataclass(kw_only=True)
class ClosedLoop:
    """Handles to a closed loop inside a builder (see the module docstring).

    Attributes
    ----------
    plant : LinearSystem or MultibodyPlant
    plant_kind : {"linear", "nonlinear"}
        Which plant (``plant`` is the Drake system).
    controller : Diagram
    reference, torque_disturbance : InputPort
        Not yet connected: export or connect them.
    output, actuation, state : OutputPort
        The joint angles C x [rad], the commanded torque [N m], the plant's state [rad, rad/s].
    estimated_deviation : OutputPort or None
        The observer's deviation estimate x_hat [rad, rad/s], where there is an observer.
    applied_actuation : OutputPort
        The torque the plant receives before the disturbance [N m]: ``actuation`` after
        the inserts, the torque limits and the motors' limits (``actuation`` itself when there are none).
    estimator : Diagram or None
        A state estimator (:func:`~arm_drake.systems.controllers.MakeStateEstimator`)
        between the measurement and a state-feedback controller.
    measured_output : OutputPort
        What the controller or estimator measures [rad]: ``output`` after the
        measurement inserts (measurement noise, say).
    scene_graph : SceneGraph or None
        With ``with_scene_graph``: the arm's geometry, for a visualizer.
    reference_derivatives : InputPort or None
        The controller's ``reference_derivatives`` input (qdot_d, qddot_d), where it has one (computed torque).
    controller_init : callable or None
        ``controller_init(root_context, x_initial)`` sets the controller's own state for a run
        (a sampled controller's hold, delay line, difference and observer).
    x0, u0, y0 : ndarray
        The operating point the controller acts about (zero on a linear plant).
    state_selector : ndarray or None
        On the nonlinear arm, x_report = S x_plant (Drake's ``MakeStateSelectorMatrix``).
    plant_init : callable or None
        ``plant_init(root_context, x_report)``: the nonlinear arm's own initializer (with an elastic
        drivetrain it also starts the motors where the gears hold the links).
    sensed_state : OutputPort or None
        On elastic joints, what the encoders read: the motors' side [rad, rad/s] (``state`` is the links').
    motor_current, motor_voltage : OutputPort or None
        With motors modelled (``arm.drivetrain.motor``): their currents [A] and voltages [V].
    estimate_rows : tuple or None
        Where x_hat [q; qdot] sits in the observer's state (None: its first six entries; a disturbance
        observer's state is [x_hat; d_hat], the drivetrain model's [q, theta_m, qdot, w_m]).
    applied_is_limited_actuation : bool
        Whether ``applied_actuation`` is ``actuation`` clipped to +-``torque_limits`` and nothing else (no
        inserts, no motors): a log of ``actuation`` then gives it without evaluating the diagram again.
    """

    plant: MultibodyPlant | LinearSystem
    plant_kind: str
    controller: Diagram
    reference: InputPort
    torque_disturbance: InputPort
    output: OutputPort
    actuation: OutputPort
    state: OutputPort
    estimated_deviation: OutputPort | None
    x0: np.ndarray
    u0: np.ndarray
    y0: np.ndarray
    state_selector: np.ndarray | None = None
    applied_actuation: OutputPort | None = None
    torque_limits: np.ndarray | None = None
    estimator: Diagram | None = None
    measured_output: OutputPort | None = None
    scene_graph: SceneGraph | None = None
    controller_init: Callable | None = None
    reference_derivatives: InputPort | None = None
    plant_init: Callable | None = None
    sensed_state: OutputPort | None = None
    motor_current: OutputPort | None = None
    motor_voltage: OutputPort | None = None
    applied_is_limited_actuation: bool = False
    estimate_rows: tuple | None = None

    def observer(self):
        """The ``LuenbergerObserver`` of the state estimator or of the controller, or None."""
        for owner in (self.estimator, self.controller):
            found = _find_subsystem(owner, "luenberger_observer") if owner is not None else None
            if found is not None:
                return found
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
        elif self.plant_init is not None:
            self.plant_init(root_context, self.x0 + dx0)
        else:
            self.plant.SetPositionsAndVelocities(ctx, self.state_selector.T @ (self.x0 + dx0))
        if self.controller_init is not None:
            self.controller_init(root_context, self.x0 + dx0)
        obs = self.observer()
        if obs is not None:
            e0 = np.zeros(6) if estimation_error is None else np.asarray(estimation_error, dtype=float)
            obs_ctx = obs.GetMyMutableContextFromRoot(root_context)
            # the rest of a larger estimate starts at 0: no disturbance known, the motors at their rest
            z = np.zeros(obs_ctx.num_continuous_states())
            z[list(self.estimate_rows or range(6))] = dx0 + e0
            obs_ctx.SetContinuousState(z)


def _find_subsystem(diagram, name: str):
    """The subsystem ``name`` of ``diagram`` or of a diagram nested in it (a compensator's estimator), or None."""
    if diagram.HasSubsystemNamed(name):
        return diagram.GetSubsystemByName(name)
    for sub in diagram.GetSystems():
        if hasattr(sub, "HasSubsystemNamed"):
            found = _find_subsystem(sub, name)
            if found is not None:
                return found
    return None


def AddClosedLoop(builder: DiagramBuilder, controller: Diagram, *, plant: str, model, arm=None,
                  inserts: Sequence[Callable] = (), torque_limits=None, estimator: Diagram | None = None,
                  measurement_inserts: Sequence[Callable] = (), with_scene_graph: bool = False,
                  controller_init: Callable | None = None, encoders: str = "motor",
                  measure: Callable | None = None) -> ClosedLoop:
    """Add the plant and ``controller`` to ``builder`` and connect them.

    Parameters
    ----------
    builder : DiagramBuilder
    controller : Diagram
        Input ``reference`` and ``estimated_state`` or ``measured_output``; output ``actuation`` (a kind's
        controller, :mod:`arm_drake.systems.kinds`, or one of
        :mod:`arm_drake.systems.controllers`).
    plant : {"linear", "nonlinear"}
    model : LinearModel
        The linear plant itself (``linear``) and the operating point
        (:func:`~arm_drake.systems.plants.operating_point`).
    arm : Arm
        Required for ``nonlinear``.
    inserts : sequence of callables
        ``insert(builder, port) -> port`` between the commanded u and the plant.
    torque_limits : array_like (3,), optional
        Joint torque limits [N m], applied by a ``Saturation`` after the inserts
        (what the motors can give; the one place ``arm.effort_limits`` act, so
        that the applied torque is a port and the plant clamps nothing unseen).  The external disturbance is not limited: it
        enters as a generalized force (see :class:`~arm_drake.systems.plants.PlantPorts`).
    estimator : Diagram, optional
        Inputs ``measured_output``, ``actuation``; outputs ``estimated_state``, ``estimated_deviation``: the
        controller's ``estimated_state`` input then gets the estimate instead of the plant's state,
        and the estimator sees the applied torque (after the limits; less a friction feedforward, which
        the drivetrain's friction takes: the estimator's model has none). An estimator with a
        ``disturbance_estimate`` output (:func:`~arm_drake.systems.remedies.MakeDisturbanceObserver`) has it
        subtracted from the controller's command: ``actuation`` is the law's less the estimate.
    measurement_inserts : sequence of callables
        ``insert(builder, port) -> port`` between ``output`` and what measures it.
    with_scene_graph : bool
        The nonlinear arm with a ``SceneGraph`` (``loop.scene_graph``), for a visualizer.
    controller_init : callable, optional
        Kept as ``ClosedLoop.controller_init`` (see there).
    encoders : {"motor", "link", "both"}
        Where the encoders sit on an elastic drivetrain (:func:`~arm_drake.systems.plants.AddPlant`).
    measure : callable, optional
        ``measure(builder, plant_ports) -> port``: what the controller or estimator measures instead of C x
        (the encoders' angles of both sides, for a design on the drivetrain's model).

    Raises
    ------
    ModelError
        For an unknown plant, a missing arm, a nonlinear plant with a
        controller designed away from an equilibrium (report erratum E3), or an
        estimator with a controller that has no ``estimated_state`` input.

    Examples
    --------
    >>> import numpy as np, arm_drake as ad
    >>> from pydrake.systems.framework import DiagramBuilder
    >>> s = ad.default_scenario()
    >>> model = ad.linear_model(s, "eq15", "report")
    >>> sf = ad.design_controller(model, s.design).sf
    >>> builder = DiagramBuilder()
    >>> loop = ad.AddClosedLoop(builder, ad.MakeStateFeedbackController(sf, np.zeros(6), np.zeros(3)),
    ...                         plant="linear", model=model)
    >>> ad.ExportClosedLoopPorts(builder, loop)
    >>> builder.Build().num_input_ports(), loop.plant_kind
    (2, 'linear')
    """
    x0, u0 = operating_point(model, plant)
    if estimator is not None and not controller.HasInputPort("estimated_state"):
        raise ModelError("estimator: needs a state-feedback controller (an input 'estimated_state')")
    ports = AddPlant(builder, plant, model, arm, with_scene_graph=with_scene_graph, encoders=encoders)
    x_port, sensed = ports.state, ports.sensed_state
    builder.AddSystem(controller)
    output_C = builder.AddNamedSystem("output_C", MatrixGain(model.C))
    builder.Connect(x_port, output_C.get_input_port())
    measured = output_C.get_output_port()
    if measure is not None:
        measured = measure(builder, ports)
    elif sensed is not x_port:  # the encoders measure the motor side of an elastic drivetrain; y is the link's
        sensor_C = builder.AddNamedSystem("sensor_C", MatrixGain(model.C))
        builder.Connect(sensed, sensor_C.get_input_port())
        measured = sensor_C.get_output_port()
    for insert in measurement_inserts:
        measured = insert(builder, measured)
    if estimator is not None:
        builder.AddSystem(estimator)
        builder.Connect(measured, estimator.GetInputPort("measured_output"))
        builder.Connect(estimator.GetOutputPort("estimated_state"), controller.GetInputPort("estimated_state"))
    elif controller.HasInputPort("estimated_state"):
        builder.Connect(sensed, controller.GetInputPort("estimated_state"))
    else:
        builder.Connect(measured, controller.GetInputPort("measured_output"))
    u = controller.GetOutputPort("actuation")
    if estimator is not None and estimator.HasOutputPort("disturbance_estimate"):  # the law cancels it
        u = AddDisturbanceCancellation(builder, u, estimator.GetOutputPort("disturbance_estimate"))
    port = u
    for insert in inserts:
        port = insert(builder, port)
    if torque_limits is not None:
        port = AddTorqueSaturation(builder, port, torque_limits)
    builder.Connect(port, ports.actuation)
    if ports.applied_torque is not None:  # the motors' torque-speed limits act inside the plant
        port = ports.applied_torque
    if estimator is not None:
        builder.Connect(AddWithoutFeedforward(builder, controller, port), estimator.GetInputPort("actuation"))
    x_hat = next((d.GetOutputPort("estimated_deviation") for d in (estimator, controller)
                  if d is not None and d.HasOutputPort("estimated_deviation")), None)
    return ClosedLoop(plant=ports.plant, plant_kind=plant, controller=controller,
                      reference=controller.GetInputPort("reference"), torque_disturbance=ports.external_torque,
                      output=output_C.get_output_port(), actuation=u, state=x_port, estimated_deviation=x_hat,
                      x0=x0, u0=u0, y0=np.asarray(model.C) @ x0, state_selector=ports.selector,
                      applied_actuation=port,
                      torque_limits=None if torque_limits is None else np.asarray(torque_limits, dtype=float),
                      estimator=estimator, measured_output=measured, scene_graph=ports.scene_graph,
                      controller_init=controller_init, plant_init=ports.init,
                      sensed_state=None if sensed is x_port else sensed,
                      motor_current=ports.motor_current, motor_voltage=ports.motor_voltage,
                      reference_derivatives=(controller.GetInputPort("reference_derivatives")
                                             if controller.HasInputPort("reference_derivatives") else None),
                      applied_is_limited_actuation=(torque_limits is not None and not inserts
                                            and ports.applied_torque is None))


def ExportClosedLoopPorts(builder: DiagramBuilder, loop: ClosedLoop, *, reference: bool = True,
                          torque_disturbance: bool = True) -> None:
    """Export the usual ports of ``loop`` under their usual names: the inputs ``reference`` and
    ``torque_disturbance`` (each unless told not to: a source drives it), the outputs ``output``,
    ``actuation``, ``applied_actuation``, ``state`` (and ``estimated_deviation``, ``sensed_state``,
    ``motor_current``, ``motor_voltage`` where the loop has them).

    Examples
    --------
    See :func:`AddClosedLoop`'s example; the exported outputs:

    >>> import numpy as np, arm_drake as ad
    >>> from pydrake.systems.framework import DiagramBuilder
    >>> model = ad.linear_model(ad.default_scenario(), "eq15", "report")
    >>> sf = ad.StateFeedbackDesign(K=np.zeros((3, 6)), G=np.eye(3), poles=np.zeros(6))
    >>> builder = DiagramBuilder()
    >>> loop = ad.AddClosedLoop(builder, ad.MakeStateFeedbackController(sf, np.zeros(6), np.zeros(3)),
    ...                         plant="linear", model=model)
    >>> ad.ExportClosedLoopPorts(builder, loop)
    >>> d = builder.Build()
    >>> [d.get_output_port(i).get_name() for i in range(d.num_output_ports())]
    ['output', 'actuation', 'applied_actuation', 'state']
    """
    if reference:
        builder.ExportInput(loop.reference, "reference")
    if torque_disturbance:
        builder.ExportInput(loop.torque_disturbance, "torque_disturbance")
    for name in ("output", "actuation", "applied_actuation", "state", "estimated_deviation", "sensed_state",
                 "motor_current", "motor_voltage"):
        port = getattr(loop, name)
        if port is not None:
            builder.ExportOutput(port, name)


__all__ = ["AddClosedLoop", "ClosedLoop", "ExportClosedLoopPorts"]

"""The remedies for the arm as it is, as Drake systems around any kind's controller: friction compensation
(:func:`MakeFrictionCompensated`) and a disturbance observer whose estimate the law cancels
(:func:`MakeDisturbanceObserver`, :func:`MakeDisturbanceCancelling`).

The configuration is :mod:`arm_drake.config.remedies`; :func:`~arm_drake.MakeClosedLoopDiagram` composes
them (``friction_compensation=``, ``disturbance_observer=``). Signals are in the report's joint order, joint
side: angles [rad], velocities [rad/s], torques [N m].
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.estimators import LuenbergerObserver
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder, Demultiplexer, LinearSystem, MatrixGain, Multiplexer

from ..design.observer import augmented_disturbance_model
from ..errors import ModelError
from .controllers import AddOffset
from .drivetrain import stateless_symbolic_system

N = 3


def friction_feedforward_system(viscous, coulomb, *, sign_width, scale: float, velocity: str):
    """``tau_ff = scale (b v + F_c tanh(v / w))`` per joint (``sign_width`` w [rad/s]: one, or one per joint),
    a Drake ``SymbolicVectorSystem``.

    Ports: input ``u0`` = [the law's state x (6): angles rad, velocities rad/s], then, for ``velocity``
    ``reference`` or ``blend``, [q_d' (3) rad/s, q_d'' (3) rad/s^2]; output ``y0`` = tau_ff (3) [N m].
    ``v`` is x's velocity (``measured``), q_d' (``reference``), or ``s q_d' + (1 - s) x'`` with
    ``s = tanh((q_d' / w)^2)`` (``blend``).
    """
    from pydrake.symbolic import Variable, tanh

    w = np.broadcast_to(np.asarray(sign_width, dtype=float), (N,))

    x = np.array([Variable(f"x{i + 1}") for i in range(2 * N)])
    inputs = list(x)
    measured = x[N:]
    if velocity == "measured":
        v = measured
    else:
        ref = np.array([Variable(f"qd_dot{i + 1}") for i in range(N)])
        inputs += list(ref) + [Variable(f"qd_ddot{i + 1}") for i in range(N)]
        if velocity == "reference":
            v = ref
        else:
            s = [tanh((ref[i] / w[i]) ** 2) for i in range(N)]
            v = [s[i] * ref[i] + (1 - s[i]) * measured[i] for i in range(N)]
    out = [scale * (float(viscous[i]) * v[i] + float(coulomb[i]) * tanh(v[i] / w[i])) for i in range(N)]
    return stateless_symbolic_system(inputs, out)


def MakeFrictionCompensated(controller: Diagram, viscous, coulomb, *, sign_width: float, scale: float = 1.0,
                            velocity: str = "measured", name: str | None = None) -> Diagram:
    """``controller`` with a friction feedforward added to its command (see
    :class:`~arm_drake.config.remedies.FrictionCompensation`).

    Parameters
    ----------
    controller : Diagram
        Inputs ``reference`` [rad], ``estimated_state`` [rad, rad/s] (and optionally
        ``reference_derivatives``), output ``actuation`` [N m] (a kind's controller).
    viscous, coulomb : array_like (3,)
        The model's viscous [N m s/rad] and Coulomb [N m] friction.
    sign_width : float or array_like (3,)
        The smooth sign's width [rad/s], one or per joint.
    scale : float
        The model's factor.
    velocity : {"measured", "reference", "blend"}

    Returns
    -------
    Diagram
        ``controller``'s inputs (and ``reference_derivatives`` [q_d' rad/s, q_d'' rad/s^2] when the velocity
        needs it); outputs ``actuation`` [N m] (the law's plus the feedforward), ``friction_feedforward``
        [N m], and ``estimated_deviation`` when ``controller`` has it.

    Raises
    ------
    ModelError
        For a controller without an ``estimated_state`` input (the compensator form measures angles only).

    Examples
    --------
    >>> import numpy as np, arm_drake as ad
    >>> sf = ad.StateFeedbackDesign(K=np.zeros((3, 6)), G=np.zeros((3, 3)), poles=np.zeros(6))
    >>> law = ad.MakeStateFeedbackController(sf, np.zeros(6), np.zeros(3))
    >>> c = ad.MakeFrictionCompensated(law, [0.2] * 3, [0.5] * 3, sign_width=0.01)
    >>> ctx = c.CreateDefaultContext()
    >>> _ = c.GetInputPort("reference").FixValue(ctx, np.zeros(3))
    >>> _ = c.GetInputPort("estimated_state").FixValue(ctx, [0, 0, 0, 1.0, 0, -1.0])
    >>> c.GetOutputPort("actuation").Eval(ctx).round(6).tolist()
    [0.7, 0.0, -0.7]
    """
    if not controller.HasInputPort("estimated_state"):
        raise ModelError(f"friction_compensation: {controller.get_name()!r} measures angles only (the compensator "
                         "form); expected a controller on the state or its estimate (diagram sf)")
    builder = DiagramBuilder()
    builder.AddSystem(controller)
    ff = builder.AddNamedSystem("friction_feedforward", friction_feedforward_system(
        viscous, coulomb, sign_width=sign_width, scale=scale, velocity=velocity))
    total = builder.AddNamedSystem("friction_compensated_actuation", Adder(2, N))
    builder.Connect(controller.GetOutputPort("actuation"), total.get_input_port(0))
    builder.Connect(ff.get_output_port(), total.get_input_port(1))
    builder.ExportInput(controller.GetInputPort("reference"), "reference")
    state = builder.ExportInput(controller.GetInputPort("estimated_state"), "estimated_state")
    needs_reference = velocity != "measured"
    if needs_reference:
        mux = builder.AddNamedSystem("friction_feedforward_inputs", Multiplexer([2 * N, 2 * N]))
        builder.ConnectInput(state, mux.get_input_port(0))
        builder.Connect(mux.get_output_port(), ff.get_input_port())
    else:
        builder.ConnectInput(state, ff.get_input_port())
    if controller.HasInputPort("reference_derivatives"):
        derivatives = builder.ExportInput(controller.GetInputPort("reference_derivatives"), "reference_derivatives")
        if needs_reference:
            builder.ConnectInput(derivatives, mux.get_input_port(1))
    elif needs_reference:
        builder.ExportInput(mux.get_input_port(1), "reference_derivatives")
    builder.ExportOutput(total.get_output_port(), "actuation")
    builder.ExportOutput(ff.get_output_port(), "friction_feedforward")
    if controller.HasOutputPort("estimated_deviation"):
        builder.ExportOutput(controller.GetOutputPort("estimated_deviation"), "estimated_deviation")
    diagram = builder.Build()
    diagram.set_name(name or f"{controller.get_name()}_friction_compensated")
    return diagram


def MakeDisturbanceObserver(L, model, x0, u0, *, name: str = "disturbance_observer") -> Diagram:
    """Drake's ``LuenbergerObserver`` of [x; d] on ``model`` with a lumped input disturbance d
    (:func:`~arm_drake.design.observer.augmented_disturbance_model`), gain ``L`` (9, 3).

    Returns
    -------
    Diagram
        Inputs ``measured_output`` [rad] and ``actuation`` [N m] (absolute, the torque the plant is given
        less the disturbance); outputs ``estimated_state`` = x0 + x_hat [rad, rad/s], ``estimated_deviation``
        x_hat, ``disturbance_estimate`` d_hat [N m]. Its continuous state, in the ``luenberger_observer``
        subsystem, is [x_hat; d_hat].

    Examples
    --------
    >>> import numpy as np, arm_drake as ad
    >>> s = ad.default_scenario()
    >>> model = ad.linear_model(s, "drake", "equilibrium")
    >>> sf = ad.design_controller(model, s.design).sf
    >>> L = ad.disturbance_observer_gain(model.A, model.B, model.C, state_poles=5 * sf.loop_poles(model.A, model.B),
    ...                                  disturbance_poles=[-12.0, -13.0, -14.0])
    >>> dob = ad.MakeDisturbanceObserver(L, model, model.x0, model.u0)
    >>> dob.num_continuous_states(), dob.GetOutputPort("disturbance_estimate").size()
    (9, 3)
    """
    A_a, B_a, C_a = augmented_disturbance_model(model.A, model.B, model.C)
    L = np.asarray(L, dtype=float)
    if L.shape != (A_a.shape[0], C_a.shape[0]):
        raise ModelError(f"L: expected a ({A_a.shape[0]}, {C_a.shape[0]}) disturbance-observer gain, got {L.shape}")
    builder = DiagramBuilder()
    observed = LinearSystem(A_a, B_a, C_a, np.zeros((C_a.shape[0], B_a.shape[1])))
    # LuenbergerObserver keeps references to the observed system and its context
    observer = builder.AddNamedSystem("luenberger_observer",
                                      LuenbergerObserver(observed, observed.CreateDefaultContext(), L))
    x0 = np.asarray(x0, dtype=float)
    y_dev = AddOffset(builder, -(np.asarray(model.C, dtype=float) @ x0), "output_deviation")
    u_dev = AddOffset(builder, -np.asarray(u0, dtype=float), "input_deviation")
    builder.Connect(y_dev.get_output_port(), observer.get_observed_system_output_input_port())
    builder.Connect(u_dev.get_output_port(), observer.get_observed_system_input_input_port())
    split = builder.AddNamedSystem("state_and_disturbance", Demultiplexer([2 * N, N]))
    builder.Connect(observer.get_estimated_state_output_port(), split.get_input_port())
    state = AddOffset(builder, x0, "estimated_state")
    builder.Connect(split.get_output_port(0), state.get_input_port(0))
    builder.ExportInput(y_dev.get_input_port(0), "measured_output")
    builder.ExportInput(u_dev.get_input_port(0), "actuation")
    builder.ExportOutput(state.get_output_port(), "estimated_state")
    builder.ExportOutput(split.get_output_port(0), "estimated_deviation")
    builder.ExportOutput(split.get_output_port(1), "disturbance_estimate")
    diagram = builder.Build()
    diagram.set_name(name)
    return diagram


def _difference(builder: DiagramBuilder, a, b, name: str, negated: str):
    """``a - b`` (3) through a named ``MatrixGain`` (-I) and ``Adder``; the output port."""
    negate = builder.AddNamedSystem(negated, MatrixGain(-np.eye(N)))
    total = builder.AddNamedSystem(name, Adder(2, N))
    builder.Connect(b, negate.get_input_port())
    builder.Connect(a, total.get_input_port(0))
    builder.Connect(negate.get_output_port(), total.get_input_port(1))
    return total.get_output_port()


def AddDisturbanceCancellation(builder: DiagramBuilder, actuation, disturbance_estimate):
    """``actuation - disturbance_estimate`` [N m] (a named ``Adder`` and ``MatrixGain``): the law's command
    less the disturbance it cancels. Returns the output port."""
    return _difference(builder, actuation, disturbance_estimate, "disturbance_cancelled_actuation",
                       "minus_disturbance_estimate")


def AddWithoutFeedforward(builder: DiagramBuilder, controller: Diagram, actuation):
    """What an estimator on the frictionless model is to see of ``actuation`` [N m]: less the controller's
    friction feedforward (its ``friction_feedforward`` output), which the drivetrain's friction takes; else
    ``actuation`` itself. Fed the whole torque, a disturbance observer would take that friction for a
    disturbance and cancel it a second time. Returns the port."""
    if not controller.HasOutputPort("friction_feedforward"):
        return actuation
    return _difference(builder, actuation, controller.GetOutputPort("friction_feedforward"), "estimator_actuation",
                       "minus_friction_feedforward")


def MakeDisturbanceCancelling(controller: Diagram, observer: Diagram, *, name: str | None = None) -> Diagram:
    """The compensator form of ``controller`` with ``observer`` (:func:`MakeDisturbanceObserver`): the law on
    the estimate, less the disturbance estimate, the observer fed that command (what the margins break).

    Returns
    -------
    Diagram
        Inputs ``reference`` [rad], ``measured_output`` [rad] (and ``reference_derivatives``); outputs
        ``actuation`` [N m], ``estimated_deviation`` [rad, rad/s], ``disturbance_estimate`` [N m].
    """
    builder = DiagramBuilder()
    builder.AddSystem(controller)
    builder.AddSystem(observer)
    builder.Connect(observer.GetOutputPort("estimated_state"), controller.GetInputPort("estimated_state"))
    u = AddDisturbanceCancellation(builder, controller.GetOutputPort("actuation"),
                                   observer.GetOutputPort("disturbance_estimate"))
    builder.Connect(AddWithoutFeedforward(builder, controller, u), observer.GetInputPort("actuation"))
    builder.ExportInput(controller.GetInputPort("reference"), "reference")
    builder.ExportInput(observer.GetInputPort("measured_output"), "measured_output")
    if controller.HasInputPort("reference_derivatives"):
        builder.ExportInput(controller.GetInputPort("reference_derivatives"), "reference_derivatives")
    builder.ExportOutput(u, "actuation")
    builder.ExportOutput(observer.GetOutputPort("estimated_deviation"), "estimated_deviation")
    builder.ExportOutput(observer.GetOutputPort("disturbance_estimate"), "disturbance_estimate")
    diagram = builder.Build()
    diagram.set_name(name or f"{controller.get_name()}_disturbance_cancelling")
    return diagram


__all__ = ["AddDisturbanceCancellation", "AddWithoutFeedforward", "MakeDisturbanceCancelling", "MakeDisturbanceObserver",
           "MakeFrictionCompensated", "friction_feedforward_system"]

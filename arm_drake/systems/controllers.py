"""Controllers as small Drake diagrams with named ports.

Every controller has the input ``reference`` r [rad] (a joint-angle command,
deviation from y0) and the output ``actuation`` [N m] (absolute joint torque, report
order).  What it measures differs:

* :func:`MakeStateFeedbackController`: input ``estimated_state`` x = [q; qdot]
  [rad, rad/s] (absolute, report order); ``u = u0 + G r - K (x - x0)``.
* :func:`MakeObserverBasedController`: input ``measured_output`` = joint angles [rad]
  (absolute); Drake's ``LuenbergerObserver`` on the linear model estimates
  the deviation x_hat from (y - y0, u - u0); ``u = u0 + G r - K x_hat``.
  Extra output ``estimated_deviation`` [rad, rad/s].
* :func:`MakeIntegralController`: state feedback plus the integral of the
  tracking error, with back-calculation anti-windup under torque limits.
* :func:`MakeStateEstimator`: not a controller but a state source (inputs
  ``measured_output``, ``actuation``; outputs ``estimated_state``, ``estimated_deviation``) for any state-feedback
  controller, with the report's observer gain or the Kalman filter's.

The operating point (x0, u0) is zero for a linear plant in deviation
coordinates and the gravity-compensated equilibrium on the nonlinear arm
(report erratum E3).  Which controller a design runs as is its kind's choice
(:mod:`arm_drake.systems.kinds`).  Only Drake systems are used (``MatrixGain``, ``Adder``,
``ConstantVectorSource``, ``LinearSystem``, ``LuenbergerObserver``, ``Integrator``,
``Saturation``), each named.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.estimators import LuenbergerObserver
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    Adder,
    ConstantVectorSource,
    LinearSystem,
    MatrixGain,
)

from ..design.placement import StateFeedbackDesign
from ..errors import DesignError


def AddOffset(builder: DiagramBuilder, offset, name: str):
    """An ``Adder`` named ``name`` whose input 0 plus ``offset`` (a named constant source) is its output."""
    offset = np.asarray(offset, dtype=float)
    source = builder.AddNamedSystem(f"{name}_offset", ConstantVectorSource(offset))
    adder = builder.AddNamedSystem(name, Adder(2, offset.size))
    builder.Connect(source.get_output_port(), adder.get_input_port(1))
    return adder


def _control_law(builder: DiagramBuilder, design: StateFeedbackDesign, offset):
    """u = G r - K x + offset: returns (reference input, x input, u output) ports."""
    m = design.G.shape[0]
    prescaler = builder.AddNamedSystem("prescaler_G", MatrixGain(design.G))
    feedback = builder.AddNamedSystem("feedback_minus_K", MatrixGain(-design.K))
    u0_source = builder.AddNamedSystem("u0_feedforward", ConstantVectorSource(np.asarray(offset, dtype=float)))
    control_sum = builder.AddNamedSystem("control_sum", Adder(3, m))
    builder.Connect(prescaler.get_output_port(), control_sum.get_input_port(0))
    builder.Connect(feedback.get_output_port(), control_sum.get_input_port(1))
    builder.Connect(u0_source.get_output_port(), control_sum.get_input_port(2))
    return prescaler.get_input_port(), feedback.get_input_port(), control_sum.get_output_port()


def MakeStateFeedbackController(design: StateFeedbackDesign, x0, u0, name: str = "state_feedback") -> Diagram:
    """u = u0 + G r - K (x - x0).

    Parameters
    ----------
    design : StateFeedbackDesign
        K (3x6) and G (3x3).
    x0 : array_like (6,)
        Operating state [rad, rad/s].
    u0 : array_like (3,)
        Torque at the operating point [N m].

    Returns
    -------
    Diagram
        Inputs ``reference`` [rad], ``estimated_state`` [rad, rad/s]; output ``actuation`` [N m].
        The operating point enters as one constant, ``u0 + K x0`` (the
        ``u0_feedforward`` source): one adder fewer on the simulation's hot path.

    Examples
    --------
    >>> import numpy as np, arm_drake as ad
    >>> sf = ad.StateFeedbackDesign(K=np.ones((3, 6)), G=np.eye(3), poles=np.zeros(6))
    >>> ctrl = ad.MakeStateFeedbackController(sf, np.zeros(6), [1.0, 2.0, 3.0])
    >>> ctx = ctrl.CreateDefaultContext()
    >>> _ = ctrl.GetInputPort("reference").FixValue(ctx, [0.1, 0.0, 0.0])
    >>> _ = ctrl.GetInputPort("estimated_state").FixValue(ctx, np.zeros(6))
    >>> ctrl.GetOutputPort("actuation").Eval(ctx).round(3).tolist()
    [1.1, 2.0, 3.0]
    """
    builder = DiagramBuilder()
    offset = np.asarray(u0, dtype=float) + design.K @ np.asarray(x0, dtype=float)
    r_in, x_in, u_out = _control_law(builder, design, offset)
    builder.ExportInput(r_in, "reference")
    builder.ExportInput(x_in, "estimated_state")
    builder.ExportOutput(u_out, "actuation")
    diagram = builder.Build()
    diagram.set_name(name)
    return diagram


def _add_luenberger(builder: DiagramBuilder, L, model, x0, u0):
    """Drake's ``LuenbergerObserver`` on ``model`` fed (y - y0, u - u0): returns (observer, y input, u input)."""
    A, B, C = (np.asarray(v, dtype=float) for v in (model.A, model.B, model.C))
    observed = LinearSystem(A, B, C, np.zeros((C.shape[0], B.shape[1])))
    # LuenbergerObserver keeps references to the observed system and its context.
    observer = builder.AddNamedSystem(
        "luenberger_observer", LuenbergerObserver(observed, observed.CreateDefaultContext(), np.asarray(L, float))
    )
    y_dev = AddOffset(builder, -(C @ np.asarray(x0, dtype=float)), "output_deviation")
    u_dev = AddOffset(builder, -np.asarray(u0, dtype=float), "input_deviation")
    builder.Connect(y_dev.get_output_port(), observer.get_observed_system_output_input_port())
    builder.Connect(u_dev.get_output_port(), observer.get_observed_system_input_input_port())
    return observer, y_dev.get_input_port(0), u_dev.get_input_port(0)


def MakeObserverBasedController(design: StateFeedbackDesign, L, model, *, x0, u0,
                                name: str = "observer_based_controller") -> Diagram:
    """u = u0 + G r - K x_hat, with Drake's ``LuenbergerObserver`` on ``model``'s (A, B, C).

    The observer is fed the controller's own command u (the report's Eq20).
    For a loop whose torque is limited, :func:`MakeStateEstimator` feeding a
    state-feedback controller lets the observer see the applied torque instead.

    Parameters
    ----------
    design : StateFeedbackDesign
    L : array_like (6, 3)
        Observer gain: eig(A - L C) are the observer poles.
    model : LinearModel
        The linear model the observer runs (deviation coordinates).
    x0, u0 : array_like
        Operating point; y0 = C x0.

    Returns
    -------
    Diagram
        Inputs ``reference`` [rad], ``measured_output`` [rad]; outputs ``actuation`` [N m], ``estimated_deviation``
        [rad, rad/s] (estimated deviation from x0).  The observer's continuous
        state is the estimate: set it through the ``luenberger_observer``
        subsystem's context.

    Examples
    --------
    >>> import numpy as np, arm_drake as ad
    >>> s = ad.default_scenario()
    >>> model = ad.linear_model(s, "eq15", "report")
    >>> comp = ad.design_controller(model, s.design)
    >>> ctrl = ad.MakeObserverBasedController(comp.sf, comp.L, model, x0=np.zeros(6), u0=np.zeros(3))
    >>> sorted(ctrl.get_output_port(i).get_name() for i in range(ctrl.num_output_ports()))
    ['actuation', 'estimated_deviation']
    """
    builder = DiagramBuilder()
    r_in, dx_in, u_out = _control_law(builder, design, u0)
    observer, y_in, u_in = _add_luenberger(builder, L, model, x0, u0)
    builder.Connect(u_out, u_in)
    builder.Connect(observer.get_estimated_state_output_port(), dx_in)
    builder.ExportInput(r_in, "reference")
    builder.ExportInput(y_in, "measured_output")
    builder.ExportOutput(u_out, "actuation")
    builder.ExportOutput(observer.get_estimated_state_output_port(), "estimated_deviation")
    diagram = builder.Build()
    diagram.set_name(name)
    return diagram


def MakeStateEstimator(L, model, x0, u0, *, name: str = "state_estimator") -> Diagram:
    """A Luenberger observer (any gain: pole placement or the Kalman filter's) as a state source.

    Parameters
    ----------
    L : array_like (6, 3)
        Observer gain.
    model : LinearModel
        The linear model it runs (deviation coordinates).
    x0, u0 : array_like
        Operating point; y0 = C x0.

    Returns
    -------
    Diagram
        Inputs ``measured_output`` [rad] (measured, absolute) and ``actuation`` [N m] (the applied
        torque, absolute); outputs ``estimated_state`` = x0 + x_hat [rad, rad/s], for a
        state-feedback controller, and ``estimated_deviation`` (the deviation estimate).  Its
        continuous state, in the ``luenberger_observer`` subsystem, is x_hat.
        No direct feedthrough: the estimate is a state, so feeding it the
        torque its own output produced forms no algebraic loop.

    Examples
    --------
    >>> import numpy as np, arm_drake as ad
    >>> s = ad.default_scenario()
    >>> model = ad.linear_model(s, "drake", "equilibrium")
    >>> L = ad.observer_gain(model, ad.Kalman(), ad.design_controller(model, s.design).sf, noise=s.noise).L
    >>> est = ad.MakeStateEstimator(L, model, model.x0, model.u0)
    >>> [est.get_input_port(i).get_name() for i in range(2)], est.num_continuous_states()
    (['measured_output', 'actuation'], 6)
    """
    builder = DiagramBuilder()
    observer, y_in, u_in = _add_luenberger(builder, L, model, x0, u0)
    state = AddOffset(builder, x0, "estimated_state")
    builder.Connect(observer.get_estimated_state_output_port(), state.get_input_port(0))
    builder.ExportInput(y_in, "measured_output")
    builder.ExportInput(u_in, "actuation")
    builder.ExportOutput(state.get_output_port(), "estimated_state")
    builder.ExportOutput(observer.get_estimated_state_output_port(), "estimated_deviation")
    diagram = builder.Build()
    diagram.set_name(name)
    return diagram


def MakeObserverCompensator(controller: Diagram, estimator: Diagram, *, name: str | None = None) -> Diagram:
    """Any state-feedback ``controller`` acting on ``estimator``'s estimate, the estimator fed the controller's
    own command: the report's compensator form (Eq20) for a law that is not affine.

    Parameters
    ----------
    controller : Diagram
        Inputs ``reference`` [rad], ``estimated_state`` [rad, rad/s] (and optionally
        ``reference_derivatives``), output ``actuation`` [N m] (a kind's controller).
    estimator : Diagram
        :func:`MakeStateEstimator`: inputs ``measured_output``, ``actuation``, outputs ``estimated_state``, ``estimated_deviation``.

    Returns
    -------
    Diagram
        Inputs ``reference`` [rad], ``measured_output`` [rad] (and ``reference_derivatives``); outputs ``actuation`` [N m],
        ``estimated_deviation`` [rad, rad/s]. Named ``<controller>_observer_compensator`` by default.
    """
    builder = DiagramBuilder()
    law = builder.AddSystem(controller)
    est = builder.AddSystem(estimator)
    builder.Connect(est.GetOutputPort("estimated_state"), law.GetInputPort("estimated_state"))
    builder.Connect(law.GetOutputPort("actuation"), est.GetInputPort("actuation"))  # its own command, as in Eq20
    builder.ExportInput(law.GetInputPort("reference"), "reference")
    if law.HasInputPort("reference_derivatives"):
        builder.ExportInput(law.GetInputPort("reference_derivatives"), "reference_derivatives")
    builder.ExportInput(est.GetInputPort("measured_output"), "measured_output")
    builder.ExportOutput(law.GetOutputPort("actuation"), "actuation")
    builder.ExportOutput(est.GetOutputPort("estimated_deviation"), "estimated_deviation")
    diagram = builder.Build()
    diagram.set_name(name or f"{controller.get_name()}_observer_compensator")
    if hasattr(controller, "arm_plant"):  # a model-based law's own plant, which Drake holds by pointer only
        diagram.arm_plant = controller.arm_plant
    return diagram


def MakeIntegralController(design, C, x0, u0, *, torque_limits=None, tracking_time_s: float | None = None,
                           name: str = "integral_action") -> Diagram:
    """u = u0 + G r - K (x - x0) + Ki z, with z' = r - (y - y0) (Drake's ``Integrator``).

    With ``torque_limits`` and ``tracking_time_s`` the controller limits its
    own command (a Drake ``Saturation``, u_sat) and integrates
    z' = r - (y - y0) + Ki^-1 (u_sat - u) / T_t: back-calculation anti-windup
    (Astrom and Hagglund), which drives the integral term Ki z towards the value
    at which the command sits at the limit instead of letting it grow while the
    torque cannot follow.  Its output ``actuation`` stays the command before the
    limits, as every controller's: the loop's own ``torque_saturation`` limits
    what the plant receives (``applied_actuation``).

    Parameters
    ----------
    design : IntegralDesign
        K, G and Ki (Ki must be invertible for anti-windup).
    C : array_like (3, 6)
        y = C x.
    x0, u0 : array_like
        Operating point; y0 = C x0.
    torque_limits : array_like (3,), optional
        +- limits [N m] on the absolute torque.
    tracking_time_s : float, optional
        T_t [s], > 0.

    Returns
    -------
    Diagram
        Inputs ``reference`` [rad], ``estimated_state`` [rad, rad/s]; output ``actuation`` [N m].
        Its continuous state is z [rad s], zero at the start.

    Examples
    --------
    >>> import numpy as np, arm_drake as ad
    >>> s = ad.load_scenario(scenario_name="Integral")
    >>> model = ad.linear_model(s, "drake", "equilibrium")
    >>> sf = ad.design_controller(model, s.design).sf
    >>> ctrl = ad.MakeIntegralController(sf, model.C, model.x0, model.u0, torque_limits=[9, 9, 1.6],
    ...                                  tracking_time_s=sf.tracking_time_s)
    >>> ctrl.get_name(), ctrl.num_continuous_states()
    ('integral_action_anti_windup', 3)
    """
    from pydrake.systems.primitives import Integrator, Saturation

    builder = DiagramBuilder()
    C = np.asarray(C, dtype=float)
    x0 = np.asarray(x0, dtype=float)
    p = C.shape[0]
    anti_windup = torque_limits is not None and tracking_time_s is not None
    offset = np.asarray(u0, dtype=float) + design.K @ x0
    prescaler = builder.AddNamedSystem("prescaler_G", MatrixGain(design.G))
    feedback = builder.AddNamedSystem("feedback_minus_K", MatrixGain(-design.K))
    minus_y = builder.AddNamedSystem("minus_C", MatrixGain(-C))
    y0_source = builder.AddNamedSystem("y0", ConstantVectorSource(C @ x0))
    error = builder.AddNamedSystem("tracking_error", Adder(4 if anti_windup else 3, p))
    integrator = builder.AddNamedSystem("error_integrator", Integrator(p))
    integral_gain = builder.AddNamedSystem("integral_gain_Ki", MatrixGain(design.Ki))
    u0_source = builder.AddNamedSystem("u0_feedforward", ConstantVectorSource(offset))
    control_sum = builder.AddNamedSystem("control_sum", Adder(4, design.G.shape[0]))
    builder.Connect(minus_y.get_output_port(), error.get_input_port(1))
    builder.Connect(y0_source.get_output_port(), error.get_input_port(2))
    builder.Connect(error.get_output_port(), integrator.get_input_port())
    builder.Connect(integrator.get_output_port(), integral_gain.get_input_port())
    for k, src in enumerate((prescaler, feedback, integral_gain, u0_source)):
        builder.Connect(src.get_output_port(), control_sum.get_input_port(k))
    u_out = control_sum.get_output_port()
    if anti_windup:
        Ki = np.asarray(design.Ki, dtype=float)
        if np.linalg.matrix_rank(Ki) < Ki.shape[0]:
            raise DesignError("design.controller: anti-windup needs an invertible Ki; set anti_windup: false")
        limits = np.asarray(torque_limits, dtype=float)
        sat = builder.AddNamedSystem("command_saturation", Saturation(-limits, limits))
        builder.Connect(u_out, sat.get_input_port())
        # (u_sat - u): the part of the command the limits cut off
        excess = builder.AddNamedSystem("saturation_excess", Adder(2, limits.size))
        minus_u = builder.AddNamedSystem("minus_command", MatrixGain(-np.eye(limits.size)))
        builder.Connect(u_out, minus_u.get_input_port())
        builder.Connect(sat.get_output_port(), excess.get_input_port(0))
        builder.Connect(minus_u.get_output_port(), excess.get_input_port(1))
        back = builder.AddNamedSystem("back_calculation", MatrixGain(np.linalg.inv(Ki) / float(tracking_time_s)))
        builder.Connect(excess.get_output_port(), back.get_input_port())
        builder.Connect(back.get_output_port(), error.get_input_port(3))
    builder.ExportInput(prescaler.get_input_port(), "reference")
    builder.ConnectInput("reference", error.get_input_port(0))
    builder.ExportInput(feedback.get_input_port(), "estimated_state")
    builder.ConnectInput("estimated_state", minus_y.get_input_port())
    builder.ExportOutput(u_out, "actuation")
    diagram = builder.Build()
    diagram.set_name(name + ("_anti_windup" if anti_windup else ""))
    return diagram

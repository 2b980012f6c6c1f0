"""Controllers as small Drake diagrams with named ports.

Every controller has the input ``reference`` r [rad] (a joint-angle command,
deviation from y0) and the output ``u`` [N m] (absolute joint torque, report
order).  What it measures differs:

* :func:`MakeStateFeedbackController`: input ``state`` x = [q; qdot]
  [rad, rad/s] (absolute, report order); ``u = u0 + G r - K (x - x0)``.
* :func:`MakeObserverBasedController`: input ``y`` = joint angles [rad]
  (absolute); Drake's ``LuenbergerObserver`` on the linear model estimates
  the deviation x_hat from (y - y0, u - u0); ``u = u0 + G r - K x_hat``.
  Extra output ``x_hat`` [rad, rad/s].

The operating point (x0, u0) is zero for a linear plant in deviation
coordinates and the gravity-compensated equilibrium on the nonlinear arm
(seed-review E3).  Only Drake systems are used (``MatrixGain``, ``Adder``,
``ConstantVectorSource``, ``LinearSystem``, ``LuenbergerObserver``), each named.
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
        Inputs ``reference`` [rad], ``state`` [rad, rad/s]; output ``u`` [N m].
        The operating point enters as one constant, ``u0 + K x0`` (the
        ``u0_feedforward`` source): one adder fewer on the simulation's hot path.
    """
    builder = DiagramBuilder()
    offset = np.asarray(u0, dtype=float) + design.K @ np.asarray(x0, dtype=float)
    r_in, x_in, u_out = _control_law(builder, design, offset)
    builder.ExportInput(r_in, "reference")
    builder.ExportInput(x_in, "state")
    builder.ExportOutput(u_out, "u")
    diagram = builder.Build()
    diagram.set_name(name)
    return diagram


def MakeObserverBasedController(design: StateFeedbackDesign, L, model, x0, u0,
                                name: str = "observer_based_controller") -> Diagram:
    """u = u0 + G r - K x_hat, with Drake's ``LuenbergerObserver`` on ``model``'s (A, B, C).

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
        Inputs ``reference`` [rad], ``y`` [rad]; outputs ``u`` [N m], ``x_hat``
        [rad, rad/s] (estimated deviation from x0).  The observer's continuous
        state is the estimate: set it through the ``luenberger_observer``
        subsystem's context.
    """
    builder = DiagramBuilder()
    r_in, dx_in, u_out = _control_law(builder, design, u0)
    A, B, C = (np.asarray(v, dtype=float) for v in (model.A, model.B, model.C))
    observed = LinearSystem(A, B, C, np.zeros((C.shape[0], B.shape[1])))
    # LuenbergerObserver keeps references to the observed system and its context.
    observer = builder.AddNamedSystem(
        "luenberger_observer", LuenbergerObserver(observed, observed.CreateDefaultContext(), np.asarray(L, float))
    )
    y0 = C @ np.asarray(x0, dtype=float)
    y_dev = AddOffset(builder, -y0, "output_deviation")
    u_dev = AddOffset(builder, -np.asarray(u0, dtype=float), "input_deviation")
    builder.Connect(y_dev.get_output_port(), observer.get_observed_system_output_input_port())
    builder.Connect(u_out, u_dev.get_input_port(0))
    builder.Connect(u_dev.get_output_port(), observer.get_observed_system_input_input_port())
    builder.Connect(observer.get_estimated_state_output_port(), dx_in)
    builder.ExportInput(r_in, "reference")
    builder.ExportInput(y_dev.get_input_port(0), "y")
    builder.ExportOutput(u_out, "u")
    builder.ExportOutput(observer.get_estimated_state_output_port(), "x_hat")
    diagram = builder.Build()
    diagram.set_name(name)
    return diagram


def MakeStateFeedbackControllerFor(design, C, x0, u0) -> tuple[Diagram, bool]:
    """The state-feedback controller a design needs: with integral action when it has ``Ki``.

    Returns
    -------
    controller : Diagram
        Inputs ``reference``, ``state``; output ``u``.
    affine : bool
        Whether u is the report's affine ``u0 + G r - K (x - x0)`` (no state of its own).
    """
    if design.Ki is not None:
        return MakeIntegralController(design, C, x0, u0), False
    return MakeStateFeedbackController(design, x0, u0), True


def MakeIntegralController(design, C, x0, u0, name: str = "integral_action") -> Diagram:
    """u = u0 + G r - K (x - x0) + Ki z, with z' = r - (y - y0) (Drake's ``Integrator``).

    Parameters
    ----------
    design : IntegralDesign
        K, G and Ki.
    C : array_like (3, 6)
        y = C x.
    x0, u0 : array_like
        Operating point; y0 = C x0.

    Returns
    -------
    Diagram
        Inputs ``reference`` [rad], ``state`` [rad, rad/s]; output ``u`` [N m].
        Its continuous state is z [rad s], zero at the start.
    """
    from pydrake.systems.primitives import Integrator

    builder = DiagramBuilder()
    C = np.asarray(C, dtype=float)
    x0 = np.asarray(x0, dtype=float)
    offset = np.asarray(u0, dtype=float) + design.K @ x0
    prescaler = builder.AddNamedSystem("prescaler_G", MatrixGain(design.G))
    feedback = builder.AddNamedSystem("feedback_minus_K", MatrixGain(-design.K))
    minus_y = builder.AddNamedSystem("minus_C", MatrixGain(-C))
    y0_source = builder.AddNamedSystem("y0", ConstantVectorSource(C @ x0))
    error = builder.AddNamedSystem("tracking_error", Adder(3, C.shape[0]))
    integrator = builder.AddNamedSystem("error_integrator", Integrator(C.shape[0]))
    integral_gain = builder.AddNamedSystem("integral_gain_Ki", MatrixGain(design.Ki))
    u0_source = builder.AddNamedSystem("u0_feedforward", ConstantVectorSource(offset))
    control_sum = builder.AddNamedSystem("control_sum", Adder(4, design.G.shape[0]))
    builder.Connect(minus_y.get_output_port(), error.get_input_port(1))
    builder.Connect(y0_source.get_output_port(), error.get_input_port(2))
    builder.Connect(error.get_output_port(), integrator.get_input_port())
    builder.Connect(integrator.get_output_port(), integral_gain.get_input_port())
    for k, src in enumerate((prescaler, feedback, integral_gain, u0_source)):
        builder.Connect(src.get_output_port(), control_sum.get_input_port(k))
    builder.ExportInput(prescaler.get_input_port(), "reference")
    builder.ConnectInput("reference", error.get_input_port(0))
    builder.ExportInput(feedback.get_input_port(), "state")
    builder.ConnectInput("state", minus_y.get_input_port())
    builder.ExportOutput(control_sum.get_output_port(), "u")
    diagram = builder.Build()
    diagram.set_name(name)
    return diagram

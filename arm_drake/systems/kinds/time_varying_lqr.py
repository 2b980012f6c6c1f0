"""Time-varying LQR along the trajectory: Drake's ``FiniteHorizonLinearQuadraticRegulator`` on the arm's plant.

About the nominal motion x_d(t) = [q_d; qdot_d] and the torques u_d(t) that make the nominal arm follow it
exactly (Drake's inverse dynamics, ``CalcInverseDynamics``), Drake integrates the Riccati equation of the
arm linearized along the motion backward from the trajectory's end; the final cost is the steady LQR's at
the last waypoint (S of ``LinearQuadraticRegulator`` there), so past the end the gain is that LQR's and the
hold is the LQR at the final pose. The controller applies ``u = u_d(t) - K(t) (x - x_d(t))``.

With no trajectory (a step, a disturbance about the operating point) the kind is its linear equivalent, the
infinite-horizon LQR at the operating point with the report's prescaler: a time-varying LQR about a fixed
point with a long horizon is that LQR.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ...config import Lqr, TimeVaryingLqr
from ...errors import ModelError
from ...model.linearize import EquilibriumLinearizer
from ...model.plant import MakeArmPlant, arm_indexing
from ...design.placement import StateFeedbackDesign
from ..controllers import MakeStateFeedbackController
from .lqr import design as lqr_design
from .lqr import entries as lqr_entries
from .registry import ControllerKind

#: Spacing of the nominal motion's samples [s]: states as cubic Hermite segments (exact derivatives at the
#: knots), torques as first-order holds.
NOMINAL_PERIOD_S = 0.002


@dataclass(frozen=True, kw_only=True)
class TimeVaryingLqrDesign(StateFeedbackDesign):
    """The LQR at the operating point (K, G: what the kind is without a trajectory) and its weights.

    Attributes
    ----------
    Q_diagonal : tuple of 6 float
    R_diagonal : tuple of 3 float
    """

    Q_diagonal: tuple = (1.0,) * 6
    R_diagonal: tuple = (0.1,) * 3


def nominal_motion(arm, trajectory, *, plant=None):
    """(x_d, u_d): the nominal states [q; qdot] and the torques [N m] that make the arm follow ``trajectory``,
    as Drake ``PiecewisePolynomial`` s in the plant's order, sampled every :data:`NOMINAL_PERIOD_S` (on
    ``plant``, a plant of ``arm`` already built, or a new one)."""
    from pydrake.multibody.tree import MultibodyForces
    from pydrake.trajectories import PiecewisePolynomial

    plant = MakeArmPlant(arm) if plant is None else plant
    ctx = plant.CreateDefaultContext()
    idx = arm_indexing(plant)
    P, V = idx.state_matrix(), idx.velocity_matrix()
    t0, t1 = trajectory.start_time(), trajectory.end_time()
    t = np.linspace(t0, t1, max(2, int(np.ceil((t1 - t0) / NOMINAL_PERIOD_S)) + 1))
    q = trajectory.vector_values(t)
    v = trajectory.derivative(1).vector_values(t)
    a = trajectory.derivative(2).vector_values(t)
    X = P.T @ np.vstack([q, v])
    Xdot = P.T @ np.vstack([v, a])
    U = np.empty((3, t.size))
    forces = MultibodyForces(plant)
    # the actuation that produces the generalized forces (the arm is fully actuated: B is invertible)
    to_actuation = np.linalg.inv(plant.MakeActuationMatrix())
    for k in range(t.size):
        plant.SetPositionsAndVelocities(ctx, X[:, k])
        plant.CalcForceElementsContribution(ctx, forces)
        U[:, k] = to_actuation @ plant.CalcInverseDynamics(ctx, V.T @ a[:, k], forces)
    return PiecewisePolynomial.CubicHermite(t, X, Xdot), PiecewisePolynomial.FirstOrderHold(t, U)


def MakeTimeVaryingLqrController(design, *, arm, trajectory, name: str = "time_varying_lqr"):
    """Drake's finite-horizon LQR along ``trajectory`` (q_d(t) [rad]) on a plant of ``arm``, in report order.

    Ports: inputs ``reference`` [rad] (q_d - q0, unused: the regulator follows its own copy of the motion in
    time), ``estimated_state`` ([q; qdot] [rad, rad/s]); output ``actuation`` [N m].
    """
    from pydrake.systems.controllers import (
        FiniteHorizonLinearQuadraticRegulatorOptions,
        LinearQuadraticRegulator,
        MakeFiniteHorizonLinearQuadraticRegulator,
    )
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import MatrixGain, PassThrough

    if arm is None:
        raise ModelError("arm: a time-varying LQR linearizes the arm along its motion; expected the arm's parameters")
    lin = EquilibriumLinearizer(arm)  # one plant for the nominal motion, the final pose and the regulator
    plant, idx = lin.plant, lin.indexing
    P, S = idx.state_matrix(), idx.actuation_matrix()
    Q, R = np.diag(design.Q_diagonal), np.diag(design.R_diagonal)
    x_d, u_d = nominal_motion(arm, trajectory, plant=plant)
    q_end = np.asarray(trajectory.value(trajectory.end_time())).ravel()
    _, A, B = lin(q_end)
    _, S_end = LinearQuadraticRegulator(A, B, Q, R)  # the final cost: the steady LQR's at the last waypoint
    options = FiniteHorizonLinearQuadraticRegulatorOptions()
    options.x0, options.u0 = x_d, u_d
    options.Qf = P.T @ S_end @ P
    options.input_port_index = plant.get_actuation_input_port().get_index()
    context = plant.CreateDefaultContext()
    plant.get_actuation_input_port().FixValue(context, np.zeros(3))
    regulator = MakeFiniteHorizonLinearQuadraticRegulator(plant, context, trajectory.start_time(),
                                                          trajectory.end_time(), P.T @ Q @ P, S.T @ R @ S, options)
    builder = DiagramBuilder()
    reg = builder.AddNamedSystem("finite_horizon_lqr", regulator)
    state = builder.AddNamedSystem("state_to_plant_order", MatrixGain(P.T))
    builder.Connect(state.get_output_port(), reg.get_input_port(0))
    torque = builder.AddNamedSystem("torque_to_report_order", MatrixGain(S))
    builder.Connect(reg.get_output_port(0), torque.get_input_port())
    unused = builder.AddNamedSystem("reference_unused", PassThrough(3))  # its output left unconnected
    builder.ExportInput(unused.get_input_port(), "reference")
    builder.ExportInput(state.get_input_port(), "estimated_state")
    builder.ExportOutput(torque.get_output_port(), "actuation")
    diagram = builder.Build()
    diagram.set_name(name)
    diagram.arm_plant = plant  # the regulator's linearizations were made on it; keep it with the controller
    return diagram


def design(model, spec: TimeVaryingLqr) -> TimeVaryingLqrDesign:
    """The LQR of ``spec``'s weights at the operating point (:mod:`.lqr`); the weights kept for the motion."""
    sf = lqr_design(model, Lqr(Q=list(spec.Q), R=list(spec.R)))
    fields = {f.name: getattr(sf, f.name) for f in dataclasses.fields(sf)}
    fields["placement"] = sf.placement + "; along a trajectory: Drake's FiniteHorizonLinearQuadraticRegulator"
    return TimeVaryingLqrDesign(**fields, Q_diagonal=tuple(spec.Q), R_diagonal=tuple(spec.R))


def make_controller(design, *, C, x0, u0, torque_limits=None, arm=None, trajectory=None):
    """:func:`MakeTimeVaryingLqrController` along ``trajectory``; without one, the LQR's affine law."""
    if trajectory is None:
        return MakeStateFeedbackController(design, x0, u0, name="time_varying_lqr")
    return MakeTimeVaryingLqrController(design, arm=arm, trajectory=trajectory)


def entries(model, spec, sf) -> dict:
    """The weights and the steady Riccati equation's residual at the operating point."""
    return lqr_entries(model, Lqr(Q=list(spec.Q), R=list(spec.R)), sf)


KIND = ControllerKind(name="time_varying_lqr", schema=TimeVaryingLqr, design=design, make_controller=make_controller,
                      affine=False, entries=entries, needs_arm=True, needs_trajectory=True)

"""Computed torque: Drake's ``InverseDynamicsController`` on the arm's own plant.

``u = M(q) (qddot_d + kd (qdot_d - qdot) + kp (q_d - q)) + c(q, qdot) + g(q)``:
on the nominal arm the tracking error of each joint obeys
``e'' + kd e' + kp e = 0``, whatever the pose. The gains come from the report's
pole pattern: joint k gets pole pair k (``-alpha_k +- j w_k``: ``kd = 2 alpha_k``,
``kp = alpha_k^2 + w_k^2``; a real pair ``-alpha_k, -1.5 alpha_k``: ``kd = 2.5
alpha_k``, ``kp = 1.5 alpha_k^2``). Its controller has the standard ports plus
``reference_derivatives`` (qdot_d, qddot_d), fed by a trajectory or held at 0
for a step.

``K`` of its design is the linear equivalent on the model at the operating
point (``A - B K`` has the error dynamics' poles), so the linear analyses
(poles, margins) see the loop the nonlinear controller makes there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import AffineSystem, Demultiplexer, MatrixGain, Multiplexer

from ...config import ComputedTorque
from ...design.placement import StateFeedbackDesign, pole_imaginary_parts, prescaler, report_poles
from ...errors import ModelError
from ...model.plant import MakeArmPlant, arm_indexing
from .registry import ControllerKind


@dataclass(frozen=True, kw_only=True)
class ComputedTorqueDesign(StateFeedbackDesign):
    """The joint gains and their linear equivalent ``K``.

    Attributes
    ----------
    kp, kd : ndarray (3,)
        Position [1/s^2] and velocity [1/s] gains of the error dynamics e'' + kd e' + kp e = 0.
    """

    kp: np.ndarray | None = None
    kd: np.ndarray | None = None


def gains_from_poles(poles) -> tuple[np.ndarray, np.ndarray]:
    """(kp, kd) of three second-order error equations with the pole pairs ``poles`` (6, pairs in order)."""
    p = np.asarray(poles, dtype=complex).reshape(3, 2)
    kd = -(p[:, 0] + p[:, 1]).real
    kp = (p[:, 0] * p[:, 1]).real
    return kp, kd


def design(model, spec: ComputedTorque) -> ComputedTorqueDesign:
    """kp, kd from the report's pattern; ``K`` the linear loop at the operating point with those error poles."""
    poles = report_poles(spec.alpha, pole_imaginary_parts(model.A))
    kp, kd = gains_from_poles(poles)
    A, B = np.asarray(model.A, dtype=float), np.asarray(model.B, dtype=float)
    B2 = B[3:]
    # A - B K = [[0, I], [-diag(kp), -diag(kd)]]: K = B2^-1 [A21 + diag(kp), A22 + diag(kd)]
    K = np.linalg.solve(B2, np.hstack([A[3:, :3] + np.diag(kp), A[3:, 3:] + np.diag(kd)]))
    Acl = A - B @ K
    return ComputedTorqueDesign(K=K, G=prescaler(Acl, B, model.C), poles=np.linalg.eigvals(Acl),
                                alpha=tuple(spec.alpha), placement="computed torque (InverseDynamicsController)",
                                kp=kp, kd=kd)


def MakeComputedTorqueController(design: ComputedTorqueDesign, *, x0, u0, arm, name: str = "computed_torque"):
    """Drake's ``InverseDynamicsController`` on a plant of ``arm``, in the report's signal order.

    Ports: inputs ``reference`` (q_d - q0 [rad], 3), ``reference_derivatives``
    (qdot_d [rad/s], qddot_d [rad/s^2], 6), ``estimated_state`` ([q; qdot] [rad, rad/s],
    6); output ``actuation`` [N m] (3).
    """
    if arm is None:
        raise ModelError("arm: computed torque builds the arm's own plant; expected the arm's parameters")
    plant = MakeArmPlant(arm)
    S = arm_indexing(plant).state_selector  # x_report = S x_plant
    Sq, Sv = S[:3, :plant.num_positions()], S[3:, plant.num_positions():]
    builder = DiagramBuilder()
    # the gains per joint in the plant's order (S is a permutation)
    idc = builder.AddNamedSystem("inverse_dynamics_controller", InverseDynamicsController(
        plant, kp=Sq.T @ design.kp, ki=np.zeros(3), kd=Sv.T @ design.kd, has_reference_acceleration=True))
    desired = builder.AddNamedSystem("desired_signals", Multiplexer([3, 6]))
    x0 = np.asarray(x0, dtype=float)
    # [r; qdot_d; qddot_d] -> [desired state (plant order); desired acceleration (plant order)], q_d = q0 + r
    D = np.zeros((9, 9))
    D[:3, :3], D[3:6, 3:6], D[6:, 6:] = Sq.T, Sv.T, Sv.T
    y0 = np.concatenate([Sq.T @ x0[:3], np.zeros(6)])
    to_plant = builder.AddNamedSystem("to_plant_order", AffineSystem(
        A=np.zeros((0, 0)), B=np.zeros((0, 9)), f0=np.zeros(0), C=np.zeros((9, 0)), D=D, y0=y0))
    builder.Connect(desired.get_output_port(), to_plant.get_input_port())
    split = builder.AddNamedSystem("desired_split", Demultiplexer([6, 3]))
    builder.Connect(to_plant.get_output_port(), split.get_input_port())
    builder.Connect(split.get_output_port(0), idc.get_input_port_desired_state())
    builder.Connect(split.get_output_port(1), idc.get_input_port_desired_acceleration())
    state = builder.AddNamedSystem("state_to_plant_order", MatrixGain(S.T))
    builder.Connect(state.get_output_port(), idc.get_input_port_estimated_state())
    torque = builder.AddNamedSystem("torque_to_report_order", MatrixGain(Sv))
    builder.Connect(idc.get_output_port_control(), torque.get_input_port())
    builder.ExportInput(desired.get_input_port(0), "reference")
    builder.ExportInput(desired.get_input_port(1), "reference_derivatives")
    builder.ExportInput(state.get_input_port(), "estimated_state")
    builder.ExportOutput(torque.get_output_port(), "actuation")
    diagram = builder.Build()
    diagram.set_name(name)
    diagram.arm_plant = plant  # the controller holds its model of the arm alive (Drake keeps a pointer to it)
    return diagram


def make_controller(design, *, C, x0, u0, torque_limits=None, arm=None):
    """:func:`MakeComputedTorqueController` (the loop's torque limits act after it)."""
    return MakeComputedTorqueController(design, x0=x0, u0=u0, arm=arm)


def entries(model, spec, sf) -> dict:
    """The joint gains."""
    return {"kp": sf.kp, "kd": sf.kd}


KIND = ControllerKind(name="computed_torque", schema=ComputedTorque, design=design, make_controller=make_controller,
                      affine=False, entries=entries, needs_arm=True, accepts_estimate=False)

"""Design on the drivetrain's own model: the elastic arm linearized by Drake, 12 states
``[q; theta_m; qdot; w_m]`` (links' angles, motors' angles, their rates; joint side), and the loop of a
design made on it, with an observer of those 12 states from the encoders' angles.

The model is Drake's ``Linearize`` of the same plant the loop runs (:func:`~arm_drake.AddDrivetrainArm`), kept
to what has a slope at rest: the springs (a play's mesh stiffness beyond it) and the viscous friction. The
Coulomb friction, the play and the motors' limits act on the arm the design then runs on.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import MatrixGain

from ..config.drivetrain import Drivetrain
from ..config.remedies import DRIVETRAIN_MODEL_KINDS
from ..design.lqr import lqr_gain
from ..design.observer import design_observer
from ..design.placement import StateFeedbackDesign, place_gain, prescaler
from ..errors import DesignError, ModelError
from ..model.linearize import LinearModel, gravity_torque
from .closed_loop import AddClosedLoop, ExportClosedLoopPorts
from .controllers import MakeObserverBasedController
from .diagrams import ControlDiagram
from .drivetrain import AddDrivetrainArm, link_side_arm

N = 3
#: The encoders' angles the observer reads: rows of the 12-state model.
MEASURED_ANGLES = {"motor": [3, 4, 5], "link": [0, 1, 2], "both": [0, 1, 2, 3, 4, 5]}


def smooth_drivetrain(d: Drivetrain) -> Drivetrain:
    """What the linear model keeps of ``d``: its springs and its viscous friction."""
    if not d.elastic():
        raise ModelError("arm.drivetrain.joint_stiffness_Nm_per_rad: the drivetrain's model has the motors and "
                         "the links as separate inertias; expected elastic joints (a stiffness)")
    return Drivetrain(viscous_friction_Nm_s_per_rad=list(d.viscous_friction_Nm_s_per_rad),
                      joint_stiffness_Nm_per_rad=list(d.joint_stiffness_Nm_per_rad))


def drivetrain_linear_model(arm, q0) -> LinearModel:
    """The elastic arm linearized by Drake at rest at ``q0`` (links there, motors where they hold them).

    Returns
    -------
    LinearModel
        12 states (q, theta_m, qdot, w_m, in rad and rad/s); ``C`` the links' angles; ``u0`` = g(q0) [N m] (the
        links' gravity, which the springs carry); ``source`` ``drivetrain``.

    Raises
    ------
    ModelError
        For rigid joints.
    """
    from pydrake.systems.primitives import Linearize

    smooth = dataclasses.replace(arm, drivetrain=smooth_drivetrain(arm.drivetrain))
    builder = DiagramBuilder()
    parts = AddDrivetrainArm(builder, smooth, encoders="link")
    builder.ExportInput(parts["actuation"], "actuation")
    builder.ExportInput(parts["external_torque"], "external_torque")
    builder.ExportOutput(parts["two_mass_state"], "two_mass_state")
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    q0 = np.asarray(q0, dtype=float)
    parts["init"](parts["plant"].GetMyMutableContextFromRoot(ctx),
                  parts["motor_inertia"].GetMyMutableContextFromRoot(ctx), np.concatenate([q0, np.zeros(N)]))
    u0 = gravity_torque(link_side_arm(arm), q0)
    diagram.GetInputPort("actuation").FixValue(ctx, u0)
    diagram.GetInputPort("external_torque").FixValue(ctx, np.zeros(N))
    lin = Linearize(diagram, ctx, input_port_index=diagram.GetInputPort("actuation").get_index(),
                    output_port_index=diagram.GetOutputPort("two_mass_state").get_index(),
                    equilibrium_check_tolerance=1e-6)
    A, B, C = lin.A(), lin.B(), lin.C()
    # the symbolic systems' constant states (z' = 0, never read) drop out: keep the states the output reads
    kept = np.flatnonzero(np.any(C != 0, axis=0))
    T = C[:, kept]
    if T.shape != (4 * N, 4 * N):
        raise ModelError(f"the drivetrain's model: expected 12 states, got {T.shape[1]}")  # a builder's bug
    Tinv = np.linalg.inv(T)
    A12 = T @ A[np.ix_(kept, kept)] @ Tinv
    B12 = T @ B[kept]
    x0 = diagram.GetOutputPort("two_mass_state").Eval(ctx)
    return LinearModel(A=A12, B=B12, C=np.hstack([np.eye(N), np.zeros((N, 3 * N))]), D=np.zeros((N, N)),
                       q0=x0[:2 * N].copy(), v0=np.zeros(2 * N), u0=np.asarray(u0, dtype=float),
                       f0_=np.zeros(4 * N), source="drivetrain", at="equilibrium",
                       note="Drake Linearize of the elastic arm (springs and viscous friction) at rest at q0")


def drivetrain_design(model12: LinearModel, kind: str, *, spec, rigid: StateFeedbackDesign, rigid_model,
                      spring_damping: float = 0.02) -> StateFeedbackDesign:
    """The state feedback of ``kind`` (pole placement or LQR) on the drivetrain's model ``model12``.

    Pole placement: the rigid design's six poles (``rigid`` on ``rigid_model``: the report's pattern) and the
    three spring modes at their open-loop frequencies with damping ratio ``spring_damping`` (damping them
    harder takes gains on the deflection that the arm's nonlinearity turns into offsets). LQR: the
    kind's weights, ``Q`` on the links' angles and rates, none on the motors'. G makes the links' angles
    follow the reference at steady state.

    Raises
    ------
    DesignError
        For another kind, or a design that cannot be placed.
    """
    A, B = np.asarray(model12.A, dtype=float), np.asarray(model12.B, dtype=float)
    if kind == "pole_placement":
        rigid_poles = np.asarray(rigid.loop_poles(rigid_model.A, rigid_model.B))
        open_loop = np.linalg.eigvals(A)
        springs = open_loop[np.argsort(-np.abs(open_loop))][:2 * N]  # the fastest: the motors against the springs
        w = np.abs(springs)
        zeta = float(spring_damping)
        spring_poles = w * (-zeta + 1j * np.sign(springs.imag) * np.sqrt(1 - zeta ** 2))
        poles = np.concatenate([rigid_poles, spring_poles])
        K = place_gain(A, B, poles, what="the drivetrain model's poles")
    elif kind == "lqr":
        Q6 = np.asarray(spec.Q, dtype=float)
        Q = np.diag(np.concatenate([Q6[:N], np.zeros(N), Q6[N:], np.zeros(N)]))
        K, _ = lqr_gain(A, B, Q, np.diag(np.asarray(spec.R, dtype=float)))
        poles = np.linalg.eigvals(A - B @ K)
    else:
        raise DesignError(f"design_model: the kinds that design on the drivetrain's model are "
                          f"{', '.join(DRIVETRAIN_MODEL_KINDS)}; got {kind!r}")
    G = prescaler(A - B @ K, B, model12.C)
    return StateFeedbackDesign(K=K, G=G, poles=np.asarray(poles), kind=kind, placement="drivetrain model")


def measured_model(model12: LinearModel, encoders: str) -> LinearModel:
    """``model12`` measuring the encoders' angles (``motor``: theta_m, ``link``: q, ``both``: q and theta_m)."""
    rows = MEASURED_ANGLES[encoders]
    C = np.eye(4 * N)[rows]
    return dataclasses.replace(model12, C=C, D=np.zeros((len(rows), N)))


def MakeDrivetrainModelDiagram(rigid_model, model12: LinearModel, design: StateFeedbackDesign, *, arm,
                               encoders: str = "both", observer_factor: float = 5.0, torque_limits=None,
                               name: str | None = None):
    """The loop of ``design`` (made on ``model12``) on the nonlinear elastic arm: an observer of the 12
    states from the encoders' angles (poles at ``observer_factor`` x the loop's, the report's 5 by default),
    fed its own command (the report's Eq20 on the drivetrain's model).

    ``rigid_model`` gives the loop's operating point and output (the links' angles, as every loop's).

    Returns
    -------
    ControlDiagram
        ``design_model`` is ``model12`` measuring the encoders' angles; ``L`` the observer gain (12, m).
    """
    measured = measured_model(model12, encoders)
    poles = observer_factor * np.asarray(design.loop_poles(model12.A, model12.B))
    L = design_observer(measured.A, measured.C, poles)
    controller = MakeObserverBasedController(design, L, measured, x0=model12.x0, u0=model12.u0,
                                             name="drivetrain_model_compensator")
    rows = MEASURED_ANGLES[encoders]

    def measure(builder, ports):
        """The encoders' angles, from the arm's [q, theta_m, qdot, w_m]."""
        pick = builder.AddNamedSystem("encoder_angles", MatrixGain(np.eye(4 * N)[rows]))
        builder.Connect(ports.two_mass_state, pick.get_input_port())
        return pick.get_output_port()

    builder = DiagramBuilder()
    loop = AddClosedLoop(builder, controller, plant="nonlinear", model=rigid_model, arm=arm,
                         torque_limits=torque_limits, encoders="link", measure=measure)
    loop.estimate_rows = LINK_ROWS
    ExportClosedLoopPorts(builder, loop)
    diagram = builder.Build()
    diagram.set_name(name or "drivetrain_model_compensator_nonlinear")
    return ControlDiagram(diagram=diagram, loop=loop, model=rigid_model, design=design, L=L, affine_u=False,
                          design_model=measured)


#: Where the links' [q; qdot] sit in the 12-state estimate [q, theta_m, qdot, w_m].
LINK_ROWS = (0, 1, 2, 6, 7, 8)


__all__ = ["DRIVETRAIN_MODEL_KINDS", "MEASURED_ANGLES", "MakeDrivetrainModelDiagram", "drivetrain_design",
           "drivetrain_linear_model", "measured_model", "smooth_drivetrain"]

"""The arm's drivetrain as Drake systems: gearbox friction, backlash, joint elasticity and motor limits.

:func:`AddDrivetrainArm` builds the nonlinear arm with the ``arm.drivetrain`` section applied
(:func:`~arm_drake.systems.plants.AddPlant` builds every nonlinear arm with it: with every effect off it is
the ``MultibodyPlant`` behind report-order ports alone).  All signals are in the
report's joint order and in joint-side units (after the gear).

Rigid joints::

    torque command --> [motor_drive] --> MultibodyPlant (joint damping = viscous friction)
                                               ^ applied generalized force = external + coulomb_friction(qdot)

Elastic joints (Spong's reduced model: the motor's reflected inertia k_r^2 I_m is a separate body, the
rotor's gyroscopic coupling to the links is neglected, so the link side carries no rotor inertia)::

    torque command --> [motor_drive] --> [motor_inertia] --theta_m, w_m--> [gear_transmission] --spring torque--> MultibodyPlant
                                            ^  spring reaction, coulomb_friction(w_m), viscous (in its A)     ^ link state q

The encoders measure the motor side (``sensed_state``, ``encoders="motor"``), the link (``link``) or the
link's angle with the motor's velocity (``both``); ``state`` is the link's. On rigid joints the three are the
link's state itself.

The nonlinear pieces are Drake ``SymbolicVectorSystem`` s: their expressions are evaluated in C++, so a run
pays no Python callback per integrator step, and they show as named systems in the diagram.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    Adder,
    Demultiplexer,
    LinearSystem,
    MatrixGain,
    Multiplexer,
    SymbolicVectorSystem,
)

from ..config.drivetrain import Drivetrain
from ..model.plant import AddArmPlant, arm_indexing

N = 3
#: Fixed-point iterations for the links' pose at rest on elastic joints: each shrinks the error by about
#: |dg/dq| / k (under 1e-2 for any stiffness the arm's gravity does not fold), so 8 reach rounding.
FIXED_POINT_ITERATIONS = 8


def _variables(name: str, n: int = N):
    from pydrake.symbolic import Variable

    return np.array([Variable(f"{name}{i + 1}") for i in range(n)])


def stateless_symbolic_system(inputs, outputs) -> SymbolicVectorSystem:
    """A ``SymbolicVectorSystem`` computing ``outputs`` from ``inputs`` alone.

    Drake 1.51's SymbolicVectorSystem asserts it has dynamics whenever a diagram asks its subsystems for
    their time derivatives (it aborts the process), so each one carries a single constant state, z' = 0,
    which costs the integrator nothing and is never read.
    """
    from pydrake.symbolic import Expression, Variable

    z = Variable("unused_constant")
    return SymbolicVectorSystem(state=[z], input=list(inputs), dynamics=[Expression(0.0)], output=list(outputs))


def coulomb_friction_system(coulomb_Nm, stiction_velocity_rad_per_s) -> SymbolicVectorSystem:
    """Regularized Coulomb friction ``tau = -F_c tanh(w / w_s)`` per joint.

    Ports: input ``u0`` = the motor side's state [theta (3) rad, w (3) rad/s] (joint side); output ``y0`` =
    tau, friction torque [N m] (3).
    """
    from pydrake.symbolic import tanh

    th, w = _variables("theta"), _variables("w")
    out = [-float(fc) * tanh(w[i] / float(ws)) for i, (fc, ws) in enumerate(zip(coulomb_Nm, stiction_velocity_rad_per_s))]
    return stateless_symbolic_system(np.concatenate([th, w]), out)


def dead_zone(d, half_width: float):
    """``d`` less its clamp to +-``half_width``: zero inside the play, d -+ half_width outside (symbolic or float)."""
    if half_width == 0:
        return d
    return _max(d - half_width, 0.0) + _min(d + half_width, 0.0)


def transmission_system(stiffness, backlash) -> SymbolicVectorSystem:
    """The gear's torque on the link, ``k dz(theta_m - q)`` with a dead zone of the total play ``backlash``.

    Ports: input ``u0`` = [the motors' state: theta_m (3) rad, w_m (3) rad/s; the links' state: q (3) rad,
    qdot (3) rad/s]; output ``y0`` = spring torque on the links [N m] (3).
    """
    th, wm, q, qd = _variables("theta_m"), _variables("w_m"), _variables("q"), _variables("qdot")
    out = [float(k) * dead_zone(th[i] - q[i], 0.5 * float(b)) for i, (k, b) in enumerate(zip(stiffness, backlash))]
    return stateless_symbolic_system(np.concatenate([th, wm, q, qd]), out)


def _min(a, b):
    from pydrake.symbolic import Expression, min as smin

    return smin(a, b) if isinstance(a, Expression) or isinstance(b, Expression) else min(a, b)


def _max(a, b):
    from pydrake.symbolic import Expression, max as smax

    return smax(a, b) if isinstance(a, Expression) or isinstance(b, Expression) else max(a, b)


def motor_limits(motor, gear_ratios, w):
    """(tau_min, tau_max) [N m], lists of 3, each joint's motor can give at joint-side speed ``w`` [rad/s].

    The voltage limit through the back-EMF, ``k_r Kt (+-V - Kt k_r w) / R``, within the current limit
    ``+-k_r Kt I_max`` (floats or symbolic expressions).  Beyond the no-load speed the two bounds cross;
    the current limit then holds the lower one no higher than the upper.
    """
    lo, hi = [], []
    for i in range(N):
        k, kt, r = float(gear_ratios[i]), float(motor.torque_constant_Nm_per_A[i]), float(motor.resistance_ohm[i])
        v, imax = float(motor.voltage_limit_V[i]), float(motor.current_limit_A[i])
        emf = kt * k * w[i]
        top = _min(k * kt * imax, k * kt * (v - emf) / r)
        bottom = _max(-k * kt * imax, k * kt * (-v - emf) / r)
        lo.append(_min(bottom, top))
        hi.append(top)
    return lo, hi


def motor_drive_system(motor, gear_ratios) -> SymbolicVectorSystem:
    """The motors and their amplifiers: the commanded joint torque clamped to the torque-speed limits.

    Ports: input ``u0`` = [torque command (3) N m, the motor side's state: theta (3) rad, w (3) rad/s, joint
    side]; output ``y0`` =
    [applied joint torque (3) N m, motor current (3) A, terminal voltage (3) V], where the current is
    ``tau / (k_r Kt)`` and the voltage ``R i + Kt k_r w``.
    """
    tau, th, w = _variables("tau_cmd"), _variables("theta"), _variables("w")
    lo, hi = motor_limits(motor, gear_ratios, w)
    applied = [_min(_max(tau[i], lo[i]), hi[i]) for i in range(N)]
    current = [applied[i] / (float(gear_ratios[i]) * float(motor.torque_constant_Nm_per_A[i])) for i in range(N)]
    voltage = [float(motor.resistance_ohm[i]) * current[i]
               + float(motor.torque_constant_Nm_per_A[i]) * float(gear_ratios[i]) * w[i] for i in range(N)]
    return stateless_symbolic_system(np.concatenate([tau, th, w]), [*applied, *current, *voltage])


def motor_side_inertias(arm) -> np.ndarray:
    """J_i = k_r,i^2 I_m,i [kg m^2]: each motor's reflected rotor inertia, at the joint side."""
    return np.asarray(arm.gear_ratios, dtype=float) ** 2 * np.asarray(arm.rotor_inertias, dtype=float)


def link_side_arm(arm):
    """The arm the elastic model's ``MultibodyPlant`` holds: the links alone, no rotor inertia, no drivetrain."""
    return dataclasses.replace(arm, rotor_inertias=[0.0] * N, drivetrain=Drivetrain())


def static_deflection(drivetrain, spring_torque) -> np.ndarray:
    """theta_m - q [rad] at which each gear transmits ``spring_torque`` [N m] (the play taken up on its side)."""
    k = np.asarray(drivetrain.joint_stiffness_Nm_per_rad, dtype=float)
    tau = np.asarray(spring_torque, dtype=float)
    return tau / k + np.sign(tau) * 0.5 * np.asarray(drivetrain.backlash_rad, dtype=float)


def _mux(builder, name, ports, sizes):
    mux = builder.AddNamedSystem(name, Multiplexer(list(sizes)))
    for i, port in enumerate(ports):
        builder.Connect(port, mux.get_input_port(i))
    return mux.get_output_port()


#: Where the encoders sit (``implementation.encoders``).
ENCODERS = ("motor", "link", "both")


def AddDrivetrainArm(builder: DiagramBuilder, arm, *, with_scene_graph: bool = False,
                     encoders: str = "motor") -> dict:
    """The nonlinear arm with ``arm.drivetrain`` applied (see the module docstring), its encoders on the
    ``encoders`` side (``motor``, ``link`` or ``both``: the link's angle, the motor's velocity).

    Returns
    -------
    dict
        ``plant`` (the MultibodyPlant), ``scene_graph``, ``actuation`` (input: the torque command [N m]),
        ``external_torque`` (input [N m]), ``state`` and ``sensed_state`` (outputs, report order [rad,
        rad/s]), ``selector`` (x_report = selector x_plant), ``applied_torque`` (output [N m]: what the
        motors give, or None), ``motor_current`` [A] and ``motor_voltage`` [V] (outputs or None), ``init``
        (``init(plant_context, motor_context_or_None, x_report)``) and ``motor_inertia`` (the elastic
        model's motor system, or None), ``two_mass_state`` (on elastic joints: (q, theta_m, qdot, w_m, in rad
        and rad/s), the state of :func:`~arm_drake.systems.drivetrain_model.drivetrain_linear_model`; else
        None).
    """
    if encoders not in ENCODERS:
        raise ValueError(f"encoders: expected one of {', '.join(ENCODERS)}, got {encoders!r}")  # a caller's bug
    d = arm.drivetrain
    elastic = d.elastic()
    plant_arm = link_side_arm(arm) if elastic else arm
    damping = None if elastic or not any(d.viscous_friction_Nm_s_per_rad) else d.viscous_friction_Nm_s_per_rad
    plant, scene_graph = AddArmPlant(builder, plant_arm, with_scene_graph=with_scene_graph, joint_damping=damping)
    index = arm_indexing(plant)
    Sx, Su = index.state_selector, index.actuator_selector
    to_plant = builder.AddNamedSystem("to_plant_actuation", MatrixGain(Su))  # u_plant = Su u_report
    # generalized forces map like velocities: tau_plant = V^T tau_report
    to_forces = builder.AddNamedSystem("to_plant_generalized_force", MatrixGain(index.velocity_matrix().T))
    to_report = builder.AddNamedSystem("plant_state_to_report", MatrixGain(Sx))
    builder.Connect(to_plant.get_output_port(), plant.get_actuation_input_port())
    builder.Connect(to_forces.get_output_port(), plant.get_applied_generalized_force_input_port())
    builder.Connect(plant.get_state_output_port(), to_report.get_input_port())
    link_state = to_report.get_output_port()

    motor_sys = None
    if elastic:
        J = motor_side_inertias(arm)
        b = np.asarray(d.viscous_friction_Nm_s_per_rad, dtype=float)
        coulomb = any(d.coulomb_friction_Nm)
        A = np.block([[np.zeros((N, N)), np.eye(N)], [np.zeros((N, N)), -np.diag(b / J)]])
        Jinv = np.diag(1.0 / J)
        # inputs: the motors' torque, the gear's spring torque (its reaction slows the motor), coulomb friction
        Bcols = [Jinv, -Jinv] + ([Jinv] if coulomb else [])
        B = np.vstack([np.zeros((N, N * len(Bcols))), np.hstack(Bcols)])
        motor_sys = builder.AddNamedSystem("motor_inertia", LinearSystem(A, B, np.eye(2 * N), np.zeros((2 * N, B.shape[1]))))
        motor_state = motor_sys.get_output_port()
        gear = builder.AddNamedSystem("gear_transmission", transmission_system(d.joint_stiffness_Nm_per_rad, d.backlash_rad))
        builder.Connect(_mux(builder, "gear_transmission_inputs", [motor_state, link_state], (2 * N, 2 * N)),
                        gear.get_input_port())
        builder.Connect(gear.get_output_port(), to_plant.get_input_port())
        motor_inputs = [None, gear.get_output_port()]
        external = to_forces.get_input_port()
    else:
        motor_state = link_state
        coulomb = any(d.coulomb_friction_Nm)
        external = to_forces.get_input_port()
        motor_inputs = None
    friction_port = None
    if coulomb:
        friction = builder.AddNamedSystem("coulomb_friction", coulomb_friction_system(
            d.coulomb_friction_Nm, d.stiction_velocity_rad_per_s))
        builder.Connect(motor_state, friction.get_input_port())  # the gear's friction sees the motor side
        friction_port = friction.get_output_port()
        if not elastic:  # on a rigid joint the gear's friction acts on the joint itself, beside the outside torque
            total = builder.AddNamedSystem("external_and_friction", Adder(2, N))
            builder.Connect(friction_port, total.get_input_port(1))
            builder.Connect(total.get_output_port(), to_forces.get_input_port())
            external = total.get_input_port(0)

    applied = current = voltage = None
    if d.motor is not None:
        drive = builder.AddNamedSystem("motor_drive", motor_drive_system(d.motor, arm.gear_ratios))
        command = builder.AddNamedSystem("motor_command", MatrixGain(np.eye(N)))
        builder.Connect(_mux(builder, "motor_drive_inputs", [command.get_output_port(), motor_state], (N, 2 * N)),
                        drive.get_input_port())
        split = builder.AddNamedSystem("motor_drive_outputs", Demultiplexer([N, N, N]))
        builder.Connect(drive.get_output_port(), split.get_input_port())
        applied, current, voltage = (split.get_output_port(i) for i in range(3))
        actuation = command.get_input_port()
    else:
        actuation = None
    if elastic:
        if actuation is None:
            passthrough = builder.AddNamedSystem("motor_command", MatrixGain(np.eye(N)))
            actuation, motor_torque = passthrough.get_input_port(), passthrough.get_output_port()
        else:
            motor_torque = applied
        motor_inputs[0] = motor_torque
        if friction_port is not None:
            motor_inputs.append(friction_port)
        builder.Connect(_mux(builder, "motor_inertia_inputs", motor_inputs, (N,) * len(motor_inputs)),
                        motor_sys.get_input_port())
    else:
        if actuation is None:
            actuation = to_plant.get_input_port()
        else:
            builder.Connect(applied, to_plant.get_input_port())

    if not elastic or encoders == "link":
        sensed = link_state  # on rigid joints the motor's state is the link's: one port, whichever side
    elif encoders == "motor":
        sensed = motor_state
    else:  # dual encoders: the link's angle, the motor's velocity
        link_split = builder.AddNamedSystem("link_state_split", Demultiplexer([N, N]))
        motor_split = builder.AddNamedSystem("motor_state_split", Demultiplexer([N, N]))
        builder.Connect(link_state, link_split.get_input_port())
        builder.Connect(motor_state, motor_split.get_input_port())
        sensed = _mux(builder, "dual_encoders", [link_split.get_output_port(0), motor_split.get_output_port(1)],
                      (N, N))

    two_mass = None
    if elastic:  # [q; theta_m; qdot; w_m]: the state of the drivetrain's own linear model (drivetrain_model.py)
        link_parts = builder.AddNamedSystem("two_mass_link_split", Demultiplexer([N, N]))
        motor_parts = builder.AddNamedSystem("two_mass_motor_split", Demultiplexer([N, N]))
        builder.Connect(link_state, link_parts.get_input_port())
        builder.Connect(motor_state, motor_parts.get_input_port())
        two_mass = _mux(builder, "two_mass_state", [link_parts.get_output_port(0), motor_parts.get_output_port(0),
                                                    link_parts.get_output_port(1), motor_parts.get_output_port(1)],
                        (N, N, N, N))

    def init(plant_context, motor_context, x_report) -> None:
        x_report = np.asarray(x_report, dtype=float)
        if motor_context is None:
            plant.SetPositionsAndVelocities(plant_context, Sx.T @ x_report)
            return
        if encoders != "motor":
            # x_report is the links' state (what a link encoder reads): the motors at rest where the gears
            # hold those links against gravity, theta_m = q + deflection(g(q))
            plant.SetPositionsAndVelocities(plant_context, Sx.T @ x_report)
            g = -index.velocity_matrix() @ plant.CalcGravityGeneralizedForces(plant_context)
            motor_context.SetContinuousState(np.concatenate([x_report[:N] + static_deflection(d, g), x_report[N:]]))
            return
        # x_report is what the encoders read: the motors there, at rest, and the links where the gears hold
        # them against gravity, q = theta_m - deflection(g(q)) (a fixed point: the deflection is small)
        theta = x_report[:N]
        q = theta.copy()
        for _ in range(FIXED_POINT_ITERATIONS):
            plant.SetPositionsAndVelocities(plant_context, Sx.T @ np.concatenate([q, x_report[N:]]))
            g = -index.velocity_matrix() @ plant.CalcGravityGeneralizedForces(plant_context)
            q = theta - static_deflection(d, g)
        plant.SetPositionsAndVelocities(plant_context, Sx.T @ np.concatenate([q, x_report[N:]]))
        motor_context.SetContinuousState(x_report)

    return {"plant": plant, "scene_graph": scene_graph, "actuation": actuation, "external_torque": external,
            "state": link_state, "sensed_state": sensed, "two_mass_state": two_mass, "selector": Sx,
            "applied_torque": applied,
            "motor_current": current, "motor_voltage": voltage, "init": init, "motor_inertia": motor_sys}


__all__ = ["ENCODERS", "AddDrivetrainArm", "coulomb_friction_system", "dead_zone", "link_side_arm", "motor_drive_system",
           "motor_limits", "motor_side_inertias", "static_deflection", "stateless_symbolic_system", "transmission_system"]

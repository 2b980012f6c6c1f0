"""Disturbance rejection: a joint-torque disturbance on the closed loop held at its operating point.

The loop (designed at the gravity-compensated equilibrium for the nonlinear
arm) starts at rest with a zero reference; the scenario's disturbance (step,
pulse or sine, from a Drake ``TrajectorySource``) drives its
``torque_disturbance`` input. Per joint: the peak deviation, the recovery
time (the time after the disturbance starts from which the deviation stays
within 2 % of its peak around where it comes to rest, MATLAB's settling
definition), the deviation at the end of the record, and for a step the
true steady offset: the closed loop's equilibrium under the constant torque,
solved on the nonlinear arm's static balance (:func:`static_offset`), beside
the linear prediction ``-C (A - B K)^-1 B d`` (which holds where the offset
stays small: the stiff designs, not a soft LQR's 0.09 rad).

Both come from the controller that runs, for every kind: the prediction from
its Drake linearization at the operating point (K of an affine law, K - dg/dq
of gravity compensation, integral action's integrator as a state), the static
offset from its own torque law evaluated on the arm at rest.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config.schema import Scenario
from ..errors import SimulationError
from ..model.plant import MakeArmPlant, dynamics_terms
from ..systems.diagrams import MakeClosedLoopDiagram, MakeLoopController
from ..systems.linearized import LinearizeController, closed_loop_matrices
from ..systems.plants import operating_point
from .metrics import step_metrics
from .sections import loop_sections
from .simulate import run_step

#: Relative tolerance of the static balance's solution (its residual, against the torques involved).
STATIC_RTOL = 1e-10


@dataclass(kw_only=True)
class JointDisturbanceMetrics:
    """Per joint, from the record: peak deviation [rad], recovery time [s] (None if not recovered), the
    deviation at the end of the record [rad] and whether it recovered."""

    peak_deviation_rad: list
    recovery_time_s: list
    final_deviation_rad: list
    recovered: list


def disturbance_metrics(run, start_s: float, shape: str, rest=None) -> JointDisturbanceMetrics:
    """Metrics of a disturbance run (``run.y`` is the deviation from y0).

    ``rest`` (3,) is where each joint comes to rest: the true steady offset of
    a step, 0 after a pulse; without it, the record's last value is taken (a
    loop still moving at the end then reads as settled near where it is).
    """
    keep = run.t >= start_s
    t, Y = run.t[keep] - start_s, run.y[:, keep]
    peak, rec, final, ok = [], [], [], []
    for j in range(Y.shape[0]):
        yfinal = 0.0 if shape == "pulse" else (None if rest is None else float(rest[j]))
        m = step_metrics(t, Y[j], target=0.0, yfinal=yfinal)
        recovered = shape != "sine" and m.settled
        peak.append(float(np.max(np.abs(Y[j]))))
        rec.append(m.settling_time_s if recovered else None)
        final.append(float(abs(Y[j, -1])))
        ok.append(bool(recovered))
    return JointDisturbanceMetrics(peak_deviation_rad=peak, recovery_time_s=rec, final_deviation_rad=final,
                                   recovered=ok)


def _torque(disturbance, m: int = 3) -> np.ndarray:
    d = np.zeros(m)
    d[disturbance.joint - 1] = disturbance.torque_Nm
    return d


def _running(model, design, plant_kind: str, arm):
    """The controller ``design`` runs on ``plant_kind`` (no observer) and its linearization at the point."""
    made = MakeLoopController(model, design, plant=plant_kind, arm=arm)
    x0, _ = operating_point(model, plant_kind)
    return made.controller, LinearizeController(made.controller, measurement=x0)


def predicted_steady_state(model, design, disturbance, *, plant_kind: str = "nonlinear", arm=None) -> np.ndarray:
    """Linear prediction of a step disturbance's steady output deviation (signed) [rad].

    ``-C_y A_cl^-1 B_d d`` of the linear model closed by the controller that runs, linearized at the
    operating point (:func:`~arm_drake.systems.linearized.closed_loop_matrices`): ``-C (A - B K)^-1 B d``
    for an affine law; with integral action the integrator drives the output back (zero up to rounding).
    ``arm`` is needed by a model-based kind.
    """
    return _prediction(model, _running(model, design, plant_kind, arm)[1], disturbance)


def _prediction(model, lin, disturbance) -> np.ndarray:
    Acl, Bd, Cy = closed_loop_matrices(model, lin)
    return -Cy @ np.linalg.solve(Acl, Bd @ _torque(disturbance, Bd.shape[1]))


def static_offset(model, design, arm, disturbance, *, plant_kind: str = "nonlinear"):
    """The closed loop's equilibrium output deviation under a constant joint torque d (signed) [rad].

    On the nonlinear arm the equilibrium has qdot = 0 and solves the static balance
    ``u(q) + d = g(q)`` (u the controller that runs, evaluated at the state [q; 0] with a zero reference;
    g from Drake's plant), by Newton's method from the linear prediction (scipy's ``root``); a controller
    whose own state reaches its torque (integral action) must be at rest too, so its state joins the
    unknowns. On the linear plant the equilibrium is the linear prediction itself.

    Returns
    -------
    ndarray (3,)

    Raises
    ------
    SimulationError
        When the static balance has no solution near the operating point (a
        torque the loop cannot hold the arm against).
    """
    controller, lin = _running(model, design, plant_kind, arm)
    if plant_kind == "linear":
        return _prediction(model, lin, disturbance)
    return _static_offset(model, arm, disturbance, controller, lin)


def _static_offset(model, arm, disturbance, controller, lin) -> np.ndarray:
    """:func:`static_offset` on the nonlinear arm for the running ``controller`` and its linearization."""
    from scipy.optimize import root  # lazy: scipy.optimize, only for a step disturbance's offset

    plant = MakeArmPlant(arm)
    context = plant.CreateDefaultContext()
    q0, u0 = np.asarray(model.q0, dtype=float), np.asarray(model.u0, dtype=float)
    d = _torque(disturbance, u0.size)
    n = q0.size
    zero = np.zeros(n)
    ctx = controller.CreateDefaultContext()
    controller.GetInputPort("reference").FixValue(ctx, np.zeros(3))
    if controller.HasInputPort("reference_derivatives"):
        controller.GetInputPort("reference_derivatives").FixValue(ctx, np.zeros(6))
    stateful = not lin.has_inert_state()  # an inert state (computed torque's unused integrator) is left alone
    derivatives = controller.AllocateTimeDerivatives()

    def balance(z):
        q = z[:n]
        controller.GetInputPort("estimated_state").FixValue(ctx, np.concatenate([q, zero]))
        if stateful:
            ctx.SetContinuousState(z[n:])
        u = controller.GetOutputPort("actuation").Eval(ctx)
        residual = u + d - dynamics_terms(plant, context, q, zero)[2]
        if not stateful:
            return residual
        controller.CalcTimeDerivatives(ctx, derivatives)
        return np.concatenate([residual, derivatives.CopyToVector()])

    Acl, Bd, _ = closed_loop_matrices(model, lin)
    linear = -np.linalg.solve(Acl, Bd @ d)  # the linear loop's equilibrium: plant state and controller state
    start = np.concatenate([q0 + linear[:n], linear[6:] if stateful else []])
    sol = root(balance, start, method="hybr", options={"xtol": 1e-13})
    scale = max(1.0, float(np.max(np.abs(u0))), abs(disturbance.torque_Nm))
    if not sol.success or np.max(np.abs(balance(sol.x))) > STATIC_RTOL * scale:
        raise SimulationError(f"disturbance.torque_Nm: the loop has no equilibrium near its operating point under "
                              f"{disturbance.torque_Nm:g} N m on joint {disturbance.joint} ({sol.message})")
    return np.asarray(model.C, dtype=float)[:, :n] @ (sol.x[:n] - q0)


def disturbance_entry(model, sf, scenario: Scenario, plant_kind: str):
    """Run the scenario's disturbance on ``sf``'s loop; returns (the ``disturbance`` object, the StepRun).

    Keys: ``peak_deviation_rad``, ``recovery_time_s``, ``recovered`` and
    ``final_deviation_rad`` (|y| at the end of the record) per joint; for a step
    also ``steady_state_offset_rad`` (signed: the closed loop's equilibrium,
    :func:`static_offset`), ``steady_state_error_rad`` (its magnitude),
    ``settled_by_end`` (the record's end within the 2 % band of that offset)
    and ``predicted_steady_state_rad`` (signed, the linear prediction); after a
    pulse the offset is 0; a sine has none (null).
    """
    d, sim = scenario.disturbance, scenario.simulation
    cd = MakeClosedLoopDiagram(model, sf, plant=plant_kind, arm=scenario.arm, disturbance=d, t_final=sim.t_final,
                               torque_limits=loop_sections(scenario, plant_kind)["torque_limits"])
    run = run_step(cd, 1, 0.0, sim.t_final, simulator_config=sim.simulator, log_period=sim.log_period,
                   divergence_bound=sim.divergence_bound)
    offset = predicted = None
    if d.shape == "step":  # the running controller built and linearized once for both
        controller, lin = _running(model, sf, plant_kind, scenario.arm)
        predicted = _prediction(model, lin, d)
        offset = predicted if plant_kind == "linear" else _static_offset(model, scenario.arm, d, controller, lin)
    elif d.shape == "pulse":
        offset = np.zeros(3)
    met = disturbance_metrics(run, d.start_s, d.shape, rest=offset)
    entry = {"joint": d.joint, "shape": d.shape, "torque_Nm": d.torque_Nm, "start_s": d.start_s,
             "peak_deviation_rad": met.peak_deviation_rad, "recovery_time_s": met.recovery_time_s,
             "recovered": met.recovered, "final_deviation_rad": met.final_deviation_rad,
             "steady_state_offset_rad": None if offset is None else offset.tolist(),
             "steady_state_error_rad": None if offset is None else np.abs(offset).tolist()}
    entry["settled_by_end"] = None  # unknown without the offset it would settle to
    if offset is not None:
        y_end = run.y[:, -1]
        band = 0.02 * np.maximum(np.asarray(met.peak_deviation_rad), 1e-12)
        entry["settled_by_end"] = [bool(v) for v in np.abs(y_end - offset) <= band]
    if predicted is not None:
        entry["predicted_steady_state_rad"] = predicted.tolist()
    return entry, run


def model_entry(model) -> dict:
    """The ``model`` object of the JSON contract: the linearization the designs used, its source and point."""
    return {"A": model.A, "B": model.B, "C": model.C, "x0": model.x0, "u0": model.u0, "source": model.source,
            "at": model.at}

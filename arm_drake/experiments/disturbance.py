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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import SimulationError
from ..model.plant import MakeArmPlant, dynamics_terms
from ..systems.diagrams import MakeClosedLoopDiagram
from ..systems.kinds import controller_kind
from .metrics import step_metrics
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


def predicted_steady_state(model, design, disturbance) -> np.ndarray:
    """Linear prediction of a step disturbance's steady output deviation (signed) [rad].

    ``-C (A - B K)^-1 B d``; with integral action the augmented loop's (its
    integrator drives the output back: zero up to rounding).
    """
    A, B, C = (np.asarray(v, dtype=float) for v in (model.A, model.B, model.C))
    d = _torque(disturbance, B.shape[1])
    if design.Ki is None:
        return -C @ np.linalg.solve(A - B @ design.K, B @ d)
    p = C.shape[0]
    Aa = np.block([[A - B @ design.K, B @ design.Ki], [-C, np.zeros((p, p))]])
    Ba = np.vstack([B, np.zeros((p, B.shape[1]))])
    return -np.hstack([C, np.zeros((p, p))]) @ np.linalg.solve(Aa, Ba @ d)


def static_offset(model, design, arm, disturbance, *, plant_kind: str = "nonlinear"):
    """The closed loop's equilibrium output deviation under a constant joint torque d (signed) [rad].

    On the nonlinear arm with the report's affine law u = u0 - K (x - x0) the
    equilibrium has qdot = 0 and solves the static balance
    ``u0 - K_q (q - q0) + d = g(q)`` (g from Drake's plant), by Newton's
    method from the linear prediction (scipy's ``root``). Integral action
    drives the output to the reference, so its offset is zero wherever the
    torque can hold the arm there. On the linear plant the equilibrium is
    the linear prediction itself.

    Returns
    -------
    ndarray (3,) or None
        None for a controller of another kind (no static law to solve).

    Raises
    ------
    SimulationError
        When the static balance has no solution near the operating point (a
        torque the loop cannot hold the arm against).
    """
    if plant_kind == "linear":
        return predicted_steady_state(model, design, disturbance)
    if design.Ki is not None:
        return np.zeros(np.asarray(model.C).shape[0])
    if design.kind is not None and not controller_kind(design.kind).affine:
        return None
    from scipy.optimize import root  # lazy: scipy.optimize, only for a step disturbance's offset

    plant = MakeArmPlant(arm)
    context = plant.CreateDefaultContext()
    q0, u0 = np.asarray(model.q0, dtype=float), np.asarray(model.u0, dtype=float)
    Kq = np.asarray(design.K, dtype=float)[:, :q0.size]
    d = _torque(disturbance, u0.size)
    zero = np.zeros(q0.size)

    def balance(q):
        return u0 - Kq @ (q - q0) + d - dynamics_terms(plant, context, q, zero)[2]

    start = q0 + predicted_steady_state(model, design, disturbance)
    sol = root(balance, start, method="hybr", options={"xtol": 1e-13})
    scale = max(1.0, float(np.max(np.abs(u0))), abs(disturbance.torque_Nm))
    if not sol.success or np.max(np.abs(balance(sol.x))) > STATIC_RTOL * scale:
        raise SimulationError(f"disturbance.torque_Nm: the loop has no equilibrium near its operating point under "
                              f"{disturbance.torque_Nm:g} N m on joint {disturbance.joint} ({sol.message})")
    return np.asarray(model.C, dtype=float)[:, :q0.size] @ (sol.x - q0)


def disturbance_entry(model, sf, scenario, plant_kind: str):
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
                               torque_limits=scenario.arm.effort_limits if plant_kind == "nonlinear" else None)
    run = run_step(cd, 1, 0.0, sim.t_final, simulator_config=sim.simulator, log_period=sim.log_period,
                   divergence_bound=sim.divergence_bound)
    offset = None
    if d.shape == "step":
        offset = static_offset(model, sf, scenario.arm, d, plant_kind=plant_kind)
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
    if d.shape == "step":
        entry["predicted_steady_state_rad"] = predicted_steady_state(model, sf, d).tolist()
    return entry, run


def model_entry(model) -> dict:
    """The ``model`` object of the JSON contract: the linearization the designs used."""
    return {"A": model.A, "B": model.B, "C": model.C, "x0": model.x0, "u0": model.u0}

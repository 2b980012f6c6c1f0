"""Disturbance rejection: a joint-torque disturbance on the closed loop held at its operating point.

The loop (designed at the gravity-compensated equilibrium for the nonlinear
arm) starts at rest with a zero reference; the scenario's disturbance (step,
pulse or sine, from a Drake ``TrajectorySource``) drives its
``torque_disturbance`` input. Per joint: the peak deviation, the recovery time
(the time after the disturbance starts from which the deviation stays within
2 % of its peak, MATLAB's settling definition), and the steady-state error (the
deviation at the end of the horizon; for a step, a proportional loop keeps
one, predicted on the linear model by ``-C (A - B K)^-1 B d``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..systems.diagrams import MakeClosedLoopDiagram
from .metrics import step_metrics
from .simulate import run_step


@dataclass
class JointDisturbanceMetrics:
    """Per joint: peak deviation [rad], recovery time [s] (None if not recovered), steady-state error [rad]."""

    peak_deviation_rad: list
    recovery_time_s: list
    steady_state_error_rad: list
    recovered: list


def disturbance_metrics(run, start_s: float, shape: str) -> JointDisturbanceMetrics:
    """Metrics of a disturbance run (``run.y`` is the deviation from y0)."""
    keep = run.t >= start_s
    t, Y = run.t[keep] - start_s, run.y[:, keep]
    peak, rec, sse, ok = [], [], [], []
    for j in range(Y.shape[0]):
        # a pulse decays back to zero; a step settles at its steady-state error
        m = step_metrics(t, Y[j], target=0.0, yfinal=0.0 if shape == "pulse" else None)
        recovered = shape != "sine" and m.settled
        peak.append(float(np.max(np.abs(Y[j]))))
        rec.append(m.settling_time_s if recovered else None)
        sse.append(float(abs(Y[j, -1])))
        ok.append(bool(recovered))
    return JointDisturbanceMetrics(peak, rec, sse, ok)


def predicted_steady_state(model, design, disturbance) -> np.ndarray:
    """Linear prediction of a step disturbance's steady-state output deviation: -C (A - B K)^-1 B d."""
    d = np.zeros(model.B.shape[1])
    d[disturbance.joint - 1] = disturbance.torque_Nm
    Acl = np.asarray(model.A) - np.asarray(model.B) @ design.K
    return -np.asarray(model.C) @ np.linalg.solve(Acl, np.asarray(model.B) @ d)


def disturbance_entry(model, sf, scenario, plant_kind: str):
    """Run the scenario's disturbance on ``sf``'s loop; returns (the ``disturbance`` object, the StepRun)."""
    d, sim = scenario.disturbance, scenario.simulation
    cd = MakeClosedLoopDiagram(model, sf, plant=plant_kind, arm=scenario.arm, disturbance=d, t_final=sim.t_final,
                               torque_limits=scenario.arm.effort_limits if plant_kind == "nonlinear" else None)
    run = run_step(cd, 1, 0.0, sim.t_final, simulator_config=sim.simulator, log_period=sim.log_period,
                   divergence_bound=sim.divergence_bound)
    met = disturbance_metrics(run, d.start_s, d.shape)
    entry = {"joint": d.joint, "shape": d.shape, "torque_Nm": d.torque_Nm, "start_s": d.start_s,
             "peak_deviation_rad": met.peak_deviation_rad, "recovery_time_s": met.recovery_time_s,
             "recovered": met.recovered, "steady_state_error_rad": met.steady_state_error_rad}
    if d.shape == "step":
        # integral action: no offset on the linear model; else -C (A - B K)^-1 B d
        entry["predicted_steady_state_rad"] = (np.zeros(3) if sf.Ki is not None
                                               else np.abs(predicted_steady_state(model, sf, d))).tolist()
    return entry, run


def model_entry(model) -> dict:
    """The ``model`` object of the JSON contract: the linearization the designs used."""
    return {"A": model.A, "B": model.B, "C": model.C, "x0": model.x0, "u0": model.u0}

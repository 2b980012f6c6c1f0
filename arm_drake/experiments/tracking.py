"""The tracking experiment: each design along a large motion of the nonlinear arm.

The scenario's ``trajectory`` (joint waypoints, or tool poses turned into
joint angles by closed-form inverse kinematics) joined by minimum-jerk
quintics (:func:`~arm_drake.model.kinematics.quintic_trajectory`) drives every
design of ``trajectory.designs`` through a Drake ``TrajectorySource``. The
report's designs get q_d - q0 as their reference (their gains and gravity
torque are those of the one operating point); computed torque also gets
qdot_d and qddot_d. The arm starts at rest on the trajectory's first waypoint.

Per design: the maximum and RMS tracking error per joint, the tool's largest
distance from its desired path [m], the error at the end, and the peak
applied torque per joint against the sizing-rule limits.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..config.arm import ArmParameters
from ..config.robustness import Uncertainty
from ..config.schema import Scenario, validate_arm
from ..config.trajectory import TRACKING_LOG_PERIOD_S
from ..errors import ArmDrakeError, SimulationError, one_line
from ..model.kinematics import forward_kinematics, inverse_kinematics, quintic_trajectory
from ..model.linearize import LinearModel
from ..model.ratings import sized_effort_limits
from ..systems.diagrams import MakeClosedLoopDiagram
from .integrator import apply_simulator_config, simulator_config_of, simulator_fields
from .parallel import map_units
from .progress import progress_bar
from .robustness import sample_arm
from .sections import loop_sections
from .simulate import check_control_diagram, check_run_arguments, check_stable_loop

#: The period of the recorded signals [s] (the configuration bounds a motion's length with it).
LOG_PERIOD_S = TRACKING_LOG_PERIOD_S


def waypoints_of(scenario: Scenario) -> np.ndarray:
    """The trajectory's joint waypoints [rad] (k x 3): as given, or by inverse kinematics of the tool poses."""
    tr = scenario.trajectory
    if tr.end_effector_targets_m is None:
        return np.asarray(tr.waypoints_rad, dtype=float)
    return np.array([inverse_kinematics(t, scenario.arm.link_lengths, tr.elbow,
                                        name=f"trajectory.end_effector_targets_m[{i}]")
                     for i, t in enumerate(tr.end_effector_targets_m)])


def trajectory_of(scenario: Scenario, waypoints=None):
    """(PiecewisePolynomial of q_d, t_final [s]) of the scenario's trajectory (through ``waypoints`` when
    already resolved by :func:`waypoints_of`)."""
    W = waypoints_of(scenario) if waypoints is None else waypoints
    traj = quintic_trajectory(W, scenario.trajectory.duration_s)
    return traj, float(traj.end_time()) + scenario.trajectory.hold_s


def run_tracking(cd, trajectory, t_final: float, *, simulator_config=None, x_initial_offset=None,
                 commanded: bool = False):
    """Simulate ``cd`` (built with ``trajectory``) from rest on the trajectory's start; (t, x, u_applied) logs,
    and the commanded u as a fourth with ``commanded`` (it differs from u_applied where a limit cut it).

    Raises
    ------
    SimulationError
        When the loop is unstable on its design model (before any run), or Drake's integrator fails.
    """
    from pydrake.systems.analysis import Simulator

    check_control_diagram(cd)
    check_run_arguments(cd, t_final, TRACKING_LOG_PERIOD_S, where="run_tracking")
    check_stable_loop(cd.linear_closed_loop_poles(), cd.name, "it cannot follow a motion; its tracking errors "
                      "would not be results")
    sim = Simulator(cd.diagram)
    if simulator_config is not None:
        apply_simulator_config(simulator_config, sim)
    root = sim.get_mutable_context()
    if cd.diagram.HasInputPort("torque_disturbance"):
        cd.diagram.GetInputPort("torque_disturbance").FixValue(root, np.zeros(3))
    start = np.concatenate([np.asarray(trajectory.value(trajectory.start_time())).ravel(), np.zeros(3)])
    dx0 = start - cd.loop.x0 + (0.0 if x_initial_offset is None else np.asarray(x_initial_offset, dtype=float))
    cd.loop.set_initial_state(root, dx0)
    try:
        sim.AdvanceTo(t_final)
    except RuntimeError as exc:
        raise SimulationError(f"{cd.name}: the tracking run failed ({one_line(exc)})") from None
    logs = {k: v.FindLog(root) for k, v in cd.loggers.items()}
    out = (logs["state"].sample_times(), logs["state"].data(), logs["applied_actuation"].data())
    return (*out, logs["actuation"].data()) if commanded else out


def desired_angles(trajectory, t) -> np.ndarray:
    """q_d [rad] (3, len(t)) at times ``t``, held at the last waypoint after the trajectory ends."""
    return trajectory.vector_values(np.minimum(np.asarray(t, dtype=float), trajectory.end_time()))


def tracking_metrics(t, x, u, *, trajectory, lengths) -> dict:
    """The JSON entry of one run: errors per joint [rad], the tool's path error [m], peak torques [N m]."""
    qd = desired_angles(trajectory, t)
    e = qd - x[:3]
    tool = np.array([forward_kinematics(x[:3, k], lengths)[:2] for k in range(x.shape[1])])
    tool_d = np.array([forward_kinematics(qd[:, k], lengths)[:2] for k in range(qd.shape[1])])
    return {"max_error_rad": np.max(np.abs(e), axis=1), "rms_error_rad": np.sqrt(np.mean(e ** 2, axis=1)),
            "end_effector_max_error_m": float(np.max(np.linalg.norm(tool - tool_d, axis=1))),
            "final_error_rad": np.abs(e[:, -1]), "peak_applied_Nm": np.max(np.abs(u), axis=1)}


def run_tracking_experiment(scenario: Scenario, plant_kind: str, model, *, cases, progress: bool = False) -> tuple[dict, dict]:
    """(payload entries, runs for the figures) of the tracking experiment over ``cases``; ``progress``: a bar
    counting the designs."""
    W = waypoints_of(scenario)
    traj, t_final = trajectory_of(scenario, W)
    # the scenario's torque limits act here as on the steps (arm.effort_limits: the motors' own); the sizing
    # rule's limits only scale the figure's torques
    torque_limits = loop_sections(scenario, plant_kind)["torque_limits"]
    limits = sized_effort_limits(scenario.arm)
    designs, runs = [], {}
    bar = progress_bar(len(cases), "tracking", "design", progress)
    for case in cases:
        cd = MakeClosedLoopDiagram(model, case.sf, plant=plant_kind, arm=scenario.arm, trajectory=traj,
                                   loggers=LOG_PERIOD_S, torque_limits=torque_limits)
        t, x, u, u_cmd = run_tracking(cd, traj, t_final, simulator_config=scenario.simulation.simulator,
                                      commanded=True)
        m = tracking_metrics(t, x, u, trajectory=traj, lengths=scenario.arm.link_lengths)
        m["peak_command_Nm"] = np.max(np.abs(u_cmd), axis=1)
        m["effort_limits_Nm"] = None if torque_limits is None else list(torque_limits)
        m["peak_applied_over_limit"] = m["peak_applied_Nm"] / np.asarray(limits)
        designs.append({"name": case.name, "kind": case.kind, "tracking": m})
        runs[case.name] = (t, x, u)
        bar.update()
    bar.close()
    tr = scenario.trajectory
    payload = {"trajectory": {"waypoints_rad": W, "duration_s": tr.duration_s, "profile": tr.profile,
                              "hold_s": tr.hold_s,
                              "end_effector_targets_m": tr.end_effector_targets_m or [
                                  forward_kinematics(w, scenario.arm.link_lengths) for w in W]},
               "sizing_rule_limits_Nm": limits, "tracking_designs": designs}
    return payload, {"tracking": runs, "trajectory": traj}


@dataclass(frozen=True, kw_only=True)
class TrackingSamplesJob:
    """The tracking runs on perturbed arms, picklable (no Drake objects): designs made on the nominal arm.

    Attributes
    ----------
    arm : Arm
        Nominal parameters (what the model-based controllers believe they drive).
    uncertainty : Uncertainty
        The robustness sweep's (``robustness.uncertainty``); sample k is its sample k.
    seed : int
    model : LinearModel
    designs : tuple of (str, StateFeedbackDesign)
    waypoints : ndarray (k, 3)
    duration_s, hold_s : float
    simulator : dict
        Drake's ``SimulatorConfig`` fields.
    """

    arm: ArmParameters
    uncertainty: Uncertainty
    seed: int
    model: LinearModel
    designs: tuple
    waypoints: np.ndarray
    duration_s: float
    hold_s: float
    simulator: dict


def evaluate_tracking_samples(job: TrackingSamplesJob, ks) -> list[dict]:
    """Samples ``ks``: per sample ``k``, ``valid`` (``reason``) and per design its tracking entry or
    ``{"diverged": True}``. A pure function of its arguments (sample k is drawn from (seed, k) alone)."""
    traj = quintic_trajectory(job.waypoints, job.duration_s)
    t_final = float(traj.end_time()) + job.hold_s
    config = simulator_config_of(job.simulator)
    out = []
    for k in ks:
        arm, _, _ = sample_arm(job.arm, job.uncertainty, job.seed, k)
        rec = {"k": int(k), "valid": True, "reason": "", "designs": {}}
        try:
            validate_arm(arm)
        except ArmDrakeError as exc:  # a non-physical body: counted, not simulated
            rec["valid"], rec["reason"] = False, one_line(exc)
            out.append(rec)
            continue
        for name, sf in job.designs:
            # the plant is the sample's arm; a model-based controller keeps the nominal arm it was made for
            cd = MakeClosedLoopDiagram(job.model, sf, plant="nonlinear", arm=arm, controller_arm=job.arm,
                                       trajectory=traj, loggers=LOG_PERIOD_S, torque_limits=job.arm.effort_limits)
            try:
                t, x, u = run_tracking(cd, traj, t_final, simulator_config=config)
            except SimulationError:
                rec["designs"][name] = {"diverged": True}
                continue
            m = tracking_metrics(t, x, u, trajectory=traj, lengths=arm.link_lengths)
            rec["designs"][name] = {"diverged": False, **{key: np.asarray(v).tolist() for key, v in m.items()}}
        out.append(rec)
    return out


def summarize_tracking_samples(records: list[dict], names) -> dict:
    """Per design, over the valid samples that did not diverge: the median and the worst (largest) of each
    tracking figure, and how many diverged."""
    summary = {}
    for name in names:
        runs = [r["designs"][name] for r in records if r["valid"]]
        ok = [r for r in runs if not r["diverged"]]
        entry = {"samples": len(runs), "diverged": len(runs) - len(ok)}
        for key in ("max_error_rad", "rms_error_rad", "end_effector_max_error_m", "final_error_rad",
                    "peak_applied_Nm"):
            values = np.array([r[key] for r in ok], dtype=float)
            entry[key] = ({"median": np.median(values, axis=0), "worst": np.max(values, axis=0)} if ok else None)
        summary[name] = entry
    return summary


def run_tracking_samples(scenario: Scenario, model, cases, *, samples: int, executor, block: int = 4,
                         progress: bool = False) -> dict:
    """The tracking runs of ``cases`` on ``samples`` arms of the robustness sweep's uncertainty, mapped over
    ``executor``: the payload's ``samples`` part (``count``, ``seed``, per-design summaries, the samples);
    ``progress``: a bar counting the samples."""
    tr = scenario.trajectory
    job = TrackingSamplesJob(arm=scenario.arm,  # its effort limits clamp the perturbed arms' torques too
                             uncertainty=scenario.robustness.uncertainty, seed=scenario.robustness.seed, model=model,
                             designs=tuple((c.name, c.sf) for c in cases), waypoints=waypoints_of(scenario),
                             duration_s=tr.duration_s, hold_s=tr.hold_s,
                             simulator=simulator_fields(scenario.simulation.simulator))
    units = [list(range(a, min(a + block, samples))) for a in range(0, samples, block)]
    bar = progress_bar(samples, "tracking samples", "sample", progress)
    records = []
    for unit, part in zip(units, map_units(executor, evaluate_tracking_samples, job, units,
                                           kept="nothing of the samples is kept; run it again")):
        records += part
        bar.update(len(unit))
    bar.close()
    return {"count": samples, "seed": scenario.robustness.seed, "uncertainty": dataclasses.asdict(
                scenario.robustness.uncertainty),
            "designs": summarize_tracking_samples(records, [c.name for c in cases]), "per_sample": records}


__all__ = ["LOG_PERIOD_S", "TrackingSamplesJob", "evaluate_tracking_samples", "run_tracking_samples",
           "summarize_tracking_samples", "desired_angles", "run_tracking", "run_tracking_experiment", "tracking_metrics", "trajectory_of",
           "waypoints_of"]

"""Large motions: computed torque against the report's fixed-point design along a quintic trajectory."""

import json
import subprocess
import sys

import numpy as np
import pytest
import scipy.linalg

import arm_drake as ad
from arm_drake.experiments.suite import run_experiment, state_feedback_case
from arm_drake.experiments.tracking import run_tracking, trajectory_of


@pytest.fixture(scope="module")
def tracking():
    return run_experiment("tracking", ad.default_scenario()).payload


def test_the_json_has_the_trajectory_and_each_designs_errors(tracking):
    tr = tracking["trajectory"]
    assert {"waypoints_rad", "duration_s", "profile", "end_effector_targets_m"} <= set(tr)
    assert max(abs(np.subtract(tr["waypoints_rad"][1], tr["waypoints_rad"][0]))) >= 1.0  # a large motion
    for d in tracking["designs"]:
        assert set(d["tracking"]) >= {"max_error_rad", "rms_error_rad", "end_effector_max_error_m", "final_error_rad",
                                      "peak_applied_Nm"}
        assert len(d["tracking"]["max_error_rad"]) == 3


def test_computed_torque_starting_on_the_trajectory_tracks_it_to_integration_accuracy(tracking):
    ct = next(d for d in tracking["designs"] if d["kind"] == "computed_torque")["tracking"]
    assert max(ct["max_error_rad"]) < 1e-5 and ct["end_effector_max_error_m"] < 1e-5


def test_the_fixed_point_design_errs_at_least_ten_times_more_and_more_on_a_larger_motion(tracking):
    by = {d["kind"]: d["tracking"] for d in tracking["designs"]}
    assert max(by["pole_placement"]["max_error_rad"]) >= 10 * max(by["computed_torque"]["max_error_rad"])
    assert max(by["pole_placement"]["max_error_rad"]) > 0.1  # the gravity torque of one pose, held everywhere
    half = ad.load_scenario(text="trajectory: {waypoints_rad: [[-1.5707963, 1.5707963, 0.0], [-0.985, 1.385, -0.3]], "
                                 "designs: [pole_placement]}")
    small = run_experiment("tracking", half).payload["designs"][0]["tracking"]
    assert max(small["max_error_rad"]) < 0.6 * max(by["pole_placement"]["max_error_rad"])


def test_with_an_initial_error_the_error_obeys_its_second_order_equation():
    s = ad.default_scenario()
    model = ad.linear_model(s, "drake", "equilibrium")
    case = state_feedback_case(model, s, "computed_torque")
    traj, t_final = trajectory_of(s)
    cd = ad.MakeClosedLoopDiagram(model, case.sf, plant="nonlinear", arm=s.arm, trajectory=traj, loggers=0.005)
    dq0 = np.array([0.05, -0.03, 0.02])
    t, x, _ = run_tracking(cd, traj, t_final, simulator_config=s.simulation.simulator,
                           x_initial_offset=np.concatenate([dq0, np.zeros(3)]))
    qd = np.array([np.asarray(traj.value(min(tt, traj.end_time()))).ravel() for tt in t]).T
    e = qd - x[:3]
    kp, kd = case.sf.kp, case.sf.kd
    for j in range(3):
        F = np.array([[0.0, 1.0], [-kp[j], -kd[j]]])
        want = np.array([(scipy.linalg.expm(F * tt) @ np.array([-dq0[j], 0.0]))[0] for tt in t])
        np.testing.assert_allclose(e[j], want, atol=1e-6)


def test_end_effector_targets_and_an_unreachable_one(tmp_path):
    lengths = ad.default_scenario().arm.link_lengths
    s = ad.load_scenario(text="trajectory: {end_effector_targets_m: [[1.0, -0.5, 0.0], [1.2, 0.3, 0.2]], "
                              "designs: [computed_torque]}")
    from arm_drake.model.kinematics import forward_kinematics

    p = run_experiment("tracking", s).payload
    for w, target in zip(p["trajectory"]["waypoints_rad"], [[1.0, -0.5, 0.0], [1.2, 0.3, 0.2]]):
        np.testing.assert_allclose(forward_kinematics(w, lengths), target, atol=1e-9)
    done = subprocess.run([sys.executable, "-m", "arm_drake.cli", "experiment", "tracking", "--set",
                           "trajectory: {end_effector_targets_m: [[1.0, -0.5, 0.0], [3.0, 0.0, 0.0]]}"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stderr.strip().startswith(
        "arm-drake: error: trajectory.end_effector_targets_m[1]: (3, 0, 0) puts the wrist"), done.stderr
    assert len(done.stderr.strip().splitlines()) == 1


def test_gravity_compensated_at_the_current_pose_removes_the_final_offset(tracking):
    by = {d["kind"]: d for d in tracking["designs"]}
    fixed, gc = by["pole_placement"]["tracking"], by["gravity_compensated"]["tracking"]
    assert max(gc["final_error_rad"]) < 0.01 * max(fixed["final_error_rad"])  # no wrong pose's gravity held
    assert max(gc["max_error_rad"]) > 10 * max(by["computed_torque"]["tracking"]["max_error_rad"])  # no feedforward
    assert all(re < 0 for re, _ in by["gravity_compensated"]["closed_loop_poles"])


def test_samples_without_spread_are_the_nominal_runs_and_with_it_computed_torque_loses_its_exactness():
    two = "trajectory: {designs: [pole_placement, computed_torque]}"
    still = ad.load_scenario(text=two + "\nrobustness: {uncertainty: {link_masses: 0, motor_masses: 0, "
                                        "com_distances: 0, link_inertias: 0, rotor_inertias: 0}}")
    p = run_experiment("tracking", still, samples=2).payload
    for d in p["designs"]:
        for key in ("max_error_rad", "final_error_rad", "peak_applied_Nm"):
            np.testing.assert_allclose(d["tracking_samples"][key]["worst"], d["tracking"][key], rtol=1e-6, atol=1e-9)
    spread = run_experiment("tracking", ad.load_scenario(text=two), samples=3).payload
    by = {d["kind"]: d for d in spread["designs"]}
    ct, pp = by["computed_torque"]["tracking_samples"], by["pole_placement"]["tracking_samples"]
    assert ct["samples"] == 3 and ct["diverged"] == 0 and len(spread["samples"]["per_sample"]) == 3
    # its plant is the sample's arm, its model the nominal one: no longer exact, still far better than fixed gains
    assert max(ct["max_error_rad"]["worst"]) > 1e3 * max(by["computed_torque"]["tracking"]["max_error_rad"])
    assert max(ct["max_error_rad"]["worst"]) < 0.1 * max(pp["max_error_rad"]["median"])


def test_samples_from_the_command_line_and_where_they_do_not_apply(capsys):
    from arm_drake.cli import main

    assert main(["experiment", "tracking", "--samples", "2", "--workers", "2", "--json", "--set",
                 "trajectory: {designs: [computed_torque]}"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["samples"]["count"] == 2 and out["designs"][0]["tracking_samples"]["samples"] == 2
    for argv, message in ((["experiment", "lqr", "--samples", "2"],
                           "--samples: the tracking experiment's runs on perturbed arms; expected no --samples with lqr"),
                          (["experiment", "tracking", "--samples", "0"],
                           "--samples: expected a number of samples > 0, got 0"),
                          (["experiment", "tracking", "--workers", "2"],
                           "--workers: runs the independent work of torque-limits, compare-designs, margins, "
                           "digital, workspace, drivetrain and tracking --samples; "
                           "expected no --workers with tracking without --samples"),
                          (["experiment", "tracking", "--samples", "2", "--plant", "linear"],
                           "samples: perturbed arms are nonlinear plants; expected --plant nonlinear")):
        assert main(argv) == 2
        assert capsys.readouterr().err.strip() == f"arm-drake: error: {message}"


@pytest.mark.parametrize(("value", "field", "message"), [
    ("duration_s: 1e-200", "duration_s", "expected a segment of at least 0.001 s"),
    ("duration_s: 1e-60", "duration_s", "expected a segment of at least 0.001 s"),
    ("duration_s: 1e70", "duration_s", "expected at most 5000 s"),
    ("duration_s: 1e6", "duration_s", "expected at most 5000 s"),
    ("hold_s: 1e6", "hold_s", "expected at most 5000 s"),
])
def test_a_trajectory_is_bounded_both_ways_before_any_work(value, field, message):
    """A segment too short for Drake's breaks (it divided by zero, or aborted the interpreter) or a motion too
    long to record (it overflowed, or ran for ever) is one line naming the field."""
    with pytest.raises(ad.ConfigError, match=rf"^trajectory\.{field}: .*{message}"):
        ad.load_scenario(text=f"trajectory: {{{value}}}")
    r = subprocess.run([sys.executable, "-m", "arm_drake.cli", "experiment", "tracking", "--set",
                        f"trajectory: {{{value}}}"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and f"trajectory.{field}" in r.stderr


UNSTABLE = "design: {controller: {alpha: [-1.0, 7.5, 7.3], allow_unstable: true}}"


def test_an_unstable_loop_is_refused_before_tracking_the_map_or_the_animation():
    """Its tracking errors, its map cells and its page would be numbers that only look like results."""
    s = ad.load_scenario(text=[UNSTABLE, "trajectory: {designs: [pole_placement]}",
                               "workspace: {designs: [pole_placement], cells: [2, 2]}"])
    with pytest.raises(ad.SimulationError, match=r"the closed loop is unstable on its design model .*tracking"):
        run_experiment("tracking", s)
    with pytest.raises(ad.SimulationError, match=r"^pole_placement: the closed loop is unstable .*map's cells"):
        run_experiment("workspace", s)
    with pytest.raises(ad.SimulationError, match=r"the closed loop is unstable .*page"):
        ad.record_animation(s, "step", 1, 0.1, duration=0.2)


def test_tracking_honours_the_torque_limits_and_reports_command_and_applied():
    """Computed torque once applied far more than arm.effort_limits along the motion without a word."""
    limits = [12.0, 8.0, 2.0]
    s = ad.load_scenario(text=[f"arm: {{effort_limits: {limits}}}", "trajectory: {designs: [computed_torque]}"])
    t = run_experiment("tracking", s).payload["designs"][0]["tracking"]
    assert t["effort_limits_Nm"] == limits
    assert np.all(np.asarray(t["peak_applied_Nm"]) <= np.asarray(limits) * (1 + 1e-9))
    assert t["peak_command_Nm"][0] > limits[0]  # it asked for more than the motor gives
    free = run_experiment("tracking", ad.load_scenario(text="trajectory: {designs: [computed_torque]}"))
    f = free.payload["designs"][0]["tracking"]
    assert f["effort_limits_Nm"] is None and f["peak_command_Nm"] == pytest.approx(f["peak_applied_Nm"])
    assert max(f["max_error_rad"]) < 1e-3 < max(t["max_error_rad"])  # the limit costs it its exactness

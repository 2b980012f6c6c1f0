"""The named experiments: the JSON contract, torque limits, anti-windup, LQR and decoupling."""

import json

import numpy as np
import pytest

from arm_drake.config import load_scenario
from arm_drake.errors import ConfigError
from arm_drake.experiments.registry import Experiment, experiment_names, register_experiment
from arm_drake.experiments.suite import run_experiment
from arm_drake.report.tables import to_json

PAIR_KEYS = {"input", "output", "overshoot_pct", "settling_time_s", "settled", "steady_state_error", "peak_command_Nm_per_rad", "peak_applied_Nm_per_rad"}


@pytest.fixture(scope="module")
def compare():
    """compare-designs with every part (steps, disturbance, noise, limits) on a shorter horizon."""
    s = load_scenario(text="arm: {effort_limits: [40, 40, 20]}\nsimulation: {t_final: 4.0}")
    return json.loads(to_json(run_experiment("compare-designs", s, only=("pole_placement", "integral")).payload))


def test_compare_designs_json_contract(compare):
    r = compare
    assert r["experiment"] == "compare-designs" and r["plant"] == "nonlinear"
    assert set(r["model"]) == {"A", "B", "C", "x0", "u0", "source", "at"} and np.shape(r["model"]["A"]) == (6, 6)
    assert (r["model"]["source"], r["model"]["at"]) == ("drake", "equilibrium")  # what the designs were made on
    assert r["limits_source"] == "arm.effort_limits"
    for d in r["designs"]:
        assert {"name", "kind", "K", "G", "L", "W", "V", "closed_loop_poles", "pairs", "meets_spec",
                "disturbance", "noise", "limits"} <= set(d)
        assert all(re < 0 for re, _ in d["closed_loop_poles"])
        assert len(d["pairs"]) == 9 and all(PAIR_KEYS <= set(p) for p in d["pairs"])
        assert {"joint", "shape", "torque_Nm", "peak_deviation_rad", "recovery_time_s",
                "steady_state_error_rad"} <= set(d["disturbance"])
        assert {"rms_estimation_error", "rms_output_error", "rms_torque_Nm", "seed"} <= set(d["noise"])
        assert len(d["noise"]["rms_estimation_error"]) == 6 and len(d["noise"]["rms_torque_Nm"]) == 3
        lim = d["limits"]
        assert {"effort_Nm", "peak_applied_Nm", "time_saturated_s", "spec_met_within_limits"} <= set(lim)
        assert lim["effort_Nm"] == [40.0, 40.0, 20.0] and not lim["saturated"]
    by = {d["kind"]: d for d in r["designs"]}
    assert "Ki" in by["integral"] and by["integral"]["anti_windup"] and "Ki" not in by["pole_placement"]
    assert by["pole_placement"]["meets_spec"] == 9 and by["pole_placement"]["limits"]["spec_met_within_limits"]


def test_every_experiment_name_is_known_and_a_bad_one_is_refused():
    assert experiment_names() == ("disturbance", "integral", "lqr", "kalman", "decoupling", "torque-limits",
                                  "compare-designs", "margins", "digital", "tracking", "workspace", "drivetrain")
    with pytest.raises(ConfigError, match=r"^experiment\.name: 'lqr' is registered already"):
        register_experiment(Experiment(name="lqr", run="x:y", parts=(), summary=""))
    with pytest.raises(ConfigError, match=r"^experiment\.parts: 'plots' is not a part"):
        register_experiment(Experiment(name="new", run="x:y", parts=("plots",), summary=""))
    with pytest.raises(ConfigError, match=r"experiment: expected one of disturbance, .*, got 'nope'"):
        run_experiment("nope", load_scenario())


def test_a_limit_below_what_the_step_needs_is_never_exceeded_and_is_reported():
    # the 0.15 rad steps ask for up to ~22 N m at joint 1 and ~4 N m at joint 3
    s = load_scenario(text="arm: {effort_limits: [8, 8, 1.3]}\nsimulation: {nonlinear_step: 0.15}")
    r = run_experiment("torque-limits", s, only=("pole_placement",)).payload
    lim = r["designs"][0]["limits"]
    assert lim["saturated"] and max(lim["time_saturated_s"]) > 0.01
    for run_peak in lim["peak_applied_Nm"]:
        assert all(p <= e * (1 + 1e-12) for p, e in zip(run_peak, [8, 8, 1.3]))
    assert max(lim["peak_unlimited_Nm"][0], 0) > 8 and lim["unlimited_exceeds_limits"]
    # meets the spec on all 9 pairs without the limits, not with them; not a transient shortfall: step 1's
    # target needs more holding torque than joint 1's limit, which is named
    assert lim["meets_spec_unlimited"] == 9 and lim["meets_spec"] < 9 and not lim["spec_met_within_limits"]
    assert lim["statically_infeasible_steps"] == [1] and not lim["spec_met_only_by_exceeding_limits"]


def test_anti_windup_recovers_faster_than_without():
    s = load_scenario(text="arm: {effort_limits: [9, 9, 1.6]}")
    r = run_experiment("torque-limits", s, only=("integral", "integral_no_anti_windup")).payload
    with_aw, without = (d["limits"] for d in r["designs"])
    assert with_aw["saturated"] and without["saturated"]
    for i in (1, 2, 3):
        a = next(p for p in with_aw["pairs"] if p["input"] == p["output"] == i)
        b = next(p for p in without["pairs"] if p["input"] == p["output"] == i)
        assert a["settled"] and (not b["settled"] or a["settling_time_s"] < 0.9 * b["settling_time_s"]), (i, a, b)
        assert a["overshoot_pct"] < b["overshoot_pct"]


def test_lqr_experiment_reports_weights_and_a_riccati_residual():
    r = run_experiment("lqr", load_scenario(text="simulation: {t_final: 2.0}")).payload
    lqr = next(d for d in r["designs"] if d["kind"] == "lqr")
    assert np.allclose(np.diag(lqr["Q"]), 1.0) and np.allclose(np.diag(lqr["R"]), 0.1)
    assert lqr["riccati_residual"] < 1e-8
    assert all(re < 0 for re, _ in lqr["closed_loop_poles"])
    assert {"pairs", "peak_command_Nm"} <= set(lqr)


def test_decoupling_experiment_off_diagonal_peaks():
    lin = run_experiment("decoupling", load_scenario(), "linear").payload
    by = {d["kind"]: d for d in lin["designs"]}
    # identically zero on the linear model: what is left is the integrator's accuracy (1e-9)
    assert by["decoupling"]["off_diagonal_peak"] < 1e-8 < by["pole_placement"]["off_diagonal_peak"]
    nl = run_experiment("decoupling", load_scenario()).payload
    by = {d["kind"]: d for d in nl["designs"]}
    # on the nonlinear arm the coupling is reported: small, not zero
    assert 1e-6 < by["decoupling"]["off_diagonal_peak"] < 0.05 * by["pole_placement"]["off_diagonal_peak"]


def test_kalman_experiment_designs():
    r = run_experiment("kalman", load_scenario(text="simulation: {t_final: 2.0}")).payload
    names = [d["name"] for d in r["designs"]]
    assert names == ["pole_placement+luenberger", "pole_placement+kalman", "lqr+kalman"]
    assert r["noise"]["seed"] == 1
    e = {d["name"]: d["noise"]["rms_estimation_error_total"] for d in r["designs"]}
    assert e["pole_placement+kalman"] < e["pole_placement+luenberger"]


def test_torque_limits_on_the_linear_plant_is_refused():
    with pytest.raises(ConfigError, match=r"--plant: the torque-limits experiment limits the absolute torque"):
        run_experiment("torque-limits", load_scenario(), "linear")


def test_a_step_whose_target_needs_more_holding_torque_than_a_limit_is_named():
    # limits (8, 8, 1.3) N m and 0.15 rad steps: holding the arm at step 1's target takes more than 8 N m at
    # joint 1, computed here from the sympy model's gravity (not Drake's): that step is statically infeasible
    from arm_drake.model import symbolic
    from arm_drake.model.linearize import linear_model

    s = load_scenario(text="arm: {effort_limits: [8, 8, 1.3]}\nsimulation: {nonlinear_step: 0.15}")
    model = linear_model(s, "drake", "equilibrium")
    g = symbolic.derive("corrected", s.arm.rotor_model).g
    p = symbolic.param_vector(s.arm)
    holding = np.array([g(model.q0 + 0.15 * np.eye(3)[i], p) for i in range(3)])
    expected = [i + 1 for i in range(3) if np.any(np.abs(holding[i]) > [8, 8, 1.3])]
    assert 1 in expected and abs(holding[0][0]) > 8.0
    out = run_experiment("torque-limits", s, only=("pole_placement",)).payload
    lim = out["designs"][0]["limits"]
    assert lim["statically_infeasible_steps"] == expected
    assert np.allclose(lim["holding_torque_at_target_Nm"], holding, rtol=1e-9, atol=1e-9)
    assert lim["spec_met_only_by_exceeding_limits"] is False  # not a transient shortfall
    # at the default limits (the sizing rule: twice the worst static torque) every target can be held
    free = run_experiment("torque-limits", load_scenario(), only=("pole_placement",)).payload
    assert free["designs"][0]["limits"]["statically_infeasible_steps"] == []


def test_command_and_applied_torque_are_separate_keys_for_every_kind():
    # under limits, every controller's command (integral action's with anti-windup too) is reported before the
    # limits and the applied torque after them: applied <= command, and saturated runs show the difference
    s = load_scenario(text="arm: {effort_limits: [9, 9, 1.6]}\nsimulation: {nonlinear_step: 0.15}")
    out = run_experiment("torque-limits", s, only=("pole_placement", "integral")).payload
    amp = s.simulation.nonlinear_step
    u0 = np.array(out["model"]["u0"])
    for d in out["designs"]:
        pairs = d["limits"]["pairs"]
        for p in pairs:
            assert p["peak_applied_Nm_per_rad"] <= p["peak_command_Nm_per_rad"] + 1e-12, d["name"]
            # applied |u - u0| can exceed no limit's distance from u0
            assert p["peak_applied_Nm_per_rad"] * amp <= np.max(np.array([9, 9, 1.6]) + np.abs(u0)) + 1e-9
        assert max(p["peak_command_Nm_per_rad"] - p["peak_applied_Nm_per_rad"] for p in pairs) > 1.0, d["name"]


def test_each_design_carries_its_own_checks_under_their_own_names():
    # the Kalman filter's Riccati residual is not the LQR's; integral action says its tracking time;
    # the estimation error is reported in angles [rad] and velocities [rad/s] apart
    s = load_scenario(text="simulation: {t_final: 1.0}")
    out = run_experiment("kalman", s).payload
    by = {d["name"]: d for d in out["designs"]}
    lqr_k = by["lqr+kalman"]
    assert lqr_k["riccati_residual"] < 1e-6 and lqr_k["filter_riccati_residual"] < 1e-9
    assert lqr_k["filter_gain_vs_scipy"] < 1e-6 * max(abs(v) for row in lqr_k["L"] for v in row)
    assert "riccati_residual" not in by["pole_placement+kalman"]
    assert "filter_riccati_residual" not in by["pole_placement+luenberger"]
    noise = by["pole_placement+kalman"]["noise"]
    assert noise["rms_angle_estimation_error_rad"] == noise["rms_estimation_error"][:3]
    assert noise["rms_velocity_estimation_error_rad_s"] == noise["rms_estimation_error"][3:]
    integral = run_experiment("integral", load_scenario(), only=("integral", "integral_no_anti_windup")).payload
    ti = {d["name"]: d["tracking_time_s"] for d in integral["designs"]}
    assert ti == {"integral": 0.1, "integral_no_anti_windup": None}


def test_the_integral_experiment_defaults_show_what_anti_windup_does():
    # at the sizing rule's limits the 0.05 rad steps never saturate and anti-windup would change nothing; the
    # integral experiment's default limits (1.2 x the holding torque at q0) make the integrator wind up
    from arm_drake.model.linearize import linear_model

    s = load_scenario()
    out = run_experiment("integral", s).payload
    u0 = linear_model(s, "drake", "equilibrium").u0
    assert out["limits_source"].startswith("1.2 x the holding torque")
    by = {d["name"]: d["limits"] for d in out["designs"]}
    assert np.allclose(by["integral"]["effort_Nm"], 1.2 * np.abs(u0), rtol=1e-5)
    aw, no_aw = by["integral"], by["integral_no_anti_windup"]
    assert aw["saturated"] and no_aw["saturated"]
    assert aw["meets_spec"] > no_aw["meets_spec"] and max(aw["time_saturated_s"]) < max(no_aw["time_saturated_s"])
    # the other experiments keep the sizing rule
    assert run_experiment("torque-limits", s, only=("pole_placement",)).payload["limits_source"].startswith("sizing")


@pytest.mark.slow
def test_one_designs_failure_is_that_designs_result():
    """A design whose loop diverges is that design's result; the experiment once exited 2 for all. (Gain
    scheduling under tight limits failed here until the limits acted in the loop alone: the plant's own clamp
    made its scheduling poses non-equilibria that Drake refused to linearize.)"""
    from dataclasses import dataclass

    import arm_drake as ad

    @dataclass
    class Destabilizing:
        def validate(self, path):
            pass

    def design(model, spec):  # the LQR gain with its sign turned: every run diverges
        sf = ad.controller_kind("lqr").design(model, ad.Lqr())
        return ad.StateFeedbackDesign(K=-sf.K, G=sf.G, poles=np.linalg.eigvals(model.A + model.B @ sf.K),
                                      placement="the LQR gain, negated (a test's)")

    ad.register_controller_kind(ad.ControllerKind(name="destabilizing", schema=Destabilizing, design=design))
    try:
        s = load_scenario(text=["arm: {effort_limits: [8, 8, 1.3]}", "simulation: {nonlinear_step: 0.15}"])
        out = run_experiment("torque-limits", s, only=["pole_placement", "destabilizing", "gain_scheduled"]).payload
    finally:
        ad.unregister_controller_kind("destabilizing")
    by = {d["name"]: d for d in out["designs"]}
    assert by["destabilizing"]["status"] == "failed" and "limits" not in by["destabilizing"]
    assert by["destabilizing"]["reason"].startswith("state_feedback_nonlinear: ")
    assert by["pole_placement"]["status"] == "ok" and by["pole_placement"]["limits"]["meets_spec"] == 6
    assert by["gain_scheduled"]["status"] == "ok"
    from arm_drake.report.experiments import experiment_table

    headers, rows = experiment_table(out)
    status = {row[0]: row[1] for row in rows}
    assert headers[1] == "status" and status["destabilizing"].startswith("failed: ")
    assert status["pole_placement"] == status["gain_scheduled"] == "ok"

"""The disturbance experiment: a joint torque on the loop at rest, per design kind."""

import numpy as np
import pytest

import arm_drake as ad
from arm_drake.config import load_scenario
from arm_drake.errors import ConfigError
from arm_drake.experiments.suite import run_experiment


@pytest.fixture(scope="module")
def step_run():
    return run_experiment("disturbance", load_scenario(text="disturbance: {shape: step, joint: 1, torque_Nm: 1.0}")).payload


def _by_name(run):
    return {d["name"]: d["disturbance"] for d in run["designs"]}


def test_the_steady_offset_is_the_static_balance_solved_independently(step_run):
    # the closed loop's equilibrium under the constant torque, solved here on the sympy model's gravity (not
    # Drake's) with scipy's fsolve, equals the experiment's steady_state_offset_rad for every affine design
    from scipy.optimize import fsolve

    from arm_drake.model import symbolic
    from arm_drake.model.linearize import linear_model

    s = load_scenario(text="disturbance: {shape: step, joint: 1, torque_Nm: 1.0}")
    model = linear_model(s, "drake", "equilibrium")
    g = symbolic.derive("corrected", s.arm.rotor_model).g
    p = symbolic.param_vector(s.arm)
    d = np.array([1.0, 0.0, 0.0])
    for design in step_run["designs"]:
        e = design["disturbance"]
        Kq = np.array(design["K"])[:, :3]
        if design["kind"] == "integral":  # its integrator brings the output back
            assert max(abs(v) for v in e["steady_state_offset_rad"]) < 1e-15
            continue
        if design["kind"] == "gravity_compensated":  # g(q) - K_q (q - q0) + d = g(q): q - q0 = K_q^-1 d
            q = model.q0 + np.linalg.solve(Kq, d)
        elif design["kind"] == "computed_torque":  # M(q) (-kp (q - q0)) + g(q) + d = g(q)
            kp = np.array(design["kp"])
            B = symbolic.derive("corrected", s.arm.rotor_model).B
            q = fsolve(lambda q: B(q, p) @ (kp * (q - model.q0)) - d, model.q0, xtol=1e-13)
        elif design["kind"] == "gain_scheduled":  # its law interpolated between poses: checked by its run below
            assert e["steady_state_offset_rad"] is not None
            continue
        else:  # the affine law u0 - K_q (q - q0) + d = g(q)
            q = fsolve(lambda q: model.u0 - Kq @ (q - model.q0) + d - g(q, p), model.q0, xtol=1e-13)
        assert np.allclose(e["steady_state_offset_rad"], q - model.q0, rtol=0, atol=1e-9), design["name"]
        assert e["steady_state_error_rad"] == pytest.approx(np.abs(q - model.q0).tolist(), abs=1e-9)


def test_where_the_linear_prediction_holds(step_run):
    by = _by_name(step_run)
    for name in ("pole_placement", "decoupling"):  # stiff designs: small offsets, the prediction to 5 %
        offset, predicted = np.array(by[name]["steady_state_offset_rad"]), np.array(by[name]["predicted_steady_state_rad"])
        assert np.all(np.abs(offset - predicted) <= 0.05 * np.abs(offset) + 1e-6), (name, offset, predicted)
    # the report's LQR is soft: a 0.09 rad offset, outside the linear range; joints 2 and 3's predictions have the
    # wrong sign
    lqr = by["lqr"]
    assert lqr["steady_state_offset_rad"][0] > 0.05
    assert all(lqr["steady_state_offset_rad"][j] * lqr["predicted_steady_state_rad"][j] < 0 for j in (1, 2))
    # integral action: the linear prediction is computed on the augmented loop, zero up to rounding
    assert max(abs(v) for v in by["integral"]["predicted_steady_state_rad"]) < 1e-12


def test_the_record_ends_near_the_offset_and_a_longer_run_reaches_it():
    # the LQR loop is still moving at 6 s: its last sample is not the offset; at 40 s it is
    text = "disturbance: {shape: step, joint: 1, torque_Nm: 1.0}"
    short = _by_name(run_experiment("disturbance", load_scenario(text=text), only=("lqr",)).payload)["lqr"]
    assert abs(short["final_deviation_rad"][1] - short["steady_state_error_rad"][1]) > 1e-4
    long = _by_name(run_experiment("disturbance", load_scenario(text=text + "\nsimulation: {t_final: 40.0}"),
                                   only=("lqr",)).payload)["lqr"]
    assert np.allclose(long["final_deviation_rad"], long["steady_state_error_rad"], atol=1e-6)
    assert all(long["settled_by_end"])


def test_json_contract_and_kinds(step_run):
    assert step_run["experiment"] == "disturbance" and step_run["plant"] == "nonlinear"
    assert set(step_run["model"]) == {"A", "B", "C", "x0", "u0", "source", "at"}
    assert [d["kind"] for d in step_run["designs"]] == list(ad.controller_kinds())
    for d in step_run["designs"]:
        assert {"K", "G", "closed_loop_poles", "disturbance"} <= set(d)
        assert all(re < 0 for re, _ in d["closed_loop_poles"])
        e = d["disturbance"]
        assert {"joint", "shape", "torque_Nm", "peak_deviation_rad", "recovery_time_s", "final_deviation_rad",
                "steady_state_offset_rad", "steady_state_error_rad", "settled_by_end",
                "predicted_steady_state_rad"} <= set(e)
        assert len(e["peak_deviation_rad"]) == 3


def test_pulse_recovers_to_zero_and_sine_never_recovers():
    pulse = run_experiment("disturbance", load_scenario(text="disturbance: {shape: pulse, duration_s: 0.3}"),
                           only=("pole_placement",)).payload
    e = pulse["designs"][0]["disturbance"]
    assert all(e["recovered"]) and e["steady_state_offset_rad"] == [0.0, 0.0, 0.0]
    assert max(e["final_deviation_rad"]) < 1e-6 and e["peak_deviation_rad"][0] > 1e-3
    sine = run_experiment("disturbance", load_scenario(text="disturbance: {shape: sine, joint: 2, frequency_hz: 2}"),
                          only=("pole_placement",)).payload
    e = sine["designs"][0]["disturbance"]
    assert e["recovery_time_s"] == [None, None, None] and not any(e["recovered"])
    assert e["steady_state_offset_rad"] is None and e["steady_state_error_rad"] is None
    assert e["peak_deviation_rad"][1] > e["peak_deviation_rad"][2]  # joint 2 is the one pushed


def test_on_the_linear_plant_the_offset_is_the_prediction():
    r = run_experiment("disturbance", load_scenario(text="disturbance: {torque_Nm: -2.0, joint: 3}"), "linear",
                       only=("pole_placement", "decoupling")).payload
    for d in r["designs"]:
        e = d["disturbance"]
        # decoupling separates reference from output, not torque from the joints: B2 = M^-1 couples them,
        # so every joint moves; on the linear plant by exactly the linear prediction
        # the record's end (simulated), not the offset (the prediction itself on a linear plant)
        assert np.allclose(e["final_deviation_rad"], np.abs(e["predicted_steady_state_rad"]), rtol=1e-5, atol=1e-9), d["name"]
        assert e["peak_deviation_rad"][2] > 1e-3


@pytest.mark.parametrize("text, match", [
    ("disturbance: {joint: 4}", r"disturbance\.joint: expected 1, 2 or 3 \(a joint of the arm\), got 4"),
    ("disturbance: {joint: 1.5}", r"disturbance\.joint: expected a whole number, got float 1\.5"),
    ("disturbance: {shape: ramp}", r"disturbance\.shape: expected one of step, pulse, sine, got 'ramp'"),
    ("disturbance: {duration_s: 0}", r"disturbance\.duration_s: expected a value > 0"),
    ("disturbance: {frequency_hz: -1}", r"disturbance\.frequency_hz: expected a value > 0"),
    ("disturbance: {start_s: -1}", r"disturbance\.start_s: expected a start >= 0 s, got -1"),
])
def test_bad_disturbances_rejected(text, match):
    with pytest.raises(ConfigError, match=match):
        load_scenario(text=text)


def test_a_disturbance_after_the_horizon_is_refused_where_it_is_used():
    s = load_scenario(text="disturbance: {start_s: 7}")  # a command without the disturbance runs
    with pytest.raises(ConfigError, match=r"^disturbance\.start_s: expected a start before simulation\.t_final = "
                                          r"6 s, got 7"):
        ad.run_experiment("disturbance", s, only=["pole_placement"])


@pytest.mark.parametrize("shape", ["step", "pulse", "sine"])
def test_source_values_and_a_start_at_zero(shape):
    from pydrake.systems.framework import DiagramBuilder

    from arm_drake.config import Disturbance
    from arm_drake.systems.sources import AddTorqueDisturbanceSource

    for start in (0.0, 0.5):
        d = Disturbance(shape=shape, joint=2, torque_Nm=3.0, start_s=start, duration_s=0.25, frequency_hz=2.0)
        builder = DiagramBuilder()
        builder.ExportOutput(AddTorqueDisturbanceSource(builder, d, 2.0), "d")
        diagram = builder.Build()
        ctx = diagram.CreateDefaultContext()

        def at(t):
            ctx.SetTime(t)
            return diagram.GetOutputPort("d").Eval(ctx)

        expected = {"step": lambda s: 3.0 * (s >= 0), "pulse": lambda s: 3.0 * (0 <= s < 0.25),
                    "sine": lambda s: 3.0 * np.sin(2 * np.pi * 2.0 * s) * (s >= 0)}[shape]
        for t in (0.1, 0.3, 0.6, 0.7, 1.3):
            v = at(t)
            assert v[0] == v[2] == 0.0
            assert abs(v[1] - expected(t - start)) < 3e-4 * 3.0, (shape, start, t, v)


@pytest.mark.slow
def test_compare_designs_json_contract_with_limits():
    r = run_experiment("compare-designs", load_scenario(text="arm: {effort_limits: [40, 40, 20]}"),
                       only=("pole_placement", "decoupling", "integral")).payload
    assert r["experiment"] == "compare-designs" and set(r["model"]) == {"A", "B", "C", "x0", "u0", "source", "at"}
    for d in r["designs"]:
        assert {"name", "kind", "K", "G", "closed_loop_poles", "pairs", "meets_spec", "disturbance", "limits"} <= set(d)
        assert len(d["pairs"]) == 9
        for p in d["pairs"]:
            assert {"input", "output", "overshoot_pct", "settling_time_s", "settled", "steady_state_error",
                    "peak_command_Nm_per_rad", "peak_applied_Nm_per_rad"} <= set(p)
        assert 0 <= d["meets_spec"] <= 9
        assert d["limits"]["effort_Nm"] == [40.0, 40.0, 20.0]
        assert all(max(run) <= lim + 1e-9 for run in d["limits"]["peak_applied_Nm"]
                   for lim in [max(d["limits"]["effort_Nm"])])
    by = {d["kind"]: d for d in r["designs"]}
    assert "Ki" in by["integral"] and "Ki" not in by["pole_placement"]
    # the report's pole placement meets the spec on all 9 pairs on the nonlinear arm
    assert by["pole_placement"]["meets_spec"] == 9

"""Time-varying LQR along the trajectory: the nominal torques, the gain of the hold, the tracking."""

import control
import numpy as np
import pytest

import arm_drake as ad
from arm_drake.model import symbolic
from arm_drake.model.linearize import EquilibriumLinearizer
from arm_drake.systems.kinds.time_varying_lqr import MakeTimeVaryingLqrController, nominal_motion


@pytest.fixture(scope="module")
def setup():
    s = ad.default_scenario()
    model = ad.linear_model(s, "drake", "equilibrium")
    sf = ad.design_state_feedback_of(model, ad.TimeVaryingLqr())
    traj, t_final = ad.trajectory_of(s)
    return s, model, sf, traj, t_final


def test_the_nominal_torques_are_the_symbolic_models_inverse_dynamics(setup):
    s, _, _, traj, _ = setup
    x_d, u_d = nominal_motion(s.arm, traj)
    sym = symbolic.derive("corrected", s.arm.rotor_model)
    p = symbolic.param_vector(s.arm)
    for t in np.arange(0.0, traj.end_time() + 1e-9, 0.25):  # knots (every 2 ms): the first-order hold is exact there
        q, v = (np.asarray(traj.derivative(k).value(t)).ravel() for k in (0, 1))
        a = np.asarray(traj.derivative(2).value(t)).ravel()
        want = sym.B(q, p) @ a + sym.C(q, v, p) @ v + sym.g(q, p)
        np.testing.assert_allclose(np.asarray(u_d.value(t)).ravel(), want, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(np.asarray(x_d.value(t)).ravel(), np.concatenate([q, v]), atol=1e-12)


def test_in_the_hold_the_gain_is_python_controls_lqr_at_the_last_waypoint(setup):
    s, _, sf, traj, t_final = setup
    ctrl = MakeTimeVaryingLqrController(sf, arm=s.arm, trajectory=traj)
    ctx = ctrl.CreateDefaultContext()
    ctx.SetTime(t_final)  # after the motion: the final cost's gain, held
    q_end = np.asarray(traj.value(traj.end_time())).ravel()
    x_end = np.concatenate([q_end, np.zeros(3)])
    ctrl.GetInputPort("reference").FixValue(ctx, np.zeros(3))

    def u(x):
        ctrl.GetInputPort("estimated_state").FixValue(ctx, x)
        return ctrl.GetOutputPort("actuation").Eval(ctx).copy()

    u_end = u(x_end)
    K = -np.column_stack([(u(x_end + 1e-6 * e) - u_end) / 1e-6 for e in np.eye(6)])
    _, A, B = EquilibriumLinearizer(s.arm)(q_end)
    want, _, _ = control.lqr(A, B, np.diag(sf.Q_diagonal), np.diag(sf.R_diagonal))
    np.testing.assert_allclose(K, want, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(u_end, ad.gravity_torque(s.arm, q_end), atol=1e-9)  # it holds the pose


def test_it_tracks_the_large_motion_far_closer_than_the_fixed_point_design_and_is_the_lqr_on_a_step(setup):
    s, model, sf, _, _ = setup
    two = ad.load_scenario(text="trajectory: {designs: [pole_placement, time_varying_lqr]}")
    by = {d["kind"]: d["tracking"] for d in ad.run_experiment("tracking", two).payload["designs"]}
    assert max(by["time_varying_lqr"]["max_error_rad"]) < 1e-4
    assert max(by["time_varying_lqr"]["max_error_rad"]) < 1e-3 * max(by["pole_placement"]["max_error_rad"])
    lqr = ad.design_state_feedback_of(model, ad.Lqr())
    np.testing.assert_allclose(sf.K, lqr.K, atol=1e-12)  # without a trajectory: the LQR at the operating point
    ctrl, _ = ad.MakeControllerFor(sf, C=model.C, x0=model.x0, u0=model.u0, arm=s.arm)
    ctx = ctrl.CreateDefaultContext()
    x = model.x0 + np.array([0.01, -0.02, 0.03, 0.1, 0.0, -0.1])
    ctrl.GetInputPort("estimated_state").FixValue(ctx, x)
    ctrl.GetInputPort("reference").FixValue(ctx, [0.05, 0.0, 0.0])
    np.testing.assert_allclose(ctrl.GetOutputPort("actuation").Eval(ctx),
                               model.u0 + lqr.G @ [0.05, 0.0, 0.0] - lqr.K @ (x - model.x0), atol=1e-9)


def test_bad_weights_are_refused_naming_the_field():
    with pytest.raises(ad.ConfigError, match=r"design\.controller\.R\[1\]: expected"):
        ad.load_scenario(text="design: {controller: !TimeVaryingLqr {R: [0.1, 0, 0.1]}}")

"""The steady-state Kalman gain: Drake's against the filter Riccati equation and python-control's lqe."""

import numpy as np
import pytest
import scipy.linalg

from arm_drake.config import load_scenario
from arm_drake.design.kalman import kalman_gain, noise_covariances
from arm_drake.errors import DesignError

WP, VM = [1e-4, 2e-4, 5e-5], [1e-9, 2e-9, 1e-9]


@pytest.fixture(scope="module", params=["eq15", "equilibrium"])
def model(request, cfg, eq15_model):
    from arm_drake.model.linearize import linear_model

    return eq15_model if request.param == "eq15" else linear_model(cfg, "drake", "equilibrium")


def test_gain_solves_the_filter_riccati_equation(model):
    A, B, C = (np.asarray(v) for v in (model.A, model.B, model.C))
    L = kalman_gain(A, B, C, process_intensity=WP, measurement_intensity=VM)
    W, V = noise_covariances(B, WP, VM)
    # P from scipy's CARE on the dual problem, independently of Drake
    P = scipy.linalg.solve_continuous_are(A.T, C.T, W, V)
    residual = A @ P + P @ A.T - P @ C.T @ np.linalg.solve(V, C @ P) + W
    assert np.max(np.abs(residual)) < 1e-8 * max(1.0, np.max(np.abs(W)))
    assert np.allclose(L, P @ C.T @ np.linalg.inv(V), rtol=1e-7, atol=1e-9)
    assert np.all(np.linalg.eigvals(A - L @ C).real < 0)


def test_gain_equals_python_control_lqe(model):
    import control

    A, B, C = (np.asarray(v) for v in (model.A, model.B, model.C))
    L = kalman_gain(A, B, C, process_intensity=WP, measurement_intensity=VM)
    # G = B: the noise enters as a torque. python-control's scipy solver: with slycot installed its default
    # is SLICOT's SB02MD, whose solution of this badly scaled equation (V = 1e-9) leaves a residual of 5e-9
    # against scipy's and Drake's 2e-14 (test_gain_solves_the_filter_riccati_equation checks Drake's)
    Lc, _, _ = control.lqe(A, B, C, np.diag(WP), np.diag(VM), method="scipy")
    assert np.allclose(L, Lc, rtol=1e-7, atol=1e-9)


def test_rejections(eq15_model):
    A, B, C = eq15_model.A, eq15_model.B, eq15_model.C
    with pytest.raises(DesignError, match=r"noise.measurement_intensity: expected intensities > 0"):
        kalman_gain(A, B, C, process_intensity=WP, measurement_intensity=[1e-9, 0.0, 1e-9])
    with pytest.raises(DesignError, match=r"noise.process_intensity: expected intensities > 0"):
        kalman_gain(A, B, C, process_intensity=[-1.0, 1.0, 1.0], measurement_intensity=VM)
    with pytest.raises(DesignError, match=r"\(A, C\) is not observable"):
        kalman_gain(A, B, np.zeros((3, 6)), process_intensity=WP, measurement_intensity=VM)


def test_schema_rejections():
    from arm_drake.errors import ConfigError

    with pytest.raises(ConfigError, match=r"noise.measurement_intensity\[1\]: expected an intensity >= 0, got -1"):
        load_scenario(text="noise: {measurement_intensity: [1, -1, 0]}")
    with pytest.raises(ConfigError, match=r"noise.process_intensity\[0\]: expected an intensity > 0 \(the Kalman"):
        load_scenario(text="design: {observer: !Kalman {}}\nnoise: {process_intensity: [0, 1, 1]}")
    with pytest.raises(ConfigError, match=r"noise.sample_period_s: expected a value > 0"):
        load_scenario(text="noise: {sample_period_s: 0}")
    with pytest.raises(ConfigError, match=r"noise.seed: expected an integer"):
        load_scenario(text="noise: {seed: -3}")
    with pytest.raises(ConfigError, match=r"design.observer: unknown kind !Kalmann"):
        load_scenario(text="design: {observer: !Kalmann {}}")


def test_design_controller_kalman_kind(eq15_model):
    from arm_drake.systems.kinds import design_controller

    s = load_scenario(text="design: {observer: !Kalman {}}")
    comp = design_controller(eq15_model, s.design, noise=s.noise)
    expected = kalman_gain(eq15_model.A, eq15_model.B, eq15_model.C, process_intensity=s.noise.process_intensity,
                           measurement_intensity=s.noise.measurement_intensity)
    assert np.array_equal(comp.L, expected)
    with pytest.raises(DesignError, match=r"design.observer: a !Kalman observer needs"):
        design_controller(eq15_model, s.design)

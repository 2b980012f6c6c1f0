"""Numbers that are not results are refused, with the field that makes them so (hostile input, class 5)."""

import numpy as np
import pytest

import arm_drake as ad
from arm_drake.design.analysis import controllability_matrix, numerical_rank, uncontrollable_modes
from arm_drake.design.kalman import filter_riccati_check, kalman_gain, noise_covariances
from arm_drake.design.placement import dc_gain
from arm_drake.errors import ConfigError, DesignError


@pytest.fixture(scope="module")
def equilibrium():
    return ad.linear_model(ad.default_scenario(), "drake", "equilibrium")


@pytest.mark.parametrize("factor", [1e-300, 1e-100, 1e-30, 1e30, 1e300])
def test_a_kalman_filter_for_negligible_or_overwhelming_noise_is_refused(equilibrium, factor):
    s = ad.default_scenario()
    m = equilibrium
    with pytest.raises(DesignError, match=r"^noise\.measurement_intensity: .*(not a result|no steady-state Kalman "
                                          r"filter).*expected intensities whose filter poles span less than 1e\+09"):
        kalman_gain(m.A, m.B, m.C, process_intensity=s.noise.process_intensity,
                    measurement_intensity=[v * factor for v in s.noise.measurement_intensity])


def test_negligible_noise_used_to_give_a_zero_gain_that_looked_like_a_result(equilibrium):
    from pydrake.systems.estimators import SteadyStateKalmanFilter

    s, m = ad.default_scenario(), equilibrium
    W, V = noise_covariances(m.B, s.noise.process_intensity, [1e-109] * 3)
    assert np.all(np.asarray(SteadyStateKalmanFilter(m.A, m.C, W, V)) == 0.0)  # what Drake returns, silently


def test_a_badly_scaled_but_sound_filter_is_kept_and_scipys_failure_said(equilibrium):
    s, m = ad.default_scenario(), equilibrium
    Vm = [v * 1e-8 for v in s.noise.measurement_intensity]
    L = kalman_gain(m.A, m.B, m.C, process_intensity=s.noise.process_intensity, measurement_intensity=Vm)
    assert np.max(np.linalg.eigvals(m.A - L @ m.C).real) < -100  # a fast, stable filter
    W, V = noise_covariances(m.B, s.noise.process_intensity, Vm)
    check = filter_riccati_check(m.A, m.C, W, V, L=L)
    assert check["filter_riccati_residual"] is None and check["scipy_check"].startswith(
        "scipy's solve_continuous_are failed")


def test_the_controllability_test_is_scale_aware(equilibrium):
    big = ad.linear_model(ad.load_scenario(text="arm: {gravity: 1.0e6}"), "drake", "equilibrium")
    assert numerical_rank(controllability_matrix(big.A, big.B)) < 6  # the raw rank test said "not controllable"
    assert uncontrollable_modes(big.A, big.B) == ([], 6)  # a fully actuated arm is controllable at any gravity
    assert uncontrollable_modes(equilibrium.A, equilibrium.B) == ([], 6)
    B = equilibrium.B.copy()
    B[:, 2] = 0.0  # joint 3 unactuated: its mode pair cannot be moved, whatever the scale
    modes, rank = uncontrollable_modes(equilibrium.A * 1e6, B * 1e-6)
    assert modes and rank < 6
    for scale in (1e-6, 1.0, 1e6):
        assert uncontrollable_modes(equilibrium.A * scale, equilibrium.B / scale)[0] == []


@pytest.mark.parametrize("text, match", [
    ("design: {controller: !Lqr {R: [1.0e-300, 1.0e-300, 1.0e-300]}}",
     r"^design\.controller\.R\[0\]: 1e-300 is 1\.0e\+300 times below the largest weight 1; expected weights within "
     r"1e\+12 of each other"),
    ("design: {controller: !Lqr {Q: [1.0e+13, 1, 1, 1, 1, 1]}}", r"^design\.controller\.R\[0\]: 0\.1 is 1\.0e\+14 "),
    ("arm: {gear_ratios: [1.0e+12, 100, 100]}",
     r"^arm\.gear_ratios\[0\]: expected a gear ratio > 0 and at most 1e\+04 .*, got 1000000000000\.0"),
])
def test_physically_meaningless_settings_are_refused_naming_their_field(text, match):
    with pytest.raises(ConfigError, match=match):
        ad.load_scenario(text=text)


def test_an_ill_conditioned_closed_loop_is_not_called_a_pole_at_zero():
    A = np.diag([-1.0, -1e12])
    with pytest.raises(DesignError, match=r"condition number 1\.0e\+12 \(poles from 1 to 1e\+12 rad/s\)"):
        dc_gain(A, np.eye(2), np.eye(2))
    with pytest.raises(DesignError, match=r"a pole at 0"):
        dc_gain(np.diag([-1.0, 0.0]), np.eye(2), np.eye(2))

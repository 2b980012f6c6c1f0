import control
import numpy as np
import pytest
from scipy.optimize import brentq

from arm_drake.design.controller import design_report_controller
from arm_drake.experiments.metrics import (
    ExactStepResponse,
    exact_step_metrics,
    step_metrics,
)
from arm_drake.model import report_data
from arm_drake.model.linearize import eq15_model


def test_first_order_settling_interpolated_not_quantized():
    dt = 0.05
    t = np.arange(0, 10, dt)
    m = step_metrics(t, 1 - np.exp(-t), yfinal=1.0)
    assert m.settling_time_s == pytest.approx(np.log(50), abs=5e-4)  # |y - 1| = 0.02 * 1
    assert abs(m.settling_time_s / dt - round(m.settling_time_s / dt)) > 1e-3  # not on the grid
    assert m.overshoot_pct == 0 and m.settled
    assert m.rise_time_s == pytest.approx(np.log(9), abs=2e-3)  # 10 % -> 90 %


def test_second_order_overshoot():
    z, wn = 0.3, 2.0
    sys = control.tf([wn**2], [1, 2 * z * wn, wn**2])
    t = np.linspace(0, 20, 20001)
    y = control.step_response(sys, t).outputs
    m = step_metrics(t, y)
    assert m.overshoot_pct == pytest.approx(100 * np.exp(-z * np.pi / np.sqrt(1 - z**2)), rel=1e-4)


def test_zero_final_channel():
    # y = t e^-t: final 0, peak e^-1 at t = 1; the band is 2 % of the peak (E7)
    t = np.linspace(0, 15, 3001)
    m = step_metrics(t, t * np.exp(-t), target=0.0, yfinal=0.0)
    ts = brentq(lambda s: s * np.exp(-s) - 0.02 * np.exp(-1), 2, 15)
    assert m.settling_time_s == pytest.approx(ts, abs=1e-4)
    assert m.overshoot_pct == 0.0 and m.rise_time_s is None
    assert m.peak == pytest.approx(np.exp(-1), rel=1e-6)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")
def test_python_control_step_info_is_wrong_for_zero_final_channels():
    # Why the metric is hand-written (E7): python-control's band is relative to the final value.
    sys = control.tf([1, 0], [1, 2, 1])  # y = t e^-t
    t = np.linspace(0, 15, 3001)
    info = control.step_info(sys, T=t)
    ours = step_metrics(t, control.step_response(sys, t).outputs, target=0.0)
    theirs = info["SettlingTime"]
    assert not np.isfinite(theirs) or abs(theirs - ours.settling_time_s) > 1.0
    assert np.isfinite(ours.settling_time_s)


def test_not_settled_and_bad_input():
    t = np.linspace(0, 1, 101)
    m = step_metrics(t, np.sin(10 * t), yfinal=0.0)
    assert not m.settled and m.settling_time_s == float("inf")
    assert m.as_dict()["settling_time_s"] is None
    with pytest.raises(ValueError, match="non-finite"):
        step_metrics(t, np.full(101, np.nan))
    with pytest.raises(ValueError, match="same length"):
        step_metrics(t, t[:-1])


def _closed_loop():
    comp = design_report_controller(eq15_model(), report_data.EQ19_ALPHA)
    Acl, Br = comp.sf.closed_loop(report_data.EQ15_A, report_data.EQ15_B)
    return Acl, Br, report_data.eq15_C()


def test_exact_response_modal_equals_expm():
    Acl, Br, C = _closed_loop()
    r = ExactStepResponse(Acl, Br, C)
    assert r.modal
    t = np.linspace(0, 3, 7)
    r2 = ExactStepResponse(Acl, Br, C)
    r2.modal = False
    assert np.allclose(r(t), r2(t), atol=1e-12)
    # and python-control's simulation
    y = control.step_response(control.ss(Acl, Br, C, 0), t).outputs  # (out, in, T)
    assert np.allclose(r(t), np.transpose(y, (2, 0, 1)), atol=1e-9)


def test_exact_metrics_match_fine_sampling():
    Acl, Br, C = _closed_loop()
    ex = exact_step_metrics(Acl, Br, C, np.eye(3))
    t = np.linspace(0, 6, 60001)
    Y = ExactStepResponse(Acl, Br, C)(t)
    for (i, j), m in ex.items():
        s = step_metrics(t, Y[:, j - 1, i - 1], target=1.0 if i == j else 0.0, yfinal=1.0 if i == j else 0.0)
        assert m.settling_time_s == pytest.approx(s.settling_time_s, abs=1e-5)
        assert m.overshoot_pct == pytest.approx(s.overshoot_pct, abs=1e-5)


def test_unstable_has_no_horizon():
    from arm_drake.errors import SimulationError

    with pytest.raises(SimulationError, match="not asymptotically stable"):
        exact_step_metrics(np.diag([1.0, -1.0]), np.eye(2), np.eye(2))


def test_settled_needs_the_band_held_before_the_record_ends():
    from arm_drake.experiments.metrics import step_metrics

    t = np.linspace(0.0, 0.01, 11)
    m = step_metrics(t, 100.0 * t)  # a ramp cut off by a short horizon: its band exit is at 98 % of the record
    assert not m.settled and m.settling_time_s == float("inf")
    t = np.linspace(0.0, 5.0, 5001)
    m = step_metrics(t, 1.0 - np.exp(-5.0 * t), yfinal=1.0)
    assert m.settled and abs(m.settling_time_s - np.log(50.0) / 5.0) < 1e-4


def test_unstable_exact_response_is_an_error_not_a_number():
    from arm_drake.errors import SimulationError
    from arm_drake.experiments.metrics import exact_step_metrics

    with pytest.raises(SimulationError, match=r"closed loop: not asymptotically stable \(pole 0\.5"):
        exact_step_metrics(np.array([[0.5]]), np.array([[1.0]]), np.array([[1.0]]))

"""Integral action: the report's design plus the integral of the tracking error."""

import copy

import numpy as np
import pytest

import arm_drake as ad
from arm_drake.config import load_scenario
from arm_drake.design.integral import design_integral
from arm_drake.design.placement import pole_imaginary_parts, report_poles
from arm_drake.errors import ConfigError, ModelError
from arm_drake.experiments.closed_loops import build_for
from arm_drake.experiments.suite import run_experiment
from arm_drake.experiments.simulate import simulate_steps


def test_augmented_poles_are_the_reports_and_the_integrators(eq15_model):
    m = eq15_model
    poles = report_poles((5.0, 7.5, 7.3), pole_imaginary_parts(m.A))
    d = design_integral(m.A, m.B, m.C, poles, integrator_poles=[-2.0, -2.5, -3.0])
    Aa = np.block([[m.A - m.B @ d.K, m.B @ d.Ki], [-m.C, np.zeros((3, 3))]])
    placed = np.linalg.eigvals(Aa)
    wanted = np.concatenate([poles, [-2.0, -2.5, -3.0]])
    assert max(np.min(np.abs(placed - w)) for w in wanted) < 1e-8 * np.max(np.abs(wanted))


def test_no_steady_state_error_on_the_nonlinear_arm(cfg):
    integral = copy.deepcopy(cfg)
    integral.design.controller = load_scenario(text="design: {controller: !Integral {}}").design.controller
    plain = simulate_steps(build_for(cfg, "sf", "nonlinear"), cfg)
    with_i = simulate_steps(build_for(integral, "sf", "nonlinear"), integral)
    worst_plain = max(plain.metrics[(k, k)].steady_state_error for k in (1, 2, 3))
    worst_i = max(with_i.metrics[(k, k)].steady_state_error for k in (1, 2, 3))
    assert worst_plain > 1e-3 and worst_i < 1e-3 * 1.0  # below 0.1 % of the step
    assert worst_i < 0.01 * worst_plain


def test_a_constant_disturbance_leaves_no_offset():
    r = run_experiment("disturbance", load_scenario(text="disturbance: {shape: step, joint: 2, torque_Nm: 1.0}"),
                       only=("pole_placement", "integral")).payload
    plain, with_i = (d["disturbance"] for d in r["designs"])
    assert max(plain["steady_state_error_rad"]) > 1e-3
    # under 0.1 % of what plain state feedback leaves
    assert max(with_i["steady_state_error_rad"]) < 1e-3 * max(plain["steady_state_error_rad"])
    assert "Ki" in r["designs"][1] and all(re < 0 for re, _ in r["designs"][1]["closed_loop_poles"])


def test_rejections(cfg):
    with pytest.raises(ConfigError, match=r"design\.controller\.integrator_poles\[2\]: expected a pole < 0"):
        load_scenario(text="design: {controller: !Integral {integrator_poles: [-1, -2, 0]}}")
    integral = copy.deepcopy(cfg)
    integral.design.controller = load_scenario(text="design: {controller: !Integral {}}").design.controller
    # the compensator form holds integral action too: its own law on the estimate (it once ran as another's)
    cd = build_for(integral, "obc", "nonlinear")
    assert cd.name == "integral_action_observer_compensator_nonlinear"
    with pytest.raises(ModelError, match=r"^observer_form: expected one of estimator, compensator"):
        ad.MakeClosedLoopDiagram(cd.model, cd.design, plant="nonlinear", arm=cfg.arm, L=np.zeros((6, 3)),
                                 observer_form="eq20")


def test_a_non_converged_tits_yang_is_checked_not_printed(eq15_model):
    """scipy's YT stops its robustness iteration early on the 9-state augmented system; the poles are still
    placed, which place_gain checks instead of passing scipy's warning to the user."""
    import warnings

    poles = report_poles((5.0, 7.5, 7.3), pole_imaginary_parts(eq15_model.A))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # any warning fails the test
        d = design_integral(eq15_model.A, eq15_model.B, eq15_model.C, poles, integrator_poles=[-2.0, -2.5, -3.0])
    expected = np.concatenate([poles, [-2.0, -2.5, -3.0]])
    assert np.allclose(np.sort_complex(d.poles), np.sort_complex(expected), atol=1e-6)


def test_integral_action_by_lqr_equals_python_control_on_the_augmented_system(eq15_model):
    import control

    from arm_drake.systems.kinds import design_controller
    from arm_drake.design.integral import augmented

    s = load_scenario(text="design: {controller: !Integral {method: lqr}}")
    d = design_controller(eq15_model, s.design).sf
    Aa, Ba = augmented(eq15_model.A, eq15_model.B, eq15_model.C)
    Q, R = np.diag([1.0] * 6 + [10.0] * 3), 0.1 * np.eye(3)
    Ka, _, _ = control.lqr(Aa, Ba, Q, R)
    assert np.allclose(np.hstack([d.K, -d.Ki]), Ka, rtol=1e-8, atol=1e-10)
    assert np.all(np.asarray(d.poles).real < 0) and "LinearQuadraticRegulator" in d.placement
    with pytest.raises(ConfigError, match=r"design\.controller\.method: expected place or lqr, got 'pid'"):
        load_scenario(text="design: {controller: !Integral {method: pid}}")
    with pytest.raises(ConfigError, match=r"design\.controller\.Q: expected a list of 9 numbers"):
        load_scenario(text="design: {controller: !Integral {method: lqr, Q: [1, 1, 1]}}")

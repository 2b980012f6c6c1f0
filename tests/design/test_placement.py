import numpy as np
import pytest

from arm_drake.config import load_scenario, scenario_from_mapping
from arm_drake.design import placement as D
from arm_drake.design.analysis import sort_poles, sorted_eigenvalues
from arm_drake.design.controller import design_report_controller
from arm_drake.design.observer import design_observer
from arm_drake.errors import ConfigError, DesignError
from arm_drake.experiments.metrics import exact_step_metrics
from arm_drake.model import report_data
from arm_drake.model.linearize import linear_model

A, B, C = report_data.EQ15_A, report_data.EQ15_B, report_data.eq15_C()


def test_pole_pattern_from_open_loop_eigenvalues(cfg):
    w = D.pole_imaginary_parts(A)
    assert np.round(w, 4).tolist() == [2.7000, 0.8395, 0.6045]
    p = D.report_poles((5, 7.5, 7.3), w)
    assert np.allclose(sort_poles(p), sort_poles(
        [-5 + 1j * w[0], -5 - 1j * w[0], -7.5 + 1j * w[1], -7.5 - 1j * w[1], -7.3 + 1j * w[2], -7.3 - 1j * w[2]]))
    # the corrected model brings its own imaginary parts, not the report's
    w2 = D.pole_imaginary_parts(linear_model(cfg, "drake").A)
    assert np.round(w2, 4).tolist() == [2.6111, 1.2191, 0.5378]
    # the equilibrium model: one oscillatory pair and a fourfold zero
    w3 = D.pole_imaginary_parts(linear_model(cfg, "drake", "equilibrium").A)
    assert w3[0] > 1 and w3[1] == 0 and w3[2] == 0


def test_state_feedback_places_poles_and_prescaler_gives_unit_dc_gain():
    p = D.report_poles((5, 7.5, 7.3), D.pole_imaginary_parts(A))
    sf = D.design_state_feedback(A, B, C, p)
    Acl, Br = sf.closed_loop(A, B)
    assert np.allclose(sorted_eigenvalues(Acl), sort_poles(p), atol=1e-9)
    assert np.allclose(D.dc_gain(Acl, Br, C), np.eye(3), atol=1e-12)
    assert "Tits-Yang" in sf.placement


def test_observer_gain_places_scaled_poles():
    comp = design_report_controller(linear_model_eq15(), (5, 7.5, 7.3), 5.0)
    assert np.allclose(sorted_eigenvalues(A - comp.L @ C), sort_poles(comp.observer_poles), atol=1e-8)
    assert np.allclose(comp.observer_poles, 5 * comp.sf.poles)


def linear_model_eq15():
    from arm_drake.model.linearize import eq15_model

    return eq15_model()


def test_printed_best_meets_spec_and_diagonal_settling_matches_print():
    comp = design_report_controller(linear_model_eq15(), report_data.EQ19_ALPHA)
    m = exact_step_metrics(*comp.sf.closed_loop(A, B), C, np.eye(3))
    assert all(v.overshoot_pct <= 5 and v.settling_time_s <= 3 for v in m.values())
    for k in (1, 2, 3):
        printed = report_data.FIG2[(k, k)][1]
        assert abs(m[(k, k)].settling_time_s - printed) / printed < 0.05


def test_positive_real_part_refused_unless_allowed():
    p = np.array([1.0, -2, -3, -4, -5, -6])
    with pytest.raises(DesignError, match=r"poles: pole 1\+0j has real part >= 0; expected Re < 0"):
        D.place_gain(A, B, p)
    K = D.place_gain(A, B, p, allow_unstable=True)
    assert np.allclose(sorted_eigenvalues(A - B @ K), sort_poles(p), atol=1e-8)
    # on the axis never settles either (the search once reported 5.6e15 s for it)
    with pytest.raises(DesignError, match=r"poles: pole 0\+2j has real part >= 0"):
        D.place_gain(A, B, [2j, -2j, -3, -4, -5, -6])


def test_too_many_repeats_refused():
    with pytest.raises(DesignError, match=r"repeated 4 times; expected at most 3 \(the number of inputs\)"):
        D.place_gain(A, B, [-2, -2, -2, -2, -3, -4])
    D.place_gain(A, B, [-2, -2, -2, -3, -3, -4])  # 3 repeats: fine


def test_wrong_count_and_conjugates():
    with pytest.raises(DesignError, match=r"expected 6 poles \(one per state\), got 5"):
        D.place_gain(A, B, [-1, -2, -3, -4, -5])
    with pytest.raises(DesignError, match=r"conjugate pairs"):
        D.place_gain(A, B, [-1 + 1j, -1 + 1j, -3, -4, -5, -6])


def test_checks_run_before_numerics(monkeypatch):
    import control

    def boom(*a, **k):
        raise AssertionError("placement must not run")

    monkeypatch.setattr(control, "place", boom)
    with pytest.raises(DesignError, match="real part >= 0"):
        D.place_gain(A, B, [1, -2, -3, -4, -5, -6])
    Bu = B.copy()
    Bu[3:, 2] = 0.0
    Bu[3:, 1] = 0.0  # one input only: repeated poles beyond 1 refused before placement
    with pytest.raises(DesignError, match="repeated 2 times"):
        D.place_gain(A, Bu, [-1, -1, -3, -4, -5, -6])


def test_uncontrollable_and_unobservable():
    Au = np.diag([-1.0, -2.0, -3.0, -4.0, -5.0, -6.0])
    Bu = np.zeros((6, 3))
    Bu[0, 0] = Bu[1, 1] = Bu[2, 2] = 1.0
    with pytest.raises(DesignError, match=r"model: \(A, B\) is not controllable \(controllability rank 3 of 6, uncontrollable mode -[456]\)"):
        D.place_gain(Au, Bu, [-1, -2, -3, -4, -5, -7])
    # controllability is the diagnosis even when the pole set is bad too (seed of issue 8.6)
    with pytest.raises(DesignError, match=r"model: \(A, B\) is not controllable"):
        D.place_gain(Au, np.zeros((6, 3)), [-5, -5, -6, -7, -8, -9])
    with pytest.raises(DesignError, match=r"model: \(A, C\) is not observable \(observability rank 3 of 6, unobservable mode -[456]\)"):
        design_observer(Au, C, [-10, -11, -12, -13, -14, -15])


def test_singular_dc_gain():
    p = D.report_poles((5, 7.5, 7.3), D.pole_imaginary_parts(A))
    C_bad = np.array([[1.0, 0, 0, 0, 0, 0], [1.0, 0, 0, 0, 0, 0], [0, 0, 1.0, 0, 0, 0]])
    with pytest.raises(DesignError, match=r"closed loop: DC gain is singular"):
        D.design_state_feedback(A, B, C_bad, p)
    with pytest.raises(DesignError, match=r"A is singular \(a pole at 0\)"):
        D.dc_gain(np.zeros((2, 2)), np.eye(2), np.eye(2))


def test_design_config_rejections():
    assert scenario_from_mapping({}).design.controller.alpha == [5.0, 7.5, 7.3]
    with pytest.raises(ConfigError, match=r"design\.alpha: expected a list of 3 numbers"):
        scenario_from_mapping({"design": {"alpha": [1, 2]}})
    with pytest.raises(ConfigError, match=r"design\.observer_factor: expected a factor > 0"):
        scenario_from_mapping({"design": {"observer_factor": 0}})
    with pytest.raises(ConfigError, match=r"design\.allow_unstable: expected true or false"):
        scenario_from_mapping({"design": {"allow_unstable": "yes"}})
    with pytest.raises(ConfigError, match=r"design\.estimation_error: expected a list of 6 numbers"):
        scenario_from_mapping({"design": {"estimation_error": [0.1]}})
    with pytest.raises(ConfigError, match=r"design\.gain: unknown key"):
        scenario_from_mapping({"design": {"gain": 1}})
    with pytest.raises(ConfigError, match=r"design\.controller: unknown kind !Pid; expected one of !PolePlacement, !Lqr"):
        load_scenario(text="design: {controller: !Pid {}}")


def test_e6_placement_is_not_unique():
    # Same poles, two algorithms (scipy's Tits-Yang and KNV0; MATLAB's place is
    # KNV): different K, same eigenvalues, different cross-coupling responses.
    from scipy.signal import place_poles

    p = np.array([-5.0, -5.5, -7.0, -7.3, -7.5, -8.0])
    K_yt = place_poles(A, B, p, method="YT").gain_matrix
    K_knv = place_poles(A, B, p, method="KNV0").gain_matrix
    assert np.max(np.abs(K_yt - K_knv)) > 1e-3
    for K in (K_yt, K_knv):
        assert np.allclose(np.sort(np.linalg.eigvals(A - B @ K).real), np.sort(p), atol=1e-8)
    m_yt = exact_step_metrics(A - B @ K_yt, B @ D.prescaler(A - B @ K_yt, B, C), C, np.eye(3))
    m_knv = exact_step_metrics(A - B @ K_knv, B @ D.prescaler(A - B @ K_knv, B, C), C, np.eye(3))
    off = [(1, 2), (1, 3), (2, 1), (2, 3), (3, 1), (3, 2)]
    assert max(abs(m_yt[q].settling_time_s - m_knv[q].settling_time_s) for q in off) > 1e-3


def test_lqr_equals_python_control_and_stabilizes(eq15_model):
    import control

    from arm_drake.design.lqr import design_lqr, lqr_gain

    Q, R = np.eye(6), 0.1 * np.eye(3)  # the report's weights
    K, S = lqr_gain(eq15_model.A, eq15_model.B, Q, R)
    Kc, Sc, _ = control.lqr(eq15_model.A, eq15_model.B, Q, R)
    assert np.allclose(K, Kc, rtol=1e-8, atol=1e-10) and np.allclose(S, Sc, rtol=1e-8, atol=1e-10)
    # S solves the continuous algebraic Riccati equation and K = R^-1 B' S (residual relative to Q)
    A, B = np.asarray(eq15_model.A), np.asarray(eq15_model.B)
    residual = A.T @ S + S @ A - S @ B @ np.linalg.solve(R, B.T @ S) + Q
    assert np.max(np.abs(residual)) < 1e-8
    assert np.max(np.abs(K - np.linalg.solve(R, B.T @ S))) < 1e-8
    sf = design_lqr(eq15_model.A, eq15_model.B, eq15_model.C, Q=Q, R=R)
    assert np.all(np.linalg.eigvals(eq15_model.A - eq15_model.B @ sf.K).real < 0)
    dc = eq15_model.C @ np.linalg.solve(-(eq15_model.A - eq15_model.B @ sf.K), eq15_model.B @ sf.G)
    assert np.allclose(dc, np.eye(3), atol=1e-10)
    with pytest.raises(DesignError, match=r"R: expected a positive definite matrix"):
        lqr_gain(eq15_model.A, eq15_model.B, Q, np.diag([0.1, 0.0, 0.1]))
    with pytest.raises(DesignError, match=r"Q: expected a symmetric matrix"):
        lqr_gain(eq15_model.A, eq15_model.B, np.triu(np.ones((6, 6))), R)


def test_design_controller_dispatches_on_the_union(eq15_model):
    from arm_drake.systems.kinds import design_controller

    pp = design_controller(eq15_model, load_scenario().design)
    lq = design_controller(eq15_model, load_scenario(scenario_name="Lqr").design)
    assert pp.sf.alpha == (5.0, 7.5, 7.3) and lq.sf.alpha is None
    assert "LinearQuadraticRegulator" in lq.sf.placement
    assert not np.allclose(pp.sf.K, lq.sf.K)
    with pytest.raises(DesignError, match=r"alpha: applies to a kind with a pole pattern \(!PolePlacement, !Decoupling, !Integral, !ComputedTorque, !GravityCompensated, !GainScheduled\); the scenario's is !Lqr"):
        design_controller(eq15_model, load_scenario(scenario_name="Lqr").design, alpha=(5, 7, 7))


def test_ctrb_obsv_equal_python_control(eq15_model):
    import control

    from arm_drake.design.analysis import controllability_matrix, observability_matrix

    m = eq15_model
    assert np.allclose(controllability_matrix(m.A, m.B), control.ctrb(m.A, m.B), rtol=1e-14, atol=0)
    assert np.allclose(observability_matrix(m.A, m.C), control.obsv(m.A, m.C), rtol=1e-14, atol=0)


def test_place_gain_is_python_controls_place(eq15_model):
    # place_gain calls scipy's place_poles as python-control's place does; python-control itself decides here
    import control

    rng = np.random.default_rng(5)
    A, B = eq15_model.A, eq15_model.B
    for _ in range(5):
        alpha = rng.uniform(2.0, 9.0, 3)
        p = D.report_poles(alpha, D.pole_imaginary_parts(A))
        assert np.array_equal(D.place_gain(A, B, p), np.asarray(control.place(A, B, p)))

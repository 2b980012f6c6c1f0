import dataclasses

import numpy as np
import pytest
import sympy as sp
from conftest import rel_err, sig_round

from arm_drake.errors import ModelError
from arm_drake.model import report_data
from arm_drake.model import symbolic as S


@pytest.fixture(scope="module")
def as_printed(cfg):
    return S.derive("as_printed", "full").linearize(cfg.operating_point.q, np.zeros(3), S.param_vector(cfg.arm))


def test_as_printed_reproduces_eq15_to_printed_digits(as_printed):
    A, B, _ = as_printed
    # Rounded to 6 significant figures (MATLAB's vpa(., 6)) our numbers are the printed ones.
    assert np.allclose(sig_round(A, 6), report_data.EQ15_A, rtol=1e-12, atol=0)
    assert np.allclose(sig_round(B, 6), report_data.EQ15_B, rtol=1e-12, atol=0)


def test_as_printed_reproduces_eq18_to_4_decimals(as_printed):
    A = as_printed[0]
    ev = np.linalg.eigvals(A)
    assert np.all(np.round(ev.real, 4) == 0)
    assert sorted(np.round(ev.imag, 4)) == sorted(report_data.EQ18_IMAG)


def test_corrected_does_not_reproduce_eq15(cfg):
    # E1: the corrected Jacobian changes A (by far more than the printed digits).
    A, B, _ = S.derive("corrected", "full").linearize(cfg.operating_point.q, np.zeros(3), S.param_vector(cfg.arm))
    assert rel_err(A, report_data.EQ15_A) > 0.1
    # ... while B(q0), and so the input matrix, agrees at this pose by coincidence.
    assert np.allclose(sig_round(B, 6), report_data.EQ15_B, rtol=1e-12)


def test_e1_same_B_because_a1_equals_a2_but_not_g(cfg):
    # The reviewer says B(q0) agrees "by coincidence at q0".  More precisely: the
    # printed column (-a1 s1, a1 c1) and the true (-a2 s12, a2 c12) give the same
    # J^T J whenever a1 = a2, at every q; g differs, and B differs once a1 != a2.
    p = S.param_vector(cfg.arm)
    ap, co = S.derive("as_printed", "full"), S.derive("corrected", "full")
    rng = np.random.default_rng(3)
    for q in [np.array(cfg.operating_point.q)] + [rng.uniform(-np.pi, np.pi, 3) for _ in range(5)]:
        assert np.allclose(ap.B(q, p), co.B(q, p), rtol=1e-13)
    q0 = np.array(cfg.operating_point.q)
    assert not np.allclose(ap.g(q0, p), co.g(q0, p), rtol=1e-3)
    arm2 = dataclasses.replace(cfg.arm, link_lengths=(0.5, 0.3, 0.5), com_distances=(0.25, 0.15, 0.25))
    p2 = S.param_vector(arm2)
    q = np.array([0.3, -1.1, 0.7])
    assert not np.allclose(ap.B(q, p2), co.B(q, p2), rtol=1e-3)


def test_printed_jacobian_is_not_the_derivative_of_motor3_position():
    fk = S.forward_kinematics()
    pos = fk["joint3"]  # motor 3 sits at joint 3
    true_J = pos.jacobian(sp.Matrix(S.theta))
    for variant, should_match in (("corrected", True), ("as_printed", False)):
        JPM3 = S.jacobians(variant)["J_PM"][2]
        diff = (JPM3 - true_J).applyfunc(sp.simplify)
        assert (diff == sp.zeros(3, 3)) is should_match, variant


def test_link_jacobians_are_derivatives_of_forward_kinematics():
    fk = S.forward_kinematics()
    J = S.jacobians("corrected")
    for i in range(3):
        true_J = fk[f"com{i + 1}"].jacobian(sp.Matrix(S.theta))
        assert (J["J_Pl"][i] - true_J).applyfunc(sp.simplify) == sp.zeros(3, 3)
        true_M = fk[f"joint{i + 1}"].jacobian(sp.Matrix(S.theta))
        assert (J["J_PM"][i] - true_M).applyfunc(sp.simplify) == sp.zeros(3, 3)


def test_forward_kinematics_at_q0():
    fk = S.forward_kinematics()
    subs = {S.theta[0]: -sp.pi / 2, S.theta[1]: sp.pi / 2, S.theta[2]: 0, **{a: sp.Rational(1, 2) for a in S.a}}
    # link 1 hangs straight down, links 2 and 3 are horizontal along +x
    assert fk["joint2"].subs(subs) == sp.Matrix([0, -sp.Rational(1, 2), 0])
    assert fk["tip"].subs(subs) == sp.Matrix([1, -sp.Rational(1, 2), 0])


@pytest.mark.parametrize("variant", S.VARIANTS)
@pytest.mark.parametrize("rotor_model", ["full", "reflected"])
def test_skew_symmetry_proven_symbolically(variant, rotor_model):
    m = S.derive(variant, rotor_model)
    zero = S.prove_skew_symmetry(m.exprs["B"], m.exprs["C"])
    assert zero == sp.zeros(3, 3)
    # and N itself is not trivially zero
    N = S.skew_matrix_N(m.exprs["B"], m.exprs["C"])
    assert N.applyfunc(sp.expand) != sp.zeros(3, 3)


def test_skew_symmetry_numerically(cfg):
    m = S.derive("corrected", "full")
    p = S.param_vector(cfg.arm)
    rng = np.random.default_rng(1)
    for _ in range(20):
        q, qd = rng.uniform(-np.pi, np.pi, 3), rng.uniform(-3, 3, 3)
        dB = m.dB(q, p)
        Bdot = sum(dB[:, :, k] * qd[k] for k in range(3))
        N = Bdot - 2 * m.C(q, qd, p)
        assert np.max(np.abs(N + N.T)) < 1e-12 * max(1.0, np.max(np.abs(N)))
        assert np.max(np.abs(N)) > 1e-6
        x = rng.normal(size=3)
        assert abs(x @ N @ x) < 1e-12


def test_linearization_matches_finite_differences(cfg):
    # The exact A of SymbolicModel.linearize equals a central difference of Eq8.
    m = S.derive("corrected", "full")
    p = S.param_vector(cfg.arm)
    q0, tau0 = np.array([0.2, -0.4, 1.0]), np.array([0.3, -0.2, 0.1])
    A, B, f0 = m.linearize(q0, tau0, p)
    h = 1e-6
    x0 = np.concatenate([q0, np.zeros(3)])

    def f(x, u):
        return np.concatenate([x[3:], m.forward_dynamics(x[:3], x[3:], u, p)])

    Afd = np.column_stack([(f(x0 + h * e, tau0) - f(x0 - h * e, tau0)) / (2 * h) for e in np.eye(6)])
    Bfd = np.column_stack([(f(x0, tau0 + h * e) - f(x0, tau0 - h * e)) / (2 * h) for e in np.eye(3)])
    assert rel_err(A, Afd) < 1e-7
    assert rel_err(B, Bfd) < 1e-7
    assert np.allclose(f0, f(x0, tau0), rtol=1e-12)


def test_full_and_reflected_differ_by_the_rotor_cross_terms(cfg):
    p = S.param_vector(cfg.arm)
    q = np.array([0.1, 0.2, 0.3])
    d = S.derive("corrected", "full").B(q, p) - S.derive("corrected", "reflected").B(q, p)
    k, im = cfg.arm.gear_ratios[0], cfg.arm.rotor_inertias[0]
    # rotor 2: I_m (qd1 + k qd2)^2 - I_m k^2 qd2^2 -> I_m qd1^2 + 2 k I_m qd1 qd2; rotor 3 likewise
    expected = im * np.array([[2, k + 1, k], [k + 1, 1, k], [k, k, 0]])
    assert np.allclose(d, expected, rtol=1e-12)


def test_derivation_is_per_process_and_touches_no_disk(tmp_path, monkeypatch):
    # no disk cache: nothing a foreign or corrupt file could break (or execute)
    monkeypatch.setenv("HOME", str(tmp_path))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    fresh = S.derive("corrected", "reflected", use_cache=False)
    again = S.derive("corrected", "reflected")
    assert again is S.derive("corrected", "reflected")  # one derivation per process
    q, p = np.array([0.1, 0.2, 0.3]), np.linspace(0.1, 2.0, len(S.PARAM_SYMBOLS))
    assert np.array_equal(fresh.B(q, p), again.B(q, p))
    assert list(tmp_path.rglob("*")) == []


def test_bad_choices():
    with pytest.raises(ModelError, match=r"variant: expected one of corrected, as_printed"):
        S.derive("printed")
    with pytest.raises(ModelError, match=r"rotor_model: expected one of full, reflected"):
        S.jacobians("corrected", "ideal")

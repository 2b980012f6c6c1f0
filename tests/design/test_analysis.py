import numpy as np
import pytest
from conftest import sig_round

from arm_drake.design.analysis import (
    ASYMPTOTICALLY_STABLE,
    MARGINALLY_STABLE,
    UNSTABLE,
    analyze,
    classify_stability,
    controllability_matrix,
    numerical_rank,
    observability_matrix,
    sorted_eigenvalues,
)
from arm_drake.model import report_data
from arm_drake.model.linearize import linear_model


def test_eq15_ranks_and_printed_controllability_matrix(cfg):
    A, B = report_data.EQ15_A, report_data.EQ15_B
    an = analyze(A, B, report_data.eq15_C())
    assert an.controllability_rank == 6 and an.observability_rank == 6
    # Eq16 as printed by the code (vpa 6) was computed from the unrounded
    # matrices: compare the as-printed derivation's third block column A^2 B.
    m = linear_model(cfg, "symbolic-as-printed", "report")
    P = controllability_matrix(m.A, m.B)
    assert sig_round(P[3:, 6:9], 6) == pytest.approx(
        np.array([[-5.08464, -0.384203, 0.238877], [0.907679, -0.672066, -0.0212948], [1.045, -0.263638, -0.813094]]),
        rel=1e-12,
    )
    Q = observability_matrix(A, report_data.eq15_C())
    assert np.array_equal(Q[:6], np.eye(6))
    assert np.array_equal(Q[6:9, :3], A[3:, :3])


def test_eq15_marginally_stable():
    assert classify_stability(report_data.EQ15_A).classification == MARGINALLY_STABLE


@pytest.mark.parametrize("source", ["symbolic", "drake", "symbolic-as-printed"])
def test_corrected_and_printed_models_at_report_point(cfg, source):
    m = linear_model(cfg, source, "report")
    an = analyze(m.A, m.B, m.C)
    assert (an.controllability_rank, an.observability_rank) == (6, 6)
    assert an.stability.classification == MARGINALLY_STABLE


def test_equilibrium_model_unstable_by_jordan_block(cfg):
    m = linear_model(cfg, "drake", "equilibrium")
    ev = sorted_eigenvalues(m.A)
    assert np.sum(np.abs(ev) < 1e-6) == 4  # repeated zero eigenvalues
    st = classify_stability(m.A)
    assert st.classification == UNSTABLE
    assert "Jordan" in st.reason


def test_classification_cases():
    assert classify_stability(np.diag([-1.0, -2.0])).classification == ASYMPTOTICALLY_STABLE
    assert classify_stability(np.diag([-1.0, 1e-3])).classification == UNSTABLE
    osc = np.array([[0.0, 1.0], [-4.0, 0.0]])
    two = np.block([[osc, np.zeros((2, 2))], [np.zeros((2, 2)), osc]])
    # repeated +-2j but semisimple (two identical oscillators): marginally stable
    assert classify_stability(two).classification == MARGINALLY_STABLE
    # repeated +-2j with a Jordan block (resonance): unstable
    coupled = two.copy()
    coupled[1, 2] = 1.0
    assert classify_stability(coupled).classification == UNSTABLE
    # double integrator: Jordan block at 0
    assert classify_stability(np.array([[0.0, 1.0], [0.0, 0.0]])).classification == UNSTABLE
    # zero matrix: semisimple zero eigenvalue
    assert classify_stability(np.zeros((2, 2))).classification == MARGINALLY_STABLE


def test_rounding_noise_is_not_instability():
    # The report's code called Eq15 "Unstable" from real parts of order 1e-16.
    rng = np.random.default_rng(0)
    A = report_data.EQ15_A + 1e-14 * rng.normal(size=(6, 6))
    assert classify_stability(A).classification == MARGINALLY_STABLE


def test_uncontrollable_rank():
    A = np.diag([-1.0, -2.0])
    B = np.array([[1.0], [0.0]])
    assert analyze(A, B, np.eye(2)).controllability_rank == 1
    assert numerical_rank(np.zeros((3, 3))) == 0

import numpy as np
import pytest

from arm_drake.design.analysis import sort_poles, sorted_eigenvalues
from arm_drake.design.controller import design_report_controller
from arm_drake.experiments.compare import compare, eq20_matrices, report_code_matrices
from arm_drake.experiments.metrics import PAIRS, exact_step_metrics
from arm_drake.model import report_data
from arm_drake.model.linearize import eq15_model


@pytest.fixture(scope="module")
def setup():
    m = eq15_model()
    c = design_report_controller(m, report_data.EQ19_ALPHA, 5.0)
    return m, c


def test_eq20_has_controller_and_observer_poles(setup):
    m, c = setup
    A20, B20, C20 = eq20_matrices(m.A, m.B, m.C, K=c.sf.K, L=c.L, G=c.sf.G)
    union = sort_poles(np.concatenate([c.sf.poles, c.observer_poles]))
    assert np.allclose(sorted_eigenvalues(A20), union, atol=1e-6)
    # and its reference-to-output response equals state feedback (separation)
    ex20 = exact_step_metrics(A20, B20, C20, np.eye(3))
    exsf = exact_step_metrics(*c.sf.closed_loop(m.A, m.B), m.C, np.eye(3))
    for p in PAIRS:
        assert ex20[p].settling_time_s == pytest.approx(exsf[p].settling_time_s, abs=1e-9)


def test_report_code_matrix_is_not_eq20(setup):
    m, c = setup
    A_aug, B_aug, C_aug = report_code_matrices(m.A, m.B, m.C, K=c.sf.K, L=c.L)
    ev = sorted_eigenvalues(A_aug)
    union = sort_poles(np.concatenate([c.sf.poles, c.observer_poles]))
    assert np.max(np.abs(ev - union)) > 1e-2
    # its prescaler makes its own DC gain the identity
    assert np.allclose(-C_aug @ np.linalg.solve(A_aug, B_aug), np.eye(3), atol=1e-9)


def test_fig5_variants(setup):
    m, c = setup
    err = (0.05, 0.05, 0.05, 0.0, 0.0, 0.0)
    r = compare(m, c, err, t_final=8.0)
    for p in PAIRS:
        assert abs(r.obc.metrics[p].settling_time_s - r.sf.metrics[p].settling_time_s) < 1e-6
    for k in (1, 2, 3):
        assert r.report_code[(k, k)].settling_time_s >= 1.3 * r.sf.metrics[(k, k)].settling_time_s
    # the estimation error visibly changes the response
    diffs = [abs(r.obc_error.metrics[p].settling_time_s - r.sf.metrics[p].settling_time_s) for p in PAIRS]
    assert max(diffs) > 0.05
    pl = r.payload()
    assert len(pl["pairs"]) == 9
    assert set(pl["pairs"][0]) == {"input", "output", "sf_settling_time_s", "obc_settling_time_s",
                                   "obc_estimation_error_settling_time_s", "obc_report_code_settling_time_s"}

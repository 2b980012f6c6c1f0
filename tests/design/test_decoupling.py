"""The decoupling design: the report's poles, each pair on its own joint, zero cross-coupling."""

import numpy as np
import pytest

from arm_drake.config import load_scenario
from arm_drake.systems.kinds import design_controller
from arm_drake.design.decoupling import decoupling_gain, design_decoupling
from arm_drake.design.placement import pole_imaginary_parts, report_poles
from arm_drake.errors import ConfigError, DesignError
from arm_drake.experiments.metrics import ExactStepResponse, exact_step_metrics
from arm_drake.model.linearize import linear_model


@pytest.mark.parametrize("source, at", [("eq15", "report"), ("drake", "report"), ("drake", "equilibrium")])
def test_off_diagonal_responses_are_zero_and_poles_placed(cfg, source, at):
    m = linear_model(cfg, source, at)
    poles = report_poles((5.0, 7.5, 7.3), pole_imaginary_parts(m.A))
    sf = design_decoupling(m.A, m.B, m.C, poles)
    Acl, Br = sf.closed_loop(m.A, m.B)
    placed = np.linalg.eigvals(Acl)
    assert max(np.min(np.abs(placed - p)) for p in poles) < 1e-9 * np.max(np.abs(poles))
    # independent check: the closed loop's transfer at many frequencies is diagonal
    for w in (0.0, 0.3, 1.0, 3.0, 10.0):
        H = m.C @ np.linalg.solve(1j * w * np.eye(6) - Acl, Br)
        assert np.max(np.abs(H - np.diag(np.diag(H)))) < 1e-9 * np.max(np.abs(H))
    t = np.linspace(0.0, 3.0, 301)
    Y = ExactStepResponse(Acl, Br, m.C)(t)  # (T, out, in)
    off = [Y[:, i, j] for i in range(3) for j in range(3) if i != j]
    assert np.max(np.abs(off)) < 1e-9
    met = exact_step_metrics(Acl, Br, m.C, np.eye(3))
    assert all(met[(k, k)].steady_state_error < 1e-9 for k in (1, 2, 3))


def test_each_joint_follows_its_own_pair(eq15_model):
    poles = report_poles((5.0, 7.5, 7.3), pole_imaginary_parts(eq15_model.A))
    K = decoupling_gain(eq15_model.A, eq15_model.B, poles)
    Acl = eq15_model.A - eq15_model.B @ K
    for k in range(3):
        # joint k's (q_k, qd_k) block alone has the k-th pair as eigenvalues
        block = Acl[np.ix_([k, k + 3], [k, k + 3])]
        assert np.allclose(np.sort_complex(np.linalg.eigvals(block)), np.sort_complex(poles[2 * k:2 * k + 2]))


def test_scenario_kind_and_rejections(eq15_model):
    comp = design_controller(eq15_model, load_scenario(scenario_name="Decoupling").design)
    assert comp.sf.placement.startswith("decoupling") and comp.sf.alpha == (5.0, 7.5, 7.3)
    with pytest.raises(ConfigError, match=r"design\.controller\.alpha\[1\]: expected alpha > 0"):
        load_scenario(text="design: {controller: !Decoupling {alpha: [5, -1, 7]}}")
    with pytest.raises(DesignError, match=r"input block B2 is singular: the arm is not fully actuated"):
        B = eq15_model.B.copy()
        B[3:, 2] = B[3:, 1]
        decoupling_gain(eq15_model.A, B, report_poles((5, 7, 7), (1, 1, 1)))
    with pytest.raises(DesignError, match=r"decoupling needs A = \[\[0, I\], \[A21, A22\]\]"):
        decoupling_gain(eq15_model.A.T, eq15_model.B, report_poles((5, 7, 7), (1, 1, 1)))
    with pytest.raises(DesignError, match=r"decoupling takes one conjugate or real pair per joint"):
        decoupling_gain(eq15_model.A, eq15_model.B, [-5 + 1j, -6, -5 - 1j, -7, -8, -9])

"""Design on the drivetrain's own model: Drake's 12-state linearization of the elastic arm against the
two-mass closed form from the symbolic model, the design's poles and steady state, and its loop."""

import dataclasses

import numpy as np
import pytest

import arm_drake as ad
from arm_drake.model.symbolic import derive, param_vector
from arm_drake.systems.drivetrain_model import (
    MakeDrivetrainModelDiagram,
    drivetrain_design,
    drivetrain_linear_model,
    measured_model,
)

K_SPRING, DAMPING = 5000.0, 0.3


@pytest.fixture(scope="module")
def setup(cfg):
    arm = dataclasses.replace(cfg.arm, drivetrain=ad.Drivetrain(joint_stiffness_Nm_per_rad=[K_SPRING] * 3,
                                                                viscous_friction_Nm_s_per_rad=[DAMPING] * 3))
    rigid = ad.linear_model(cfg, "drake", "equilibrium")
    return arm, rigid, drivetrain_linear_model(arm, rigid.q0)


def test_the_linearization_is_the_two_mass_closed_form(cfg, setup):
    """x = [q, theta_m, qdot, w_m]: M(q0) q'' = k (theta - q) - g(q), J w' = u - k (theta - q) - b w, with
    M and dg/dq from the symbolic derivation of the links alone and J = k_r^2 I_m."""
    arm, rigid, m12 = setup
    links = dataclasses.replace(arm, rotor_inertias=[0.0] * 3, drivetrain=ad.Drivetrain())
    sym, p = derive("corrected", "full"), param_vector(links)
    q0 = np.asarray(rigid.q0, dtype=float)
    M, dg = sym.B(q0, p), sym.dg(q0, p)
    J = np.diag(np.asarray(arm.gear_ratios) ** 2 * np.asarray(arm.rotor_inertias))
    k, b, Z, eye = K_SPRING * np.eye(3), DAMPING * np.eye(3), np.zeros((3, 3)), np.eye(3)
    Minv, Jinv = np.linalg.inv(M), np.linalg.inv(J)
    A = np.block([[Z, Z, eye, Z], [Z, Z, Z, eye], [-Minv @ (dg + k), Minv @ k, Z, Z], [Jinv @ k, -Jinv @ k, Z, -Jinv @ b]])
    B = np.vstack([Z, Z, Z, Jinv])
    np.testing.assert_allclose(m12.A, A, rtol=1e-7, atol=1e-7 * np.abs(A).max())
    np.testing.assert_allclose(m12.B, B, rtol=1e-9, atol=1e-12)
    # at rest the motors sit where the springs carry the links' gravity
    np.testing.assert_allclose(m12.q0[3:] - m12.q0[:3], sym.g(q0, p) / K_SPRING, rtol=1e-7)
    np.testing.assert_allclose(m12.u0, sym.g(q0, p), rtol=1e-7)


def test_pole_placement_keeps_the_reports_poles_and_damps_the_springs(cfg, setup):
    arm, rigid, m12 = setup
    case = ad.state_feedback_case(rigid, cfg, "pole_placement")
    sf = drivetrain_design(m12, "pole_placement", spec=case.spec, rigid=case.sf, rigid_model=rigid,
                           spring_damping=0.05)
    poles = np.linalg.eigvals(m12.A - m12.B @ sf.K)
    rigid_poles = case.sf.loop_poles(rigid.A, rigid.B)
    for p in rigid_poles:
        assert np.min(np.abs(poles - p)) < 1e-6 * abs(p)
    springs = sorted(poles, key=abs)[6:]
    np.testing.assert_allclose([-z.real / abs(z) for z in springs], 0.05, rtol=1e-6)
    # the links' angles follow the reference at steady state on the model
    Acl = m12.A - m12.B @ sf.K
    np.testing.assert_allclose(m12.C @ np.linalg.solve(-Acl, m12.B @ sf.G), np.eye(3), atol=1e-9)


def test_lqr_on_the_drivetrain_model_is_drakes_regulator(cfg, setup):
    from pydrake.systems.controllers import LinearQuadraticRegulator

    arm, rigid, m12 = setup
    case = ad.state_feedback_case(rigid, cfg, "lqr")
    sf = drivetrain_design(m12, "lqr", spec=case.spec, rigid=case.sf, rigid_model=rigid)
    Q6 = np.asarray(case.spec.Q)
    Q = np.diag(np.concatenate([Q6[:3], np.zeros(3), Q6[3:], np.zeros(3)]))
    K, _ = LinearQuadraticRegulator(m12.A, m12.B, Q, np.diag(case.spec.R))
    np.testing.assert_allclose(sf.K, K, rtol=1e-9)


def test_the_loop_on_the_elastic_arm_reads_both_sides_and_reaches_the_target(cfg, setup):
    arm, rigid, m12 = setup
    case = ad.state_feedback_case(rigid, cfg, "pole_placement")
    sf = drivetrain_design(m12, "pole_placement", spec=case.spec, rigid=case.sf, rigid_model=rigid)
    cd = MakeDrivetrainModelDiagram(rigid, m12, sf, arm=arm, encoders="both")
    assert cd.L.shape == (12, 6) and cd.design_model.C.shape == (6, 12)
    np.testing.assert_allclose(np.sort_complex(cd.linear_closed_loop_poles()[:12]),
                               np.sort_complex(np.linalg.eigvals(m12.A - m12.B @ sf.K)), rtol=1e-9)
    step = 0.01
    run = ad.run_reference(cd, [step, 0, 0], 4.0, log_period=0.01)
    assert abs(run.y[0, -1] - step) < 0.02 * step and np.max(np.abs(run.y[1:, -1])) < 0.02 * step
    # the estimate of the links' state follows them: the angles to 0.1 % of the step; the rates to a bias of
    # the linear observer on the nonlinear arm (0.5 % of the step per second)
    np.testing.assert_allclose(run.x_hat[:3, -1], run.x[:3, -1] - rigid.x0[:3], atol=1e-3 * step)
    np.testing.assert_allclose(run.x_hat[3:, -1], run.x[3:, -1], atol=5e-3 * step)


def test_rigid_joints_have_no_drivetrain_model():
    with pytest.raises(ad.ModelError, match=r"arm\.drivetrain\.joint_stiffness_Nm_per_rad: the drivetrain's model"):
        drivetrain_linear_model(ad.default_scenario().arm, [0.0, 0.0, 0.0])


@pytest.mark.parametrize("text, message", [
    ("[{kind: decoupling, design_model: drivetrain}]", r"remedies\[0\]\.kind: the kinds that design on the drivetrain"),
    ("[{design_model: drivetrain, friction_compensation: {}}]", r"remedies\[0\]\.design_model: a design on the"),
    ("[{design_model: finite_elements}]", r"remedies\[0\]\.design_model: expected one of rigid, drivetrain"),
    ("[{design_model: drivetrain, spring_damping: 0}]", r"remedies\[0\]\.spring_damping: expected a damping ratio"),
])
def test_a_bad_drivetrain_model_design_is_refused(text, message):
    with pytest.raises(ad.ConfigError, match=message):
        ad.load_scenario(text=f"drivetrain_experiment: {{remedies: {text}}}")


def test_the_experiment_says_which_model_each_unit_used():
    from arm_drake.experiments.drivetrain import evaluate_unit, make_drivetrain_job

    s = ad.load_scenario(text="drivetrain_experiment: {designs: [pole_placement], sweep_designs: [pole_placement], "
                              "remedies: [{encoders: both, design_model: drivetrain}], simulation: {t_final: 2.0}}")
    job = make_drivetrain_job(s)
    name = "pole_placement+dual_encoders+drivetrain_model"
    names = [n for n, _, _ in job.designs]
    unit = {u[0]: k for k, u in enumerate(job.units) if u[1] is None and names[u[2]] == name}
    rigid, _ = evaluate_unit(job, unit["friction"])
    elastic, _ = evaluate_unit(job, unit["elasticity"])
    assert rigid["design_model"] == "rigid (no springs)" and "margins" not in rigid
    assert elastic["design_model"] == "drivetrain" and 0 < elastic["margins"]["input_disk_margin"] < 2
    assert measured_model(drivetrain_linear_model(
        dataclasses.replace(s.arm, drivetrain=ad.Drivetrain(joint_stiffness_Nm_per_rad=[5000.0] * 3)),
        job.model.q0), "both").C.shape == (6, 12)

"""The remedies for the arm as it is, each against an independent computation: the friction feedforward
against its formula and against the frictionless arm, the disturbance observer against its poles and the
closed-form steady state of the loop, the encoders' side against the drivetrain's own states."""

import dataclasses
import json

import numpy as np
import pytest

import arm_drake as ad

STEP = 0.05
FRICTION = ad.Drivetrain(viscous_friction_Nm_s_per_rad=[0.2] * 3, coulomb_friction_Nm=[0.5] * 3)


@pytest.fixture(scope="module")
def model(cfg):
    return ad.linear_model(cfg, "drake", "equilibrium")


@pytest.fixture(scope="module")
def sf(cfg, model):
    return ad.design_controller(model, cfg.design).sf


def _arm(cfg, drivetrain):
    return dataclasses.replace(cfg.arm, drivetrain=drivetrain)


def _run(cd, r, t_final=3.0, disturbance=None):
    return ad.run_reference(cd, r, t_final, disturbance=disturbance, log_period=0.01)


# friction compensation ------------------------------------------------------------------------------------


@pytest.mark.parametrize("velocity", ["measured", "reference", "blend"])
def test_the_feedforward_is_its_formula(velocity):
    b, fc, w, scale = np.array([0.2, 0.3, 0.1]), np.array([0.5, 0.4, 0.6]), 0.02, 0.8
    system = ad.MakeFrictionCompensated(
        ad.MakeStateFeedbackController(ad.StateFeedbackDesign(K=np.zeros((3, 6)), G=np.zeros((3, 3)),
                                                              poles=np.zeros(6)), np.zeros(6), np.zeros(3)),
        b, fc, sign_width=w, scale=scale, velocity=velocity)
    rng = np.random.default_rng(1)
    ctx = system.CreateDefaultContext()
    system.GetInputPort("reference").FixValue(ctx, np.zeros(3))
    for _ in range(5):
        x, ref = rng.normal(size=6) * 0.05, rng.normal(size=6) * 0.05
        system.GetInputPort("estimated_state").FixValue(ctx, x)
        if velocity != "measured":
            system.GetInputPort("reference_derivatives").FixValue(ctx, ref)
        s = np.tanh((ref[:3] / w) ** 2)
        v = {"measured": x[3:], "reference": ref[:3], "blend": s * ref[:3] + (1 - s) * x[3:]}[velocity]
        expected = scale * (b * v + fc * np.tanh(v / w))
        np.testing.assert_allclose(system.GetOutputPort("actuation").Eval(ctx), expected, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(system.GetOutputPort("friction_feedforward").Eval(ctx), expected, rtol=1e-12,
                                   atol=1e-15)


def test_the_drivetrains_own_model_cancels_its_friction(cfg, model, sf):
    """With the arm's own friction model the feedforward is the friction's own expression: the arm with the
    friction and the compensation moves as the frictionless arm does (a separate integration)."""
    ideal = _run(ad.MakeClosedLoopDiagram(model, sf, plant="nonlinear", arm=cfg.arm), [STEP, 0, 0])
    rough = _run(ad.MakeClosedLoopDiagram(model, sf, plant="nonlinear", arm=_arm(cfg, FRICTION)), [STEP, 0, 0])
    compensated = _run(ad.MakeClosedLoopDiagram(model, sf, plant="nonlinear", arm=_arm(cfg, FRICTION),
                                                friction_compensation=ad.FrictionCompensation()), [STEP, 0, 0])
    assert np.max(np.abs(compensated.y - ideal.y)) < 1e-6 * STEP
    assert np.max(np.abs(rough.y - ideal.y)) > 1e-2 * STEP  # the friction the compensation took away


def test_a_wrong_model_leaves_the_friction_it_does_not_cancel(cfg, model, sf):
    under = _run(ad.MakeClosedLoopDiagram(model, sf, plant="nonlinear", arm=_arm(cfg, FRICTION),
                                          friction_compensation=ad.FrictionCompensation(scale=0.5)), [STEP, 0, 0])
    exact = _run(ad.MakeClosedLoopDiagram(model, sf, plant="nonlinear", arm=_arm(cfg, FRICTION),
                                          friction_compensation=ad.FrictionCompensation()), [STEP, 0, 0])
    assert abs(under.y[0, -1] - STEP) > 10 * abs(exact.y[0, -1] - STEP)


def test_the_model_comes_from_an_identification(tmp_path, cfg):
    path = tmp_path / "fit.json"
    path.write_text(json.dumps({"friction": [{"joint": j, "viscous_Nm_s_per_rad": 0.1 * j, "coulomb_Nm": -0.01 + 0.2 * j}
                                             for j in (1, 2, 3)]}))
    fc = ad.FrictionCompensation(identification=str(path))
    fc.validate("design.friction_compensation")
    viscous, coulomb, widths = fc.model(cfg.arm.drivetrain)
    np.testing.assert_allclose(viscous, [0.1, 0.2, 0.3])
    np.testing.assert_allclose(coulomb, [0.19, 0.39, 0.59])
    assert widths == [1e-3] * 3


@pytest.mark.parametrize("text, message", [
    ("{sign_width_rad_per_s: 0}", r"design\.friction_compensation\.sign_width_rad_per_s: expected a width >= 0\.0001"),
    ("{scale: .nan}", r"design\.friction_compensation\.scale: expected a finite number"),
    ("{scale: -1}", r"design\.friction_compensation\.scale: expected a factor from 0 to 10"),
    ("{velocity: fast}", r"design\.friction_compensation\.velocity: expected one of measured, reference, blend"),
    ("{coulomb_Nm: [1.0e300, 1, 1], viscous_Nm_s_per_rad: [0, 0, 0]}",
     r"design\.friction_compensation\.coulomb_Nm\[0\]: expected a gearbox's friction of at most 1000 N m"),
    ("{coulomb_Nm: [1, 1, 1]}", r"design\.friction_compensation\.coulomb_Nm: the model's viscous and Coulomb"),
    ("{coulomb_Nm: [1, 1, -1], viscous_Nm_s_per_rad: [0, 0, 0]}",
     r"design\.friction_compensation\.coulomb_Nm\[2\]: expected a friction >= 0"),
    ("{identification: /nonexistent/fit.json}", r"design\.friction_compensation\.identification: cannot read"),
])
def test_bad_friction_compensation_is_refused_naming_the_field(text, message):
    with pytest.raises(ad.ConfigError, match=message):
        ad.load_scenario(text=f"design: {{friction_compensation: {text}}}")


def test_a_file_that_is_not_identifys_output_is_refused(tmp_path):
    bad = tmp_path / "log.json"
    bad.write_text('{"base_parameters": []}')
    with pytest.raises(ad.ConfigError, match=r"identification: .* is not the output of identify --json"):
        ad.load_scenario(text=f"design: {{friction_compensation: {{identification: '{bad}'}}}}")
    with pytest.raises(ad.ConfigError, match=r"identification: .* is a folder; expected the output of identify"):
        ad.load_scenario(text=f"design: {{friction_compensation: {{identification: '{tmp_path}'}}}}")


def test_friction_compensation_is_refused_on_the_linear_plant(cfg, model, sf):
    with pytest.raises(ad.ModelError, match=r"design\.friction_compensation: the linear plant is the frictionless"):
        ad.MakeClosedLoopDiagram(model, sf, plant="linear", friction_compensation=ad.FrictionCompensation())


# the disturbance observer ---------------------------------------------------------------------------------


def test_the_observer_gain_places_the_poles(model, sf):
    state = 5.0 * sf.loop_poles(model.A, model.B)
    dist = ad.DisturbanceObserver(bandwidth_hz=3.0).disturbance_poles()
    L = ad.disturbance_observer_gain(model.A, model.B, model.C, state_poles=state, disturbance_poles=dist)
    A_a = np.block([[model.A, model.B], [np.zeros((3, 9))]])
    C_a = np.hstack([model.C, np.zeros((3, 3))])
    got = np.sort_complex(np.linalg.eigvals(A_a - L @ C_a))
    np.testing.assert_allclose(got, np.sort_complex(np.concatenate([state, dist])), rtol=1e-8)
    np.testing.assert_allclose(dist, -2 * np.pi * 3.0 * np.array([1.0, 1.1, 1.2]))


def _hand_loop(model, sf, L):
    """The linear loop with the disturbance observer written from the matrices: states [x; z], inputs [r; d]."""
    A, B, C = model.A, model.B, model.C
    A_a = np.block([[A, B], [np.zeros((3, 9))]])
    B_a = np.vstack([B, np.zeros((3, 3))])
    C_a = np.hstack([C, np.zeros((3, 3))])
    F = np.hstack([sf.K, np.eye(3)])  # u = G r - F z
    top = np.hstack([A, -B @ F])
    bottom = np.hstack([L @ C, A_a - L @ C_a - B_a @ F])
    M = np.vstack([top, bottom])
    N = np.vstack([np.hstack([B @ sf.G, B]), np.hstack([B_a @ sf.G, np.zeros((9, 3))])])
    return M, N


def test_a_constant_load_leaves_no_offset_in_closed_form_and_in_the_run(model, sf):
    """The loop's steady state, solved from the matrices: y = r for any constant load d; the Drake run of the
    linear plant ends there, while the law without the observer is left an offset."""
    dob = ad.DisturbanceObserver(bandwidth_hz=2.0)
    L = ad.disturbance_observer_gain(model.A, model.B, model.C, state_poles=5.0 * sf.loop_poles(model.A, model.B),
                                     disturbance_poles=dob.disturbance_poles())
    M, N = _hand_loop(model, sf, L)
    assert np.all(np.linalg.eigvals(M).real < 0)
    r, d = np.array([STEP, 0.0, -STEP]), np.array([2.0, -1.5, 0.7])
    steady = np.linalg.solve(M, -N @ np.concatenate([r, d]))
    np.testing.assert_allclose(model.C @ steady[:6], r, atol=1e-12)
    np.testing.assert_allclose(steady[12:15], d, rtol=1e-9)  # d_hat = d
    run = _run(ad.MakeClosedLoopDiagram(model, sf, plant="linear", disturbance_observer=dob), r, t_final=8.0,
               disturbance=d)
    np.testing.assert_allclose(run.y[:, -1], r, atol=1e-7)
    plain = _run(ad.MakeClosedLoopDiagram(model, sf, plant="linear"), r, t_final=8.0, disturbance=d)
    assert np.max(np.abs(plain.y[:, -1] - r)) > 1e-3


def test_on_the_rigid_arm_a_constant_load_leaves_no_offset(cfg, model, sf):
    """On the nonlinear arm the closed form is the observer's steady state: with y at rest its disturbance
    estimate takes up whatever holds the arm (load and gravity's change), so y = r."""
    dob = ad.DisturbanceObserver(bandwidth_hz=2.0)
    r, d = np.array([STEP, -STEP, STEP]), np.array([1.0, -0.8, 0.5])
    run = _run(ad.MakeClosedLoopDiagram(model, sf, plant="nonlinear", arm=cfg.arm, disturbance_observer=dob), r,
               t_final=8.0, disturbance=d)
    np.testing.assert_allclose(run.y[:, -1], r, atol=1e-6)
    plain = _run(ad.MakeClosedLoopDiagram(model, sf, plant="nonlinear", arm=cfg.arm), r, t_final=8.0, disturbance=d)
    assert np.max(np.abs(plain.y[:, -1] - r)) > 1e-3


def test_its_margins_are_the_controller_that_runs(model, sf):
    """The linearized disturbance-cancelling compensator equals the one written from the matrices
    (u = -[K I] z, z' = (A_a - L C_a - B_a [K I]) z + L y) at every frequency."""
    import control as ct

    dob = ad.DisturbanceObserver(bandwidth_hz=2.0)
    case = ad.state_feedback_case(model, ad.default_scenario(), "pole_placement")
    Kn, measured, _ = ad.running_controller(model, case, plant="linear", disturbance_observer=dob)
    assert measured == "output"
    L = ad.disturbance_observer_gain(model.A, model.B, model.C, state_poles=5.0 * sf.loop_poles(model.A, model.B),
                                     disturbance_poles=dob.disturbance_poles())
    A_a = np.block([[model.A, model.B], [np.zeros((3, 9))]])
    B_a = np.vstack([model.B, np.zeros((3, 3))])
    C_a = np.hstack([model.C, np.zeros((3, 3))])
    F = np.hstack([case.sf.K, np.eye(3)])
    hand = ct.ss(A_a - L @ C_a - B_a @ F, L, F, np.zeros((3, 3)))
    for w in (0.1, 1.0, 10.0, 100.0):
        np.testing.assert_allclose(Kn(1j * w), hand(1j * w), rtol=1e-7, atol=1e-9)
    entry, _ = ad.experiments.margins.margins_entry(model, case, plant="linear", disturbance_observer=dob)
    assert 0 < entry["input"]["multivariable"]["disk_margin"] < 2


@pytest.mark.parametrize("options, message", [
    (dict(L=np.zeros((6, 3))), r"design\.disturbance_observer: it is the loop's observer"),
    (dict(implementation=ad.Implementation(sample_period_s=0.01)),
     r"design\.disturbance_observer: a sampled controller estimates its velocities itself"),
])
def test_a_disturbance_observer_that_does_not_compose_is_refused(cfg, model, sf, options, message):
    with pytest.raises(ad.ModelError, match=message):
        ad.MakeClosedLoopDiagram(model, sf, plant="nonlinear", arm=cfg.arm, t_final=1.0,
                                 disturbance_observer=ad.DisturbanceObserver(), **options)


def test_a_disturbance_observer_before_computed_torque_is_refused(cfg, model):
    ct_sf = ad.state_feedback_case(model, cfg, "computed_torque").sf
    with pytest.raises(ad.ModelError, match=r"design\.disturbance_observer: the kind 'computed_torque' does not act"):
        ad.MakeClosedLoopDiagram(model, ct_sf, plant="nonlinear", arm=cfg.arm,
                                 disturbance_observer=ad.DisturbanceObserver())


@pytest.mark.parametrize("text, message", [
    ("{bandwidth_hz: 0}", r"design\.disturbance_observer\.bandwidth_hz: expected a bandwidth \[Hz\] > 0"),
    ("{bandwidth_hz: -2}", r"design\.disturbance_observer\.bandwidth_hz: expected a bandwidth \[Hz\] > 0"),
    ("{bandwidth_hz: 1e9}", r"design\.disturbance_observer\.bandwidth_hz: expected at most 1000 Hz"),
    ("{state_factor: .inf}", r"design\.disturbance_observer\.state_factor: expected"),
])
def test_bad_disturbance_observer_values_are_refused_naming_the_field(text, message):
    with pytest.raises(ad.ConfigError, match=message):
        ad.load_scenario(text=f"design: {{disturbance_observer: {text}}}")


# where the encoders are -----------------------------------------------------------------------------------


def test_on_rigid_joints_every_encoder_side_reads_the_same_bit_for_bit(cfg, model, sf):
    runs = [_run(ad.MakeClosedLoopDiagram(model, sf, plant="nonlinear", arm=_arm(cfg, FRICTION), encoders=side),
                 [STEP, 0, 0], t_final=1.0) for side in ("motor", "link", "both")]
    for other in runs[1:]:
        assert np.array_equal(other.y, runs[0].y) and np.array_equal(other.u, runs[0].u)


def test_on_elastic_joints_each_side_reads_its_own_states(cfg, model, sf):
    """The encoders' reading against the drivetrain's own states; a link-encoder run starts with the links
    where the encoders read them and the motors where they hold them: theta_m = q + g(q) / k."""
    k = 3000.0
    arm = _arm(cfg, ad.Drivetrain(joint_stiffness_Nm_per_rad=[k] * 3))
    x_start = np.asarray(model.x0, dtype=float)
    for side in ("motor", "link", "both"):
        cd = ad.MakeClosedLoopDiagram(model, sf, plant="nonlinear", arm=arm, encoders=side)
        ctx = cd.diagram.CreateDefaultContext()
        cd.diagram.GetInputPort("reference").FixValue(ctx, np.zeros(3))
        cd.diagram.GetInputPort("torque_disturbance").FixValue(ctx, np.zeros(3))
        cd.loop.set_initial_state(ctx)
        link = cd.diagram.GetOutputPort("state").Eval(ctx)
        motor_sys = cd.diagram.GetSubsystemByName("motor_inertia")
        motor = motor_sys.GetMyContextFromRoot(ctx).get_continuous_state_vector().CopyToVector()
        # link encoders read the links' state itself: the loop has no port of its own for it
        assert cd.diagram.HasOutputPort("sensed_state") == (side != "link")
        sensed = cd.diagram.GetOutputPort("sensed_state" if side != "link" else "state").Eval(ctx)
        expected = {"motor": motor, "link": link, "both": np.concatenate([link[:3], motor[3:]])}[side]
        np.testing.assert_array_equal(sensed, expected)
        np.testing.assert_allclose(sensed, x_start, atol=1e-15)  # the encoders read the start
        if side != "motor":
            g = ad.gravity_torque(dataclasses.replace(cfg.arm, rotor_inertias=[0.0] * 3), link[:3])
            np.testing.assert_allclose(motor[:3] - link[:3], g / k, rtol=1e-9)


def test_dual_encoders_remove_the_deflection_motor_encoders_leave(cfg, model, sf):
    arm = _arm(cfg, ad.Drivetrain(joint_stiffness_Nm_per_rad=[5000.0] * 3))
    ends = {side: _run(ad.MakeClosedLoopDiagram(model, sf, plant="nonlinear", arm=arm, encoders=side),
                       [STEP, 0, 0], t_final=4.0).y[:, -1] for side in ("motor", "both")}
    target = np.array([STEP, 0.0, 0.0])
    assert np.max(np.abs(ends["both"] - target)) < 2e-4 < 1e-3 < np.max(np.abs(ends["motor"] - target))


def test_a_bad_encoder_side_is_refused():
    with pytest.raises(ad.ConfigError, match=r"implementation\.encoders: expected one of motor, link, both, got 'shaft'"):
        ad.load_scenario(text="implementation: {encoders: shaft}")


@pytest.mark.parametrize("text, section", [
    ("implementation: {encoders: both}", "implementation.encoders"),
    ("design: {disturbance_observer: {}}", "design.disturbance_observer"),
    ("design: {friction_compensation: {}}", "design.friction_compensation"),
])
def test_a_command_that_does_not_run_a_remedy_refuses_it(text, section):
    s = ad.load_scenario(text=text)
    ad.check_sections(s, "simulate", "nonlinear")
    with pytest.raises(ad.ConfigError, match=f"^{section.replace('.', r'[.]')}: experiment disturbance does not apply it"):
        ad.check_sections(s, "experiment disturbance")


def test_an_unknown_encoder_side_from_the_api_is_one_line(cfg, model, sf):
    with pytest.raises(ad.ModelError, match=r"^encoders: expected one of motor, link, both, got 'shaft'"):
        ad.MakeClosedLoopDiagram(model, sf, plant="nonlinear", arm=cfg.arm, encoders="shaft")

"""The drivetrain's physics against closed forms: Coulomb breakaway, the flexible joint's resonances, the
motor's torque-speed line, backlash's dead zone; and the section reaching every loop."""

import dataclasses

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

import arm_drake as ad
from arm_drake.model.symbolic import derive, param_vector
from arm_drake.systems.drivetrain import motor_drive_system, transmission_system
from arm_drake.systems.plants import AddPlant

Q0 = np.array([-np.pi / 2, np.pi / 2, 0.0])


def _scenario(drivetrain: str, gravity: float = 0.0):
    return ad.load_scenario(text=f"arm: {{gravity: {gravity}, drivetrain: {drivetrain}}}")


def _plant_with_torque(s, torque):
    """The nonlinear arm of ``s`` driven by a constant joint torque [N m] (report order)."""
    model = ad.linear_model(s, "drake", "report")
    builder = DiagramBuilder()
    ports = AddPlant(builder, "nonlinear", model, s.arm)
    src = builder.AddSystem(ConstantVectorSource(np.asarray(torque, dtype=float)))
    zero = builder.AddSystem(ConstantVectorSource(np.zeros(3)))
    builder.Connect(src.get_output_port(), ports.actuation)
    builder.Connect(zero.get_output_port(), ports.external_torque)
    builder.ExportOutput(ports.state, "state")
    builder.ExportOutput(ports.sensed_state, "sensed")
    for name in ("applied_torque", "motor_current", "motor_voltage"):
        if getattr(ports, name) is not None:
            builder.ExportOutput(getattr(ports, name), name)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    ports.init(context, np.concatenate([Q0, np.zeros(3)]))
    return diagram, context, ports


def _velocity_after(s, torque, t):
    diagram, context, _ = _plant_with_torque(s, torque)
    sim = Simulator(diagram, context)
    sim.AdvanceTo(t)
    return diagram.GetOutputPort("state").Eval(context)[3:]


# --- Coulomb friction -----------------------------------------------------------------------------------

FC, WS = 0.5, 0.01
#: joints 2 and 3 held by a friction far above the reaction torques joint 1's creep puts on them
COULOMB = f"{{coulomb_friction_Nm: [{FC}, 20.0, 20.0], stiction_velocity_rad_per_s: [{WS}, {WS}, {WS}]}}"


@pytest.mark.parametrize("ratio", [0.5, 0.9])
def test_below_the_coulomb_level_a_joint_creeps_at_the_regularizations_speed(ratio):
    # quasi-static: F_c tanh(w / w_s) = tau, so w = w_s atanh(tau / F_c) (the regularization's closed form)
    w = _velocity_after(_scenario(COULOMB), [ratio * FC, 0.0, 0.0], 3.0)
    assert w[0] == pytest.approx(WS * np.arctanh(ratio), rel=1e-3)


def _joint1_inertia(s):
    """M11 [kg m^2] of the rigid arm at Q0 from the independent symbolic model: joint 1's inertia while
    friction holds joints 2 and 3."""
    return derive("corrected", s.arm.rotor_model).B(Q0, param_vector(s.arm))[0, 0]


def test_a_torque_breaks_the_joint_away_at_the_coulomb_level():
    # 1 % below the level the joint creeps below w_s atanh(0.99) = 2.65 w_s; 10 % above it accelerates at
    # (tau - F_c) / M11 once past the regularization's width (from 2 s on, w > 5 w_s: tanh within 2e-4 of 1)
    s = _scenario(COULOMB)
    below = _velocity_after(s, [0.99 * FC, 0.0, 0.0], 3.0)[0]
    assert below <= WS * np.arctanh(0.99) * 1.001
    gain = _velocity_after(s, [1.1 * FC, 0.0, 0.0], 3.0)[0] - _velocity_after(s, [1.1 * FC, 0.0, 0.0], 2.0)[0]
    assert gain == pytest.approx(0.1 * FC / _joint1_inertia(s), rel=0.01)


def test_a_torque_ramp_breaks_away_at_the_coulomb_level():
    """tau = rate t: the joint leaves the creep (w > 10 w_s) only once tau has passed F_c (creep alone would
    need tau = F_c (1 - 4e-9)), and no later than the ramp's lag past it: past F_c the link gains
    rate (t - t_c)^2 / (2 M11), so tau - F_c <= sqrt(2 M11 10 w_s rate)."""
    from pydrake.systems.primitives import Integrator

    s = _scenario(COULOMB)
    model = ad.linear_model(s, "drake", "report")
    builder = DiagramBuilder()
    ports = AddPlant(builder, "nonlinear", model, s.arm)
    rate = 0.02  # N m/s: slow against the creep's time constant M11 w_s / F_c
    ramp = builder.AddSystem(Integrator(3))
    slope = builder.AddSystem(ConstantVectorSource(np.array([rate, 0.0, 0.0])))
    builder.Connect(slope.get_output_port(), ramp.get_input_port())
    builder.Connect(ramp.get_output_port(), ports.actuation)
    zero = builder.AddSystem(ConstantVectorSource(np.zeros(3)))
    builder.Connect(zero.get_output_port(), ports.external_torque)
    builder.ExportOutput(ports.state, "state")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    ports.init(context, np.concatenate([Q0, np.zeros(3)]))
    sim = Simulator(diagram, context)
    t, breakaway = 0.0, None
    while t < 2 * FC / rate:
        t += 0.05
        sim.AdvanceTo(t)
        if diagram.GetOutputPort("state").Eval(context)[3] > 10 * WS:
            breakaway = rate * t
            break
    assert breakaway is not None
    assert FC <= breakaway <= FC + np.sqrt(2 * _joint1_inertia(s) * 10 * WS * rate)


# --- elasticity -----------------------------------------------------------------------------------------

K = 5000.0
ELASTIC = f"{{joint_stiffness_Nm_per_rad: [{K}, {K}, {K}]}}"


def _linearized_plant(s):
    """Drake's linearization of the elastic arm alone (its own diagram and context) at rest at Q0."""
    from pydrake.systems.primitives import Linearize

    model = ad.linear_model(s, "drake", "report")
    builder = DiagramBuilder()
    ports = AddPlant(builder, "nonlinear", model, s.arm)
    builder.ExportInput(ports.actuation, "actuation")
    builder.ExportInput(ports.external_torque, "d")
    builder.ExportOutput(ports.state, "state")
    builder.ExportOutput(ports.sensed_state, "sensed")
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    ports.init(context, np.concatenate([Q0, np.zeros(3)]))
    diagram.get_input_port(0).FixValue(context, np.zeros(3))
    diagram.get_input_port(1).FixValue(context, np.zeros(3))
    lin = Linearize(diagram, context)
    # the link's and the motors' coordinates among the diagram's states, found by probing
    xc = context.get_continuous_state_vector()
    n = xc.size()
    link, motor = [], []
    for k in range(n):
        e = np.zeros(n)
        e[k] = 1.0
        probe = context.Clone()
        probe.SetContinuousState(e)
        if np.any(diagram.GetOutputPort("state").Eval(probe)):
            link.append(k)
        if np.any(diagram.GetOutputPort("sensed").Eval(probe)):
            motor.append(k)
    return lin.A(), link, motor


def _frequencies(A):
    w = np.sort(np.abs(np.linalg.eigvals(A).imag))
    return np.unique(np.round(w[w > 1e-3], 9))  # the rigid-body modes at rest are 0 (to rounding)


def test_the_flexible_joints_resonances_equal_the_two_mass_closed_forms():
    s = _scenario(ELASTIC)
    A, link, motor = _linearized_plant(s)
    assert len(link) == len(motor) == 6
    # closed forms from the independent symbolic model of the links alone (no rotor inertia on the link side)
    links_only = dataclasses.replace(s.arm, rotor_inertias=[0.0, 0.0, 0.0], drivetrain=ad.Drivetrain())
    M = derive("corrected", "full").B(Q0, param_vector(links_only))
    J = np.diag(np.asarray(s.arm.gear_ratios) ** 2 * np.asarray(s.arm.rotor_inertias))
    Kd = K * np.eye(3)
    # locked rotor: K q = w^2 M q; free: [[M, 0], [0, J]] against [[K, -K], [-K, K]]
    locked = np.sqrt(np.sort(np.linalg.eigvals(np.linalg.solve(M, Kd)).real))
    big_M = np.block([[M, np.zeros((3, 3))], [np.zeros((3, 3)), J]])
    big_K = np.block([[Kd, -Kd], [-Kd, Kd]])
    lam = np.sort(np.linalg.eigvals(np.linalg.solve(big_M, big_K)).real)
    free = np.sqrt(lam[lam > 1e-6 * lam.max()])
    # Drake's: the link block alone is the locked-rotor system (the motors' angles are then inputs)
    idx = np.array(link)
    np.testing.assert_allclose(_frequencies(A[np.ix_(idx, idx)]), locked, rtol=1e-6)
    np.testing.assert_allclose(_frequencies(A), free, rtol=1e-6)
    # and the scalar two-mass form, w_free^2 = w_locked^2 (1 + J_l / J_m), holds for a single joint
    m11, j11 = M[0, 0], J[0, 0]
    assert np.sqrt(K * (m11 + j11) / (m11 * j11)) == pytest.approx(np.sqrt(K / m11) * np.sqrt(1 + m11 / j11))


def test_the_encoder_measures_the_motor_side_and_gravity_deflects_the_gear():
    # at rest the motors read the pose asked for; the links hang below by g(q) / k, g from the symbolic model
    s = _scenario(ELASTIC, gravity=9.81)
    diagram, context, _ = _plant_with_torque(s, np.zeros(3))
    x = diagram.GetOutputPort("state").Eval(context)
    sensed = diagram.GetOutputPort("sensed").Eval(context)
    np.testing.assert_allclose(sensed[:3], Q0)
    g = derive("corrected", "full").g(x[:3], param_vector(s.arm))
    np.testing.assert_allclose(sensed[:3] - x[:3], g / K, rtol=1e-9, atol=1e-15)
    assert np.max(np.abs(g / K)) > 1e-3  # a deflection the test can see


# --- backlash -------------------------------------------------------------------------------------------

def test_the_gear_transmits_nothing_inside_the_play_and_the_spring_outside():
    gear = transmission_system([1000.0, 2000.0, 3000.0], [0.02, 0.0, 0.01])
    ctx = gear.CreateDefaultContext()
    for d in (-0.03, -0.01, 0.0, 0.005, 0.0101, 0.04):
        gear.get_input_port().FixValue(ctx, np.array([d, d, d, 9.0, 9.0, 9.0, 0.0, 0.0, 0.0, 7.0, 7.0, 7.0]))
        out = gear.get_output_port().Eval(ctx)
        expect = [1000.0 * np.sign(d) * max(abs(d) - 0.01, 0.0), 2000.0 * d, 3000.0 * np.sign(d) * max(abs(d) - 0.005, 0)]
        np.testing.assert_allclose(out, expect, atol=1e-12)


# --- the motor ------------------------------------------------------------------------------------------

def test_the_motors_torque_speed_line_is_kt_v_minus_ke_w_over_r_through_the_gear():
    motor = ad.Motor(torque_constant_Nm_per_A=[0.03, 0.05, 0.02], resistance_ohm=[0.3, 1.0, 2.0],
                     voltage_limit_V=[24.0, 48.0, 12.0], current_limit_A=[1e6, 1e6, 1e6])
    k = np.array([100.0, 50.0, 160.0])
    drive = motor_drive_system(motor, k)
    ctx = drive.CreateDefaultContext()
    kt, r, v = (np.array(getattr(motor, f)) for f in ("torque_constant_Nm_per_A", "resistance_ohm", "voltage_limit_V"))
    for w in (0.0, 1.0, 3.0, -2.0):
        speed = np.full(3, w)
        drive.get_input_port().FixValue(ctx, np.concatenate([np.full(3, 1e9), np.full(3, 5.0), speed]))
        out = drive.get_output_port().Eval(ctx)
        # the motor turns k w; its torque Kt (V - Ke k w) / R, Ke = Kt in SI, gives k times that at the joint
        np.testing.assert_allclose(out[:3], k * kt * (v - kt * k * w) / r, rtol=1e-12)
        np.testing.assert_allclose(out[6:], v, rtol=1e-12)  # at the line the amplifier is at its supply
    # the current limit caps the torque at k Kt I_max, and a small command passes untouched
    limited = dataclasses.replace(motor, current_limit_A=[2.0, 2.0, 2.0])
    drive = motor_drive_system(limited, k)
    ctx = drive.CreateDefaultContext()
    drive.get_input_port().FixValue(ctx, np.concatenate([np.full(3, 1e9), np.zeros(6)]))
    np.testing.assert_allclose(drive.get_output_port().Eval(ctx)[:3], k * kt * 2.0)
    drive.get_input_port().FixValue(ctx, np.concatenate([[0.5, -0.25, 0.1], [2.0, 2.0, 2.0], [0.1, 0.1, 0.1]]))
    out = drive.get_output_port().Eval(ctx)
    np.testing.assert_allclose(out[:3], [0.5, -0.25, 0.1])
    i = np.array([0.5, -0.25, 0.1]) / (k * kt)
    np.testing.assert_allclose(out[3:6], i)
    np.testing.assert_allclose(out[6:], r * i + kt * k * 0.1)


def test_a_motor_limited_arm_cannot_hold_a_load_above_its_current_limit():
    # 100 x 0.0302 N m/A x 1 A = 3.02 N m at joint 1: below the 7.36 N m gravity needs there
    s = _scenario("{motor: {current_limit_A: [1.0, 1.0, 1.0]}}", gravity=9.81)
    diagram, context, _ = _plant_with_torque(s, [7.36, 7.36, 1.23])
    applied = diagram.GetOutputPort("applied_torque").Eval(context)
    np.testing.assert_allclose(applied, [3.02, 3.02, 1.23], rtol=1e-9)
    np.testing.assert_allclose(diagram.GetOutputPort("motor_current").Eval(context)[:2], [1.0, 1.0])


# --- the section reaches the loop -----------------------------------------------------------------------

def test_a_loop_on_the_elastic_arm_feeds_back_the_motor_side():
    s = ad.load_scenario(text=f"arm: {{drivetrain: {ELASTIC}}}")
    cd = ad.build_for(s, "sf", "nonlinear")
    names = {sys.get_name() for sys in cd.diagram.GetSystems()}
    assert {"motor_inertia", "gear_transmission", "sensor_C"} <= names
    rigid = ad.build_for(ad.default_scenario(), "sf", "nonlinear")
    assert "motor_inertia" not in {sys.get_name() for sys in rigid.diagram.GetSystems()}


def test_the_linear_plant_refuses_a_drivetrain():
    s = _scenario("{coulomb_friction_Nm: [0.1, 0.1, 0.1]}", gravity=9.81)
    with pytest.raises(ad.ConfigError, match=r"^arm\.drivetrain: simulate runs the linear plant"):
        ad.build_for(s, "sf", "linear")
    with pytest.raises(ad.ConfigError, match=r"^arm\.drivetrain: experiment margins takes the margins"):
        ad.run_experiment("margins", s)


FRICTION_ONLY = "arm: {drivetrain: {coulomb_friction_Nm: [0.2, 0.2, 0.2]}}"


def _names(diagram):
    out = set()
    for sys_ in diagram.GetSystems():
        out.add(sys_.get_name())
        if hasattr(sys_, "GetSystems"):
            out |= _names(sys_)
    return out


def test_every_builder_of_the_nonlinear_arm_puts_the_drivetrain_in_it():
    """The section is applied where the arm is built (AddPlant): the sweep's, the map's and the tracking
    samples' jobs carry it on their arm, and the loops they build hold the friction."""
    import pickle

    from arm_drake.experiments.robustness import _Runner
    from arm_drake.experiments.workspace import _loops

    s = ad.load_scenario(text=FRICTION_ONLY + "\nworkspace: {designs: [pole_placement], cells: [2, 2]}")
    job = ad.make_job(s)
    assert job.arm.drivetrain == s.arm.drivetrain
    assert all("coulomb_friction" in _names(cd.diagram) for _, cd in _Runner(job, job.arm).loops)
    ws = ad.make_workspace_job(s)
    assert all("coulomb_friction" in _names(cd.diagram) for _, cd in _loops(pickle.dumps(ws)))
    assert "coulomb_friction" in _names(ad.build_for(s, "obc", "nonlinear").diagram)
    noisy = ad.MakeNoisyLoop(ad.linear_model(s, "drake", "equilibrium"),
                             ad.design_controller(ad.linear_model(s, "drake", "equilibrium"), s.design).sf,
                             ad.design_controller(ad.linear_model(s, "drake", "equilibrium"), s.design).L,
                             plant="nonlinear", arm=s.arm, noise=s.noise)
    assert "coulomb_friction" in _names(noisy.diagram)


def test_a_sampled_controller_on_modelled_motors_is_refused():
    s = ad.load_scenario(text="arm: {drivetrain: {motor: {}}}\nimplementation: {sample_period_s: 0.001}")
    with pytest.raises(ad.ConfigError, match=r"^arm\.drivetrain\.motor: simulate runs a sampled controller"):
        ad.build_for(s, "sf", "nonlinear")
    with pytest.raises(ad.ConfigError, match=r"^arm\.drivetrain\.motor: experiment digital runs a sampled"):
        ad.run_experiment("digital", ad.load_scenario(text="arm: {drivetrain: {motor: {}}}"))

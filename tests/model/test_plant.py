import dataclasses
from pathlib import Path

import numpy as np
import pytest
from conftest import rel_err

from arm_drake.errors import ConfigError
from arm_drake.model import symbolic as S
from arm_drake.model.plant import MakeArmPlant, arm_indexing, dynamics_terms
from arm_drake.model.urdf import ACTUATOR_NAMES, make_urdf, packaged_urdf_text

REPO = Path(__file__).resolve().parents[2]


def test_committed_urdf_is_what_the_default_generates(cfg):
    assert (REPO / "urdf" / "arm3dof.urdf").read_text() == make_urdf(cfg.arm)
    assert packaged_urdf_text() == make_urdf(cfg.arm)


def test_urdf_follows_parameters(cfg):
    arm = dataclasses.replace(cfg.arm, link_masses=(0.7, 0.5, 0.5))
    plant = MakeArmPlant(arm)
    assert plant.GetBodyByName("link1").default_mass() == pytest.approx(0.7)
    assert make_urdf(arm) != make_urdf(cfg.arm)


@pytest.mark.parametrize("rotor_model", ["full", "reflected"])
def test_plant_structure_and_physical_inertias(cfg, rotor_model):
    arm = cfg.arm.with_rotor_model(rotor_model)
    plant = MakeArmPlant(arm)
    assert plant.num_positions() == 3 and plant.num_velocities() == 3 and plant.num_actuators() == 3
    assert plant.time_step() == 0.0
    assert plant.gravity_field().gravity_vector() == pytest.approx([0, 0, -9.81])
    ctx = plant.CreateDefaultContext()
    for name in ("link1", "link2", "link3", "motor1", "motor2", "motor3"):
        body = plant.GetBodyByName(name)
        M = body.CalcSpatialInertiaInBodyFrame(ctx)
        assert M.IsPhysicallyValid(), name
    for i, an in enumerate(ACTUATOR_NAMES):
        act = plant.GetJointActuatorByName(f"{an}_actuator")
        assert act.default_gear_ratio() == pytest.approx(arm.gear_ratios[i])
        expected = arm.rotor_inertias[i] * (1 - 1 / arm.gear_ratios[i]) if rotor_model == "full" else arm.rotor_inertias[i]
        assert act.default_rotor_inertia() == pytest.approx(expected, rel=1e-15)


def test_full_rotor_needs_gear_ratio_at_least_one(cfg):
    arm = dataclasses.replace(cfg.arm, gear_ratios=(100.0, 0.5, 100.0), rotor_inertias=(5e-5, 1e-6, 5e-5))
    with pytest.raises(ConfigError, match=r"arm\.gear_ratios\[1\]: rotor_model full .* needs k >= 1"):
        make_urdf(arm)
    make_urdf(arm.with_rotor_model("reflected"))  # fine there


def test_q0_hangs_link1_down(cfg):
    plant = MakeArmPlant(cfg.arm)
    ctx = plant.CreateDefaultContext()
    plant.SetPositions(ctx, arm_indexing(plant).to_plant_state(list(cfg.operating_point.q) + [0, 0, 0])[:3])
    p2 = plant.GetBodyByName("link2").EvalPoseInWorld(ctx).translation()
    tip = plant.GetBodyByName("link3").EvalPoseInWorld(ctx).multiply([0.5, 0, 0])
    assert p2 == pytest.approx([0, 0, -0.5], abs=1e-12)  # world z is up
    assert tip == pytest.approx([1.0, 0, -0.5], abs=1e-12)


@pytest.mark.parametrize("rotor_model", ["full", "reflected"])
def test_drake_dynamics_equal_symbolic_at_random_states(cfg, rotor_model):
    arm = cfg.arm.with_rotor_model(rotor_model)
    plant = MakeArmPlant(arm)
    ctx = plant.CreateDefaultContext()
    idx = arm_indexing(plant)
    sym = S.derive("corrected", rotor_model)
    p = S.param_vector(arm)
    rng = np.random.default_rng(42)
    for _ in range(60):
        q, qd = rng.uniform(-np.pi, np.pi, 3), rng.uniform(-5, 5, 3)
        M, Cv, g = dynamics_terms(plant, ctx, q, qd, index=idx)
        assert rel_err(M, sym.B(q, p)) < 1e-9
        assert rel_err(Cv, sym.C(q, qd, p) @ qd) < 1e-9
        assert rel_err(g, sym.g(q, p)) < 1e-9


def test_drake_matches_symbolic_with_other_parameters(cfg):
    # A non-symmetric arm, so that no coincidence (a1 == a2, equal masses) hides an error.
    arm = dataclasses.replace(
        cfg.arm,
        link_lengths=(0.6, 0.4, 0.3),
        com_distances=(0.2, 0.25, 0.1),
        link_masses=(1.2, 0.8, 0.3),
        link_inertias=(0.03, 0.01, 0.002),
        motor_masses=(0.4, 0.6, 0.2),
        rotor_inertias=(4e-5, 2e-5, 1e-5),
        gear_ratios=(80.0, 50.0, 30.0),
        gravity=9.0,
    )
    for rotor_model in ("full", "reflected"):
        a = arm.with_rotor_model(rotor_model)
        plant = MakeArmPlant(a)
        ctx = plant.CreateDefaultContext()
        sym = S.derive("corrected", rotor_model)
        p = S.param_vector(a)
        rng = np.random.default_rng(7)
        for _ in range(10):
            q, qd = rng.uniform(-np.pi, np.pi, 3), rng.uniform(-5, 5, 3)
            M, Cv, g = dynamics_terms(plant, ctx, q, qd)
            assert rel_err(M, sym.B(q, p)) < 1e-9
            assert rel_err(Cv, sym.C(q, qd, p) @ qd) < 1e-9
            assert rel_err(g, sym.g(q, p)) < 1e-9


def test_reflected_and_full_plants_differ(cfg):
    q, qd = np.array([0.1, 0.2, 0.3]), np.zeros(3)
    Ms = []
    for rm in ("full", "reflected"):
        plant = MakeArmPlant(cfg.arm.with_rotor_model(rm))
        Ms.append(dynamics_terms(plant, plant.CreateDefaultContext(), q, qd)[0])
    im, k = cfg.arm.rotor_inertias[0], cfg.arm.gear_ratios[0]
    assert Ms[0][0, 1] - Ms[1][0, 1] == pytest.approx(im * (k + 1), rel=1e-9)


def test_the_plant_does_not_clamp_actuation_the_loops_saturation_does(cfg):
    """Drake's continuous MultibodyPlant would clamp u to a URDF's <limit effort>; the arm's URDF has none, so
    arm.effort_limits act once, as the loop's Saturation (whose output is the applied torque), and a run
    without limits needs no other arm."""
    import dataclasses

    from arm_drake.model.plant import MakeArmPlant

    def accel(arm, u):
        plant = MakeArmPlant(arm)
        ctx = plant.CreateDefaultContext()
        plant.get_actuation_input_port().FixValue(ctx, np.asarray(u, float))
        return plant.EvalTimeDerivatives(ctx).CopyToVector()[3:]

    limited = dataclasses.replace(cfg.arm, effort_limits=[8.0, 8.0, 1.3])
    assert "<limit" not in make_urdf(limited)
    assert np.array_equal(accel(limited, [50.0, 0, 0]), accel(cfg.arm, [50.0, 0, 0]))
    assert np.array_equal(accel(limited, [0, 0, -5.0]), accel(cfg.arm, [0, 0, -5.0]))
    assert not np.allclose(accel(cfg.arm, [50.0, 0, 0]), accel(cfg.arm, [8.0, 0, 0]))
    # what a URDF with <limit effort> would do instead (the second clamp the loop no longer has)
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant

    text = make_urdf(limited).replace('<axis xyz="0 0 1"/>', '<axis xyz="0 0 1"/><limit effort="8.0"/>')
    clamped = MultibodyPlant(0.0)
    Parser(clamped).AddModelsFromString(text, "urdf")
    clamped.Finalize()
    assert [clamped.GetJointActuatorByName(f"motor{i}_actuator").effort_limit() for i in (1, 2, 3)] == [8.0] * 3


def test_context_parameters_equal_a_plant_rebuilt_from_the_perturbed_urdf(cfg):
    import dataclasses

    from arm_drake.model.plant import MakeArmPlant, SetArmParameters, dynamics_terms, needs_rebuild

    p = dataclasses.replace(cfg.arm, link_masses=[0.6, 0.4, 0.55], motor_masses=[0.45, 0.7, 0.3],
                            com_distances=[0.2, 0.3, 0.27], link_inertias=[0.012, 0.009, 0.011],
                            rotor_inertias=[6e-5, 4e-5, 5.5e-5], gear_ratios=[90.0, 110.0, 100.0])
    assert not needs_rebuild(p, cfg.arm)
    assert needs_rebuild(dataclasses.replace(cfg.arm, link_lengths=[0.5, 0.6, 0.5]), cfg.arm)
    nominal = MakeArmPlant(cfg.arm)
    ctx, untouched = nominal.CreateDefaultContext(), nominal.CreateDefaultContext()
    SetArmParameters(nominal, ctx, p)
    rebuilt = MakeArmPlant(p)
    rctx = rebuilt.CreateDefaultContext()
    rng = np.random.default_rng(5)
    for _ in range(10):
        q, v = rng.uniform(-3, 3, 3), rng.uniform(-2, 2, 3)
        for a, b in zip(dynamics_terms(nominal, ctx, q, v), dynamics_terms(rebuilt, rctx, q, v)):
            assert np.allclose(a, b, rtol=1e-12, atol=1e-12)
        # and the parameters did change something
        assert not np.allclose(dynamics_terms(nominal, untouched, q, v)[0], dynamics_terms(rebuilt, rctx, q, v)[0])


def test_drake_kinematics_put_the_joints_and_tip_where_the_report_s_forward_kinematics_does(cfg):
    # the report's frame is the world's x-z plane (x = a cos theta, y up -> world z)
    from arm_drake.model.plant import joint_and_tip_positions

    plant = MakeArmPlant(cfg.arm)
    ctx = plant.CreateDefaultContext()
    rng = np.random.default_rng(11)
    for q in [np.array(cfg.operating_point.q)] + [rng.uniform(-np.pi, np.pi, 3) for _ in range(5)]:
        th = np.cumsum(q)
        a = np.asarray(cfg.arm.link_lengths)
        x = np.concatenate([[0.0], np.cumsum(a * np.cos(th))])
        z = np.concatenate([[0.0], np.cumsum(a * np.sin(th))])
        P = joint_and_tip_positions(plant, ctx, q, cfg.arm)
        assert np.allclose(P, np.c_[x, np.zeros(4), z], atol=1e-12)

"""The drivetrain's values are bounded by physics and by work, at load, naming the field (each of these ran
for ever, ended in Drake's "Detected NaN in the actuation input port", or exited 0 with an absurd number)."""

import numpy as np
import pytest

import arm_drake as ad


@pytest.mark.parametrize("text, message", [
    ("arm: {drivetrain: {coulomb_friction_Nm: [0.5, 0.5, 0.5], stiction_velocity_rad_per_s: [1.0e-300, 1.0e-3, 1.0e-3]}}",
     r"arm\.drivetrain\.stiction_velocity_rad_per_s\[0\]: expected a width the integrator steps through of at least 1e-05"),
    ("arm: {drivetrain: {coulomb_friction_Nm: [1.0e300, 0, 0]}}",
     r"arm\.drivetrain\.coulomb_friction_Nm\[0\]: expected a gearbox's friction of at most 1000 N m"),
    ("arm: {drivetrain: {viscous_friction_Nm_s_per_rad: [0, 1.0e300, 0]}}",
     r"arm\.drivetrain\.viscous_friction_Nm_s_per_rad\[1\]: expected a gearbox's damping of at most 1000"),
    ("arm: {drivetrain: {joint_stiffness_Nm_per_rad: [1.0e12, 1.0e12, 1.0e12]}}",
     r"arm\.drivetrain\.joint_stiffness_Nm_per_rad\[0\]: expected a spring .* at most 1e\+07 N m/rad"),
    ("arm: {drivetrain: {joint_stiffness_Nm_per_rad: [1.0e-6, 1.0e-6, 1.0e-6]}}",
     r"arm\.drivetrain\.joint_stiffness_Nm_per_rad\[0\]: expected a spring .* at least 100 N m/rad"),
    ("arm: {drivetrain: {motor: {torque_constant_Nm_per_A: [1.0e300, 0.03, 0.03]}}}",
     r"arm\.drivetrain\.motor\.torque_constant_Nm_per_A\[0\]: expected a motor's torque constant of at most 10"),
    ("drivetrain_experiment: {mesh_stiffness_Nm_per_rad: 1.0e12}",
     r"drivetrain_experiment\.mesh_stiffness_Nm_per_rad: expected a spring .* at most 1e\+07"),
    ("drivetrain_experiment: {coulomb_sweep_Nm: [0.1, 1.0e300]}",
     r"drivetrain_experiment\.coulomb_sweep_Nm\[1\]: expected a gearbox's friction of at most 1000 N m"),
    ("drivetrain_experiment: {stiction_velocity_rad_per_s: 1.0e-300}",
     r"drivetrain_experiment\.stiction_velocity_rad_per_s: expected a width .* at least 1e-05"),
    ("arm: {drivetrain: {coulomb_friction_Nm: [0.5, 0.5, 0.5]}}\nrobustness: {uncertainty: {coulomb_friction_Nm: 1.0e300}}",
     r"robustness\.uncertainty\.coulomb_friction_Nm: expected a relative spread >= 0 and at most 10"),
])
def test_a_drivetrain_value_beyond_its_bounds_is_refused_naming_the_field(text, message):
    with pytest.raises(ad.ConfigError, match=message):
        ad.load_scenario(text=text)


def test_the_typical_values_and_the_sweeps_load():
    s = ad.load_scenario(text="arm: {drivetrain: {coulomb_friction_Nm: [0.5, 0.5, 0.5], "
                              "joint_stiffness_Nm_per_rad: [1000, 5000, 50000], backlash_rad: [0.0087, 0, 0]}}")
    assert s.arm.drivetrain.elastic()


def test_a_run_that_starts_at_an_absurd_state_is_refused_whatever_it_does_next():
    """The divergence check is relative to the start and absolute: a start beyond the bound is no run (with
    a spring of 1e-6 N m/rad the links started 1e7 rad below their motors, and the run exited 0)."""
    s = ad.default_scenario()
    model = ad.linear_model(s, "eq15", "report")
    cd = ad.build_for(s, "sf", "linear", source="eq15")
    with pytest.raises(ad.SimulationError, match=r"the run starts at a state beyond simulation\.divergence_bound = 1000"):
        ad.run_reference(cd, np.zeros(3), 1.0, x_initial_offset=[5000.0, 0, 0, 0, 0, 0])
    # and an offset inside the bound runs
    run = ad.run_reference(cd, np.zeros(3), 0.2, x_initial_offset=[0.01, 0, 0, 0, 0, 0])
    assert np.isfinite(run.y).all() and model.A.shape == (6, 6)

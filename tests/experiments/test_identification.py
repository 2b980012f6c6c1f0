"""excite and identify: recovery on a perturbed arm with friction (noise-free to 1e-6, noisy within its
standard errors), the log's format, and one line for each kind of bad log."""

import subprocess
import sys

import numpy as np
import pytest

import arm_drake as ad
from arm_drake.experiments.identification import (
    COLUMNS,
    LOG_SIGNATURE,
    UNITS_LINE,
    identify,
    log_text,
    read_log,
    run_excitation,
    true_base_parameters,
    with_noise,
)
from arm_drake.experiments.robustness import sample_arm
from arm_drake.model.symbolic import derive, param_vector

FRICTION = ("drivetrain: {viscous_friction_Nm_s_per_rad: [0.2, 0.15, 0.1], coulomb_friction_Nm: [0.5, 0.3, 0.2]}")


@pytest.fixture(scope="module")
def truth():
    """A perturbed arm (robustness sample 3 of seed 7) with friction, and its noise-free 12 s log."""
    s = ad.load_scenario(text=f"arm: {{{FRICTION}}}\nidentification: {{duration_s: 12.0, filter_window_s: 0.01}}")
    arm = sample_arm(s.arm, s.robustness.uncertainty, 7, 3)[0]
    import dataclasses

    s = dataclasses.replace(s, arm=arm)
    return s, run_excitation(s, noise=False)


def _estimates(res):
    base = np.array([b["estimate"] for b in res["base_parameters"]])
    fr = np.array([[f["viscous_Nm_s_per_rad"], f["coulomb_Nm"]] for f in res["friction"]])
    return base, fr


def test_a_noise_free_log_gives_the_arms_friction_mass_matrix_and_gravity(truth):
    s, log = truth
    res = identify(log, s)
    base, fr = _estimates(res)
    d = s.arm.drivetrain
    np.testing.assert_allclose(fr[:, 0], d.viscous_friction_Nm_s_per_rad, rtol=1e-4)
    np.testing.assert_allclose(fr[:, 1], d.coulomb_friction_Nm, rtol=1e-4)
    # M(q0) and g(q0) against the independent symbolic model of the perturbed arm
    sym = derive("corrected", s.arm.rotor_model)
    q0, p = np.asarray(s.operating_point.q), param_vector(s.arm)
    M, g = sym.B(q0, p), sym.g(q0, p)
    assert np.max(np.abs(np.array(res["mass_matrix_at_q0"]) - M)) <= 1e-6 * np.max(np.abs(M))
    assert np.max(np.abs(np.array(res["gravity_at_q0_Nm"]) - g)) <= 1e-6 * np.max(np.abs(g))
    np.testing.assert_allclose(base, true_base_parameters(s.arm), rtol=1e-4, atol=1e-6)
    assert max(res["validation"]["torque_rms_error_Nm"]) < 1e-3


@pytest.mark.slow
def test_on_noisy_logs_the_truth_lies_within_three_standard_errors(truth):
    """20 seeds of the sensors' noise on one run (the noise does not act on the run): at least 95 % of the
    parameters' estimates within 3 standard errors of the truth, with the section's default filter."""
    import dataclasses

    s, log = truth
    s = dataclasses.replace(s, identification=dataclasses.replace(s.identification, filter_window_s=0.1))
    d = s.arm.drivetrain
    true = np.concatenate([true_base_parameters(s.arm), d.viscous_friction_Nm_s_per_rad, d.coulomb_friction_Nm])
    inside = []
    for seed in range(20):
        res = identify(with_noise(log, s.identification, seed), s)
        base, fr = _estimates(res)
        est = np.concatenate([base, fr[:, 0], fr[:, 1]])
        se = np.array([b["std_error"] for b in res["base_parameters"]]
                      + [f["viscous_std_error"] for f in res["friction"]]
                      + [f["coulomb_std_error"] for f in res["friction"]])
        inside.append(np.abs(est - true) <= 3 * se)
    assert np.mean(inside) >= 0.95, np.mean(inside, axis=0)


def test_the_log_round_trips_through_its_csv(truth, tmp_path):
    _, log = truth
    path = tmp_path / "excitation.csv"
    path.write_text(log_text(log))
    lines = path.read_text().splitlines()
    assert lines[0] == LOG_SIGNATURE and lines[1] == UNITS_LINE and lines[2] == ",".join(COLUMNS)
    back = read_log(path)
    for name in ("t", "q", "qdot", "u"):
        np.testing.assert_array_equal(getattr(back, name), getattr(log, name))


def _write(tmp_path, rows, header=",".join(COLUMNS)):
    path = tmp_path / "log.csv"
    path.write_text("\n".join([header] + [",".join(map(str, r)) for r in rows]) + "\n")
    return path


def _rows(n=200):
    t = np.arange(n) * 0.01
    return np.column_stack([t, np.sin(t), np.cos(t), np.sin(2 * t), np.cos(t), -np.sin(t), 2 * np.cos(2 * t),
                            np.ones(n), np.ones(n), np.ones(n)]).tolist()


@pytest.mark.parametrize("mutate, message", [
    (lambda rows: (rows, "t,q1,q2,q3,qd1,qd2,qd3,u1,u2,u3"), r"has the columns t, q1, q2, q3, qd1.*; expected t, q1"),
    (lambda rows: (rows[:50], None), r"has 50 rows; expected at least 100"),
    (lambda rows: ([r[:1] + [0.3] + r[2:] for r in rows], None), r"joint 1 does not move"),
    (lambda rows: (rows[:10] + [rows[10][:3] + ["nan"] + rows[10][4:]] + rows[11:], None),
     r"row 12: expected finite numbers"),
    (lambda rows: (rows[:20] + [[rows[10][0]] + rows[20][1:]] + rows[21:], None),
     r"row 22: time 0\.1 s after 0\.19 s; expected time increasing"),
    (lambda rows: (rows[:30] + [[rows[30][0] + 0.005] + rows[30][1:]] + rows[31:], None),
     r"expected evenly sampled time"),
    (lambda rows: (rows[:5] + [rows[5][:4]] + rows[6:], None), r"row 7: expected 10 numbers, got 4"),
])
def test_a_bad_log_is_one_line_naming_what_is_wrong(tmp_path, mutate, message):
    rows, header = mutate(_rows())
    path = _write(tmp_path, rows, header or ",".join(COLUMNS))
    with pytest.raises(ad.ConfigError, match=r"^--data: .*" + message):
        read_log(path)


def test_a_log_larger_than_the_bound_is_refused_before_it_is_read(tmp_path, monkeypatch):
    import arm_drake.experiments.identification as ident

    path = _write(tmp_path, _rows())
    monkeypatch.setattr(ident, "MAX_LOG_BYTES", 100)
    with pytest.raises(ad.ConfigError, match=r"^--data: .* is larger than 100 bytes; expected a CSV log"):
        read_log(path)


@pytest.mark.slow  # about 10 s: the commands end to end
def test_the_commands_write_the_log_and_fit_it_and_refuse_bad_input(tmp_path):
    cfg = tmp_path / "s.yaml"
    cfg.write_text(f"arm: {{{FRICTION}}}\nidentification: {{duration_s: 6.0}}\n")
    run = lambda *a: subprocess.run([sys.executable, "-m", "arm_drake.cli", *a], capture_output=True,  # noqa: E731
                                    text=True, timeout=600)
    done = run("excite", "--config", str(cfg), "--out", str(tmp_path))
    assert done.returncode == 0, done.stderr
    assert "regressor condition number" in done.stdout
    import json

    fit = run("identify", "--config", str(cfg), "--data", str(tmp_path / "excitation.csv"), "--json")
    assert fit.returncode == 0, fit.stderr
    res = json.loads(fit.stdout)
    assert {"base_parameters", "friction", "mass_matrix_at_q0", "gravity_at_q0_Nm", "validation"} <= set(res)
    assert len(res["friction"]) == 3 and np.shape(res["mass_matrix_at_q0"]) == (3, 3)
    bad = run("identify", "--data", str(tmp_path / "missing.csv"))
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "--data: cannot read" in bad.stderr
    elastic = run("excite", "--out", str(tmp_path), "--set", "arm: {drivetrain: {joint_stiffness_Nm_per_rad: [1e4, 1e4, 1e4]}}")
    assert elastic.returncode == 2 and "arm.drivetrain: identify fits the rigid arm" in elastic.stderr


HEAVY = ("arm: {link_masses: [0.9, 0.8, 0.7], motor_masses: [0.5, 0.9, 0.8], rotor_inertias: [2.0e-4, 1.5e-4, 1.0e-4], "
         "drivetrain: {viscous_friction_Nm_s_per_rad: [0.5, 0.4, 0.3]}}")


@pytest.mark.slow
def test_a_design_on_the_identified_arm_meets_the_spec_where_the_nominal_design_does_not(tmp_path):
    """The true arm is heavier than the nominal one (masses up to 1.8x, rotors up to 4x) with viscous
    friction. The report's design made on the nominal arm misses the spec on it; the same design made on the
    arm identified from a noisy log of it, written by --write-scenario and read back, meets it on all 9 pairs."""
    import dataclasses
    import json

    from arm_drake.experiments.metrics import count_meeting_spec

    true = ad.load_scenario(text=HEAVY + "\nidentification: {duration_s: 12.0}")
    log = tmp_path / "excitation.csv"
    log.write_text(log_text(run_excitation(true)))
    written = tmp_path / "identified.yaml"
    done = subprocess.run([sys.executable, "-m", "arm_drake.cli", "identify", "--data", str(log), "--json",
                           "--write-scenario", str(written)], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    res = json.loads(done.stdout)
    identified = ad.load_scenario(str(written))
    # the written arm has the estimate's base parameters (the (m * cy) ones: 0 on the link axes)
    est = np.array([b["estimate"] for b in res["base_parameters"]])
    se = np.array([b["std_error"] for b in res["base_parameters"]])
    assert np.all(np.abs(true_base_parameters(identified.arm) - est) <= 3 * se)
    assert all(m > 0 for m in identified.arm.link_masses)

    def meets_on_true_arm(design_arm):
        s = dataclasses.replace(ad.default_scenario(), arm=design_arm)
        model = ad.linear_model(s, "drake", "equilibrium")
        cd = ad.MakeClosedLoopDiagram(model, ad.design_controller(model, s.design).sf, plant="nonlinear",
                                      arm=true.arm)
        return count_meeting_spec(ad.simulate_steps(cd, true).payload()["pairs"], true.search)

    assert meets_on_true_arm(ad.default_scenario().arm) < 9
    assert meets_on_true_arm(identified.arm) == 9


@pytest.mark.slow
def test_the_written_arm_has_the_estimate_and_loads_back(tmp_path):
    """An estimate that is an arm's own base parameters comes back as an arm with them; a Coulomb estimate
    below 0 (noise about 0) is written as 0 with the default width, so the file loads."""
    from arm_drake.experiments.identification import arm_yaml, identified_arm

    s = ad.load_scenario(text="arm: {link_masses: [0.7, 0.6, 0.4], drivetrain: {coulomb_friction_Nm: [0.5, 0.5, 0.5], "
                              "stiction_velocity_rad_per_s: [0.002, 0.002, 0.002]}}")
    beta = true_base_parameters(s.arm)
    res = {"base_parameters": [{"name": f"b{i}", "estimate": float(b), "std_error": 1e-3} for i, b in enumerate(beta)],
           "friction": [{"viscous_Nm_s_per_rad": 0.1, "coulomb_Nm": c} for c in (0.5, -0.01, 0.3)]}
    arm, residual = identified_arm(res, ad.load_scenario(text="arm: {drivetrain: {stiction_velocity_rad_per_s: "
                                                               "[0.002, 0.002, 0.002], coulomb_friction_Nm: [1, 1, 1]}}"))
    assert np.max(np.abs(residual)) < 1e-8
    assert arm.drivetrain.coulomb_friction_Nm == [0.5, 0.0, 0.3]
    path = tmp_path / "arm.yaml"
    path.write_text(arm_yaml(arm))
    back = ad.load_scenario(str(path)).arm
    assert back.drivetrain.stiction_velocity_rad_per_s == [0.002, 0.001, 0.002]
    np.testing.assert_allclose(true_base_parameters(back), beta, atol=1e-8)

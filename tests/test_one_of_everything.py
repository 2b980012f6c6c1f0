"""The OneOfEverything scenario (every section and option set, as Drake's hardware_sim has one): every
command applies what it honours and refuses the rest in one line naming the section."""

import json

import pytest

import arm_drake as ad
from arm_drake.cli import main

SCENARIO = ["--scenario", "OneOfEverything"]
CONTINUOUS = ["--set", "implementation: {sample_period_s: null, delay_samples: 0, encoder_counts_per_rev: null, "
                          "velocity_source: ideal, velocity_filter_hz: null}"]


def _one_line_error(capsys, section):
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"arm-drake: error: {section}"), err
    return err


def test_it_sets_every_section_away_from_its_default():
    s, d = ad.load_scenario(scenario_name="OneOfEverything"), ad.default_scenario()
    import dataclasses

    differs = {f.name for f in dataclasses.fields(s) if getattr(s, f.name) != getattr(d, f.name)}
    every = {f.name for f in dataclasses.fields(s)}
    assert every - differs == set(), every - differs


def test_simulate_runs_the_sampled_model_based_law_with_limits(capsys):
    assert main(["simulate", "--plant", "nonlinear", "--json", *SCENARIO]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["diagram"] == "sampled_gravity_compensated_nonlinear"
    assert out["step_rad"] == 0.05 and out["limits"]["effort_Nm"] == [40.0, 20.0, 5.0]
    assert len(out["pairs"]) == 9
    # the observer form cannot take the sampled controller: one line naming the section
    assert main(["simulate", "--plant", "nonlinear", "--diagram", "obc", *SCENARIO]) == 2
    _one_line_error(capsys, "implementation: a sampled controller")


@pytest.mark.parametrize("command", [["compare"], ["robustness"], ["experiment", "disturbance"],
                                     ["experiment", "margins"], ["experiment", "digital"],
                                     ["experiment", "tracking"], ["experiment", "workspace"],
                                     ["experiment", "drivetrain"], ["excite"]])
def test_the_commands_that_run_continuous_loops_refuse_the_sampled_section(capsys, tmp_path, command):
    extra = ["--out", str(tmp_path / "sweep")] if command in (["robustness"], ["excite"]) else []
    assert main([*command, *SCENARIO, *extra]) == 2
    _one_line_error(capsys, "implementation: ")


def test_reproduce_refuses_it_too(capsys, tmp_path):
    assert main(["reproduce", *SCENARIO, "--out", str(tmp_path / "rep"), "--quiet"]) == 2
    _one_line_error(capsys, "implementation: reproduce")
    assert not (tmp_path / "rep").exists()


#: The experiments that run their loops without torque limits refuse arm.effort_limits: (experiment, why).
UNLIMITED = {"digital": "sweeps the sampled loops without torque limits",
             "margins": "takes the margins of the linear loop, which has no torque limits",
             "lqr": "runs the steps without torque limits"}


@pytest.mark.parametrize("name", sorted(UNLIMITED))
def test_the_experiments_without_limits_refuse_them_in_one_line(capsys, name):
    assert main(["experiment", name, *SCENARIO, *CONTINUOUS]) == 2
    err = _one_line_error(capsys, "arm.effort_limits: ")
    assert f"experiment {name} {UNLIMITED[name]}" in err


def test_the_sweep_refuses_the_limits_in_one_line(capsys, tmp_path):
    assert main(["robustness", "--out", str(tmp_path / "sweep"), *SCENARIO, *CONTINUOUS]) == 2
    assert "robustness sweeps the loop without torque limits" in _one_line_error(capsys, "arm.effort_limits: ")
    assert not (tmp_path / "sweep").exists()


@pytest.mark.slow
@pytest.mark.parametrize("name", ["disturbance", "kalman", "digital", "tracking", "workspace", "drivetrain"])
def test_without_sampling_the_experiments_run_on_every_other_section(capsys, name):
    # digital sweeps its loops without torque limits (refused above): without them it runs on the rest
    unlimited = ["--set", "arm: {effort_limits: null}"] if name in UNLIMITED else []
    assert main(["experiment", name, "--json", *SCENARIO, *CONTINUOUS, *unlimited]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["experiment"] == name and out["parts"]
    if name == "disturbance":
        assert all(d["disturbance"]["shape"] == "pulse" and d["disturbance"]["joint"] == 2 for d in out["designs"])
    if name == "digital":
        assert sorted({r["sample_rate_hz"] for r in out["runs"] if r["delay_samples"] == 0}) == [50.0, 200.0]
    if name == "tracking":
        assert [d["name"] for d in out["designs"]] == ["pole_placement", "gravity_compensated"]
    if name == "workspace":
        assert len(out["cells"]) == 4
    if name == "drivetrain":
        assert [c["name"] for c in out["cases"]] == ["ideal", "friction", "backlash", "elasticity", "motor_limits",
                                                      "all"]
        assert out["sweeps"]["friction"]["values"] == [0.1] and out["t_final_s"] == 2.0


@pytest.mark.slow
def test_without_sampling_excite_and_identify_run_on_it(capsys, tmp_path):
    assert main(["excite", "--out", str(tmp_path), *SCENARIO, *CONTINUOUS]) == 0
    assert "condition number" in capsys.readouterr().out
    assert main(["identify", "--data", str(tmp_path / "excitation.csv"), "--json", *SCENARIO, *CONTINUOUS]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["q0_rad"] == [-1.5, 1.5, 0.1]  # its operating point

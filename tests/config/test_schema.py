import pytest

from arm_drake.config import ArmParameters
from arm_drake.config import default_scenario as default_config
from arm_drake.config import load_scenario as load_config
from arm_drake.config import scenario_from_mapping as config_from_mapping
from arm_drake.errors import ConfigError


def test_default_is_eq14(cfg):
    arm = cfg.arm
    assert arm.link_lengths == [0.5, 0.5, 0.5]
    assert arm.com_distances == [a / 2 for a in arm.link_lengths]
    assert arm.link_inertias == pytest.approx([0.5 * 0.5**2 / 12] * 3, rel=1e-15)
    assert arm.rotor_inertias == pytest.approx([0.5 * 0.01**2] * 3, rel=1e-15)
    assert arm.gear_ratios == [100.0, 100.0, 100.0]
    assert arm.rotor_model == "full"
    assert cfg.operating_point.q == pytest.approx([-1.5707963267948966, 1.5707963267948966, 0.0], abs=0)


def test_default_yaml_spells_out_the_schema_defaults():
    # the packaged default.yaml documents every field; it must equal the schema's defaults
    from importlib import resources

    from pydrake.common.yaml import yaml_dump_typed

    path = resources.files("arm_drake.config").joinpath("data/default.yaml")
    written = load_config(str(path))
    written.name = "default"
    assert yaml_dump_typed(written) == yaml_dump_typed(default_config())
    # and every section is in it (equal defaults alone would pass with a section left out)
    import dataclasses
    import re

    from arm_drake.config import Scenario

    sections = set(re.findall(r"^(\w+):", path.read_text(encoding="utf-8"), re.M))
    assert sections == {f.name for f in dataclasses.fields(Scenario)} - {"name"}


def test_yaml_12_floats_and_override():
    s = load_config(text="arm: {rotor_inertias: [5e-5, 5e-5, 1e-6]}\nsearch: {max_settling_time_s: 1e0}")
    assert s.arm.rotor_inertias == [5e-5, 5e-5, 1e-6]
    assert s.search.max_settling_time_s == 1.0
    assert load_config(text="arm: {gravity: 1.62}").arm.gravity == 1.62


def test_named_scenarios_and_tagged_union(tmp_path):
    from arm_drake.config import Lqr, PolePlacement, scenario_names

    assert {"Default", "Moon", "Lqr"} <= set(scenario_names())
    assert load_config(scenario_name="Moon").arm.gravity == 1.62
    lqr = load_config(scenario_name="Lqr").design.controller
    assert isinstance(lqr, Lqr) and lqr.R == [0.1, 0.1, 0.1]
    f = tmp_path / "mine.yaml"
    f.write_text("Slow:\n  design: {controller: !PolePlacement {alpha: [1, 2, 3]}}\n")
    s = load_config(f, "Slow", "design: {observer: {factor: 3}}")
    assert isinstance(s.design.controller, PolePlacement) and s.design.controller.alpha == [1, 2, 3]
    assert s.design.observer.factor == 3.0 and s.name == f"{f}:Slow + --set"
    with pytest.raises(ConfigError, match=r"scenario: no scenario 'Fast' in .*mine\.yaml; expected one of Slow"):
        load_config(f, "Fast")


def test_legacy_flat_keys_fold_into_the_union():
    s = config_from_mapping({"design": {"alpha": [4, 7, 7], "observer_factor": 3, "allow_unstable": True},
                             "simulation": {"accuracy": 1e-8}})
    assert s.design.controller.alpha == [4.0, 7.0, 7.0] and s.design.controller.allow_unstable
    assert s.design.observer.factor == 3.0 and s.design.alpha is None
    assert s.simulation.simulator.accuracy == 1e-8


@pytest.mark.parametrize(
    "text, match",
    [
        ("simulation: {simulator: {integration_scheme: rk45}}", r"simulation\.simulator\.integration_scheme: expected one of"),
        ("simulation: {simulator: {accuracy: fine}}", r"simulation\.simulator\.accuracy: expected a number, got str"),
        ("simulation: {simulator: {acuracy: 1}}", r"simulation\.simulator\.acuracy: unknown key"),
        ("simulation: {log_period: 10}", r"simulation\.log_period: expected a period <= simulation\.t_final"),
        ("design: {controller: !Lqr {R: [0.1, 0, 0.1]}}", r"design\.controller\.R\[1\]: expected a weight > 0"),
        ("design: {controller: !Lqr {Q: [1, 1, 1, -1, 1, 1]}}", r"design\.controller\.Q\[3\]: expected a weight >= 0"),
        ("design: {controller: !Lqr {Q: [1, 1]}}", r"design\.controller\.Q: expected a list of 6 numbers"),
        ("design: {controller: {Q: [1]}}", r"design\.controller\.Q: unknown key; expected one of alpha, allow_unstable"),
        ("arm: {gear_ratios: [100, 0.5, 100]}", r"arm\.gear_ratios\[1\]: rotor_model full .* needs k >= 1"),
        ("name: x", r"^name: unknown key"),
        ("arm: [unclosed", r"--set: not valid YAML"),
    ],
)
def test_schema_rejections(text, match):
    with pytest.raises(ConfigError, match=match):
        load_config(text=text)


def test_not_utf8(tmp_path):
    f = tmp_path / "latin1.yaml"
    f.write_bytes("arm: {gravity: 9.81}  # \xe9\n".encode("latin-1"))
    with pytest.raises(ConfigError, match=r"latin1\.yaml: not a UTF-8 text file"):
        load_config(f)


def test_user_file_merges_over_default(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text("arm:\n  link_masses: [1, 2, 3]\noperating_point:\n  q: [0, 0, 0]\n")
    c = load_config(f)
    assert c.arm.link_masses == [1.0, 2.0, 3.0]
    assert c.arm.link_lengths == [0.5, 0.5, 0.5]
    assert c.operating_point.q == [0.0, 0.0, 0.0]
    assert c.name == str(f)


@pytest.mark.parametrize(
    "section, values, match",
    [
        ("arm", {"link_masses": [0.5, 0.0, 0.5]}, r"arm\.link_masses\[1\]: expected a mass > 0 kg"),
        ("arm", {"link_masses": [0.5, -1, 0.5]}, r"arm\.link_masses\[1\]: expected a mass > 0 kg"),
        ("arm", {"motor_masses": [0.5, 0.5, -0.1]}, r"arm\.motor_masses\[2\]: expected a mass > 0 kg"),
        ("arm", {"link_lengths": [0.0, 0.5, 0.5]}, r"arm\.link_lengths\[0\]: expected a length > 0 m"),
        ("arm", {"com_distances": [0.6, 0.25, 0.25]}, r"arm\.com_distances\[0\]: centre of mass outside its link"),
        ("arm", {"com_distances": [-0.1, 0.25, 0.25]}, r"arm\.com_distances\[0\]: centre of mass outside"),
        ("arm", {"gear_ratios": [100, 0, 100]}, r"arm\.gear_ratios\[1\]: expected a gear ratio > 0"),
        ("arm", {"link_inertias": [-1e-3, 0.01, 0.01]}, r"arm\.link_inertias\[0\]: non-physical inertia"),
        ("arm", {"rotor_inertias": [5e-5, -5e-5, 5e-5]}, r"arm\.rotor_inertias\[1\]: non-physical inertia"),
        # full rotor model moves (1 - k) I_m onto link 1: too large a rotor makes it negative
        ("arm", {"rotor_inertias": [5e-5, 1e-3, 5e-5]}, r"arm\.link_inertias\[0\]: with rotor_model full.*non-physical"),
        ("arm", {"gravity": -9.81}, r"arm\.gravity: expected a magnitude >= 0"),
        ("arm", {"gravity": "9.81"}, r"arm\.gravity: expected a number, got str"),
        ("arm", {"gravity": True}, r"arm\.gravity: expected a number, got bool"),
        ("arm", {"gravity": float("nan")}, r"arm\.gravity: expected a finite number"),
        ("arm", {"rotor_model": "ideal"}, r"arm\.rotor_model: expected one of full, reflected"),
        ("arm", {"link_masses": [0.5, 0.5]}, r"arm\.link_masses: expected a list of 3 numbers \(one per joint\), got 2"),
        ("arm", {"link_masses": 0.5}, r"arm\.link_masses: expected a list of numbers, got float"),
        ("arm", {"link_masses": [0.5, "x", 0.5]}, r"arm\.link_masses\[1\]: expected a number, got str"),
        ("arm", {"link_mass": [0.5, 0.5, 0.5]}, r"arm\.link_mass: unknown key; expected one of"),
        ("operating_point", {"q": [0, 0]}, r"operating_point\.q: expected a list of 3 numbers \(one per joint\), got 2"),
        ("operating_point", {"q": [0, 0, 0, 0]}, r"operating_point\.q: expected a list of 3 numbers \(one per joint\), got 4"),
        ("operating_point", {"tau": [0, 0]}, r"operating_point\.tau: expected a list of 3"),
        ("operating_point", {"qdot": [0, 0, 0]}, r"operating_point\.qdot: unknown key"),
        ("arm", [1, 2], r"arm: expected a mapping, got list"),
    ],
)
def test_rejections(section, values, match):
    with pytest.raises(ConfigError, match=match):
        config_from_mapping({section: values})


def test_unknown_section():
    with pytest.raises(ConfigError, match=r"^armm: unknown key; expected one of arm, operating_point"):
        config_from_mapping({"armm": {}})


def test_bad_yaml(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text("arm: [unclosed\n")
    with pytest.raises(ConfigError, match=r"bad\.yaml: not valid YAML"):
        load_config(f)


def test_top_level_not_mapping(tmp_path):
    f = tmp_path / "list.yaml"
    f.write_text("- 1\n- 2\n")
    with pytest.raises(ConfigError, match=r"expected a mapping at the top level, got list"):
        load_config(f)


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match=r"cannot read \(No such file"):
        load_config(tmp_path / "nope.yaml")


def test_config_error_is_value_error():
    from arm_drake.config import validate_arm
    from arm_drake.errors import ArmDrakeError

    with pytest.raises(ValueError):
        validate_arm(ArmParameters(com_distances=[2, 0.5, 0.5]))
    assert issubclass(ConfigError, ArmDrakeError)


def test_link_izz_full_derivation(cfg):
    # E5: link i carries +k_i I_m,i of its own rotor and (1 - k_{i+1}) I_m,{i+1} of the next.
    arm = cfg.arm
    im, k = arm.rotor_inertias[0], arm.gear_ratios[0]
    il = arm.link_inertias[0]
    assert arm.link_izz_full() == pytest.approx([il + k * im + (1 - k) * im, il + k * im + (1 - k) * im, il + k * im])


def test_later_sections_validated_at_load(tmp_path):
    with pytest.raises(ConfigError, match=r"design\.observer_factor: expected a factor > 0"):
        config_from_mapping({"design": {"observer_factor": 0}})
    with pytest.raises(ConfigError, match=r"simulation\.t_final: expected a value > 0"):
        config_from_mapping({"simulation": {"t_final": -1}})
    with pytest.raises(ValueError, match=r"search\.alpha1: empty search range"):
        config_from_mapping({"search": {"alpha1": [5, 3, 0.1]}})


@pytest.mark.parametrize(
    "text, match",
    [
        ("design: {controller: {alpha: [0, 7.5, 7.3]}}", r"design\.controller\.alpha\[0\]: expected alpha > 0"),
        ("search: {alpha2: [-1, 8, 0.1]}", r"search\.alpha2: expected a range of alphas > 0"),
        ("simulation: {divergence_bound: 0}", r"simulation\.divergence_bound: expected a value > 0"),
    ],
)
def test_poles_on_or_right_of_the_axis_rejected(text, match):
    with pytest.raises(ConfigError, match=match):
        load_config(text=text)
    # allow_unstable accepts the controller's (not the search's)
    assert load_config(text="design: {controller: {alpha: [0, 7.5, 7.3], allow_unstable: true}}")


def test_duplicate_keys_rejected(tmp_path):
    f = tmp_path / "dup.yaml"
    f.write_text("arm:\n  gravity: 9.81\n  link_masses: [1, 1, 1]\n  gravity: 1.62\n")
    with pytest.raises(ConfigError, match=r"dup\.yaml: line 4: duplicate key 'gravity'; expected each key once"):
        load_config(f)
    with pytest.raises(ConfigError, match=r"--set: line 1: duplicate key 'arm'"):
        load_config(text="{arm: {gravity: 1}, arm: {gravity: 2}}")


def test_repeated_set_overrides_apply_in_turn():
    s = load_config(text=["arm: {gravity: 1.62}", "arm: {link_masses: [1, 1, 1]}", "arm: {gravity: 3.7}"])
    assert s.arm.gravity == 3.7 and s.arm.link_masses == [1.0, 1.0, 1.0]


def test_effort_limits_validated():
    assert load_config(text="arm: {effort_limits: [30, 20, 10]}").arm.effort_limits == [30.0, 20.0, 10.0]
    with pytest.raises(ConfigError, match=r"arm\.effort_limits\[1\]: expected a torque limit > 0 N m, got 0"):
        load_config(text="arm: {effort_limits: [30, 0, 10]}")
    with pytest.raises(ConfigError, match=r"arm\.effort_limits: expected a list of 3 numbers"):
        load_config(text="arm: {effort_limits: [30, 10]}")


@pytest.mark.parametrize("text, match", [
    ("arm: {gravity: 0100}", r"--set: line 1: '0100' is a YAML 1\.1 octal or sexagesimal number; expected a plain "
                             r"decimal number"),
    ("simulation: {t_final: 1:30}", r"'1:30' is a YAML 1\.1 octal or sexagesimal number"),
    ("design: {controller: !Lqr 7}", r"design\.controller: !Lqr takes a mapping of its fields \(e\.g\. !Lqr \{\}\), "
                                     r"got a scalar '7'"),
    ("design: {controller: !Integral [1, 2]}", r"design\.controller: !Integral takes a mapping of its fields .*got a list"),
    ("design: {alpha: [5, 7, 7], controller: {alpha: [5, 7, 7]}}",
     r"design\.alpha: an earlier name of design\.controller\.alpha; expected one of them, got both"),
    ("design: {observer_factor: 4, observer: !Kalman {}}",
     r"design\.observer_factor: sets the Luenberger observer's factor; the scenario's observer is !Kalman"),
    ("simulation: {accuracy: 1e-6, simulator: {accuracy: 1e-7}}",
     r"simulation\.accuracy: an earlier name of simulation\.simulator\.accuracy"),
    ("{1: 2}", r"the top level: keys are field names; expected a string, got int 1"),
    ("arm: {1: 2}", r"arm: keys are field names; expected a string, got int 1"),
    ("simulation: {simulator: {integration_scheme: convex}}",
     r"simulation\.simulator\.integration_scheme: expected one of bogacki_shampine3, "),
    ("a: &a [1,1,1,1,1,1,1,1,1,1]\nb: &b [*a,*a,*a,*a,*a,*a,*a,*a,*a,*a]\nc: &c [*b,*b,*b,*b,*b,*b,*b,*b,*b,*b]\n"
     "d: &d [*c,*c,*c,*c,*c,*c,*c,*c,*c,*c]\ne: &e [*d,*d,*d,*d,*d,*d,*d,*d,*d,*d]\nf: [*e,*e,*e,*e,*e,*e,*e,*e,*e,*e]",
     r"--set: holds \(or its aliases expand to\) more than 100000 values"),
    ("x: " + "[" * 40 + "]" * 40, r"--set: nested more than 32 levels deep"),
    ("x: " + "[" * 100000 + "]" * 100000, r"--set: nested too deeply to read"),
])
def test_yaml_that_would_mislead_hang_or_exhaust_is_one_line(text, match):
    with pytest.raises(ConfigError, match=match):
        load_config(text=text)


def test_a_configuration_file_is_read_bounded(tmp_path):
    import os

    big = tmp_path / "big.yaml"
    big.write_text("# " + "x" * (1 << 20) + "\n")
    with pytest.raises(ConfigError, match=r"big\.yaml: larger than 1048576 bytes; expected a YAML configuration"):
        load_config(big)
    if os.path.exists("/dev/zero"):
        with pytest.raises(ConfigError, match=r"/dev/zero: not a regular file \(a device, a pipe or a socket\)"):
            load_config("/dev/zero")
    # legacy keys alone still load, into their new places
    assert load_config(text="design: {alpha: [5, 7.5, 7.3]}").design.controller.alpha == [5, 7.5, 7.3]


def test_every_listed_integration_scheme_is_one_drake_runs():
    from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
    from pydrake.systems.primitives import ConstantVectorSource, Integrator
    from pydrake.systems.framework import DiagramBuilder

    from arm_drake.config.schema import INTEGRATION_SCHEMES

    for scheme in INTEGRATION_SCHEMES:
        builder = DiagramBuilder()
        source = builder.AddSystem(ConstantVectorSource([1.0]))
        integrator = builder.AddSystem(Integrator(1))
        builder.Connect(source.get_output_port(), integrator.get_input_port())
        simulator = Simulator(builder.Build())
        ApplySimulatorConfig(SimulatorConfig(integration_scheme=scheme, max_step_size=0.01), simulator)
        simulator.AdvanceTo(0.1)
        assert simulator.get_context().get_time() == pytest.approx(0.1), scheme


def test_a_tiny_search_step_costs_nothing_to_validate_and_is_refused_by_size_before_any_work():
    from arm_drake.search import check_size

    # 2e9 values: validated by counting them (building the grid would take 15 GiB and minutes)
    s = load_config(text="search: {alpha1: [3, 5, 1e-9]}")
    assert s.search.grid_sizes()[0] == 2_000_000_001
    with pytest.raises(ConfigError, match=r"search: 882000000441 combinations .* expected coarser search steps"):
        check_size(s.search)


@pytest.mark.parametrize("text, match", [
    ("simulation: {log_period: 1e-8}", r"simulation\.log_period: gives 6e\+08 recorded samples per run; expected at "
                                       r"most 1000000"),
    ("simulation: {t_final: 1e7}", r"simulation\.log_period: gives 1e\+10 recorded samples per run"),
    ("simulation: {simulator: {max_step_size: 1e-12}}", r"simulation\.simulator\.max_step_size: gives 6e\+12 "
                                                        r"integrator steps at least per run"),
    ("simulation: {simulator: {target_realtime_rate: 1e-6}}",
     r"simulation\.simulator\.target_realtime_rate: expected 0 \(as fast as it can\) or a rate >= 0\.01"),
    ("disturbance: {shape: sine, frequency_hz: 1e9}", r"disturbance\.frequency_hz: gives 3\.84e\+11 source samples"),
    ("robustness: {samples: 1000000000}", r"robustness\.samples: expected at most 100000 samples"),
    ("robustness: {simulation: {log_period: 1e-9}}", r"robustness\.simulation\.log_period: gives 4e\+09"),
])
def test_work_and_memory_are_bounded_before_the_work(text, match):
    with pytest.raises(ConfigError, match=match):
        load_config(text=text)


@pytest.mark.parametrize(("text", "message"), [
    ('implementation: {sample_period_s: "0x10"}', r"^implementation\.sample_period_s: expected a number, got str '0x10'"),
    ('implementation: {sample_period_s: "  1_0 "}', r"^implementation\.sample_period_s: expected a number, got str"),
    ("implementation: {sample_period_s: 0.01, encoder_counts_per_rev: true}",
     r"^implementation\.encoder_counts_per_rev: expected a whole number, got bool True"),
    ('implementation: {sample_period_s: 0.01, velocity_source: difference, velocity_filter_hz: "20"}',
     r"^implementation\.velocity_filter_hz: expected a number, got str '20'"),
    ('trajectory: {end_effector_targets_m: [["0.5", 0.5, 0.0], [0.8, 0.3, 0.0]]}',
     r"^trajectory\.end_effector_targets_m\[0\]\[0\]: expected a number, got str '0.5'"),
])
def test_an_optional_number_is_a_number_too(text, message):
    """``float | None`` fields were not checked by the schema walk: a quoted "  1_0 " reached Drake's loader,
    which read it as 10, and "0x10" or a bool came back in Drake's own words."""
    with pytest.raises(ConfigError, match=message):
        load_config(text=text)


def test_waypoints_and_tool_targets_together_are_refused():
    """The targets replaced the waypoints without a word."""
    with pytest.raises(ConfigError, match=r"^trajectory\.end_effector_targets_m: given beside trajectory\."
                                          r"waypoints_rad; expected one of them"):
        load_config(text="trajectory: {waypoints_rad: [[0, 0, 0], [0.1, 0.1, 0.1]], "
                         "end_effector_targets_m: [[0.5, 0.5, 0.0], [0.8, 0.3, 0.0]]}")
    # either alone loads
    assert load_config(text="trajectory: {end_effector_targets_m: [[0.5, 0.5, 0.0], [0.8, 0.3, 0.0]]}")
    assert load_config(text="trajectory: {waypoints_rad: [[0, 0, 0], [0.1, 0.1, 0.1]]}")


@pytest.mark.parametrize(("text", "message"), [
    ("workspace: {q1_offsets_rad: [-1e300, 1e300]}", r"^workspace\.q1_offsets_rad: expected offsets within one turn"),
    ("workspace: {q2_offsets_rad: [-7.0, 1.0]}", r"^workspace\.q2_offsets_rad: expected offsets within one turn"),
])
def test_work_is_bounded_before_work_under_its_own_field(text, message):
    """An offset of 1e300 rad was a target; a digital rate slower than the run was refused after the sweep's
    42 s, naming an observer's pole (now before any work of the experiment, under its own field)."""
    with pytest.raises(ConfigError, match=message):
        load_config(text=text)
    import arm_drake as ad

    with pytest.raises(ConfigError, match=r"^digital\.sample_rates_hz\[0\]: a sample every 10 s is not inside the run "
                                          r"\(simulation\.t_final = 6 s\); expected a rate above"):
        ad.run_experiment("digital", load_config(text="digital: {sample_rates_hz: [0.1, 50]}"))


def test_a_section_is_checked_against_the_horizon_only_where_it_is_used():
    """A short simulate was refused by the disturbance's start and the noise's period, which it does not use;
    the commands that use them still refuse them before any work, naming the field."""
    import arm_drake as ad
    from arm_drake.cli import main

    short = "simulation: {t_final: 0.0008, log_period: 0.0004}"
    s = load_config(text=short)  # the disturbance starts at 0.5 s, the noise holds 1 ms: not this command's
    assert s.simulation.t_final == 0.0008
    assert main(["simulate", "--set", short, "--json"]) == 0
    with pytest.raises(ConfigError, match=r"^disturbance\.start_s: expected a start before simulation\.t_final"):
        ad.run_experiment("disturbance", s, only=["pole_placement"])
    with pytest.raises(ConfigError, match=r"^noise\.sample_period_s: expected a period <= simulation\.t_final"):
        ad.run_experiment("kalman", s)
    with pytest.raises(ConfigError, match=r"^digital\.sample_rates_hz\[0\]: a sample every 0\.2 s is not inside"):
        ad.run_experiment("digital", s)
    with pytest.raises(ConfigError, match=r"^noise\.sample_period_s: gives 6e\+07 held noise samples per run"):
        ad.run_experiment("kalman", load_config(text="noise: {sample_period_s: 1e-7}"))

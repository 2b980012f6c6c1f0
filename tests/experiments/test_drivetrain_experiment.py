"""The drivetrain experiment: its limit-cycle test against synthetic signals, its cases against the physics
(backlash's static offset, the motor's current limit), its sweeps, executors, and the sweep's drivetrain."""

import dataclasses
import json

import numpy as np
import pytest

import arm_drake as ad
from arm_drake.experiments.drivetrain import (
    CASES,
    case_drivetrain,
    evaluate_unit,
    limit_cycle,
    make_drivetrain_job,
    run_drivetrain,
)
from arm_drake.model.symbolic import derive, param_vector

T = np.linspace(0.0, 8.0, 8001)


def test_a_persisting_oscillation_is_a_limit_cycle_with_its_amplitude_and_period():
    y = np.array([1e-3 * np.sin(2 * np.pi * T / 0.4) + 0.05, 3e-3 * np.sin(2 * np.pi * T / 0.25)])
    out = limit_cycle(T, y, threshold=1e-4)
    assert out["limit_cycle"] and out["channel"] == 1
    assert out["amplitude_rad"] == pytest.approx(3e-3, rel=1e-3)
    assert out["period_s"] == pytest.approx(0.25, rel=1e-3)
    assert out["growth"] == pytest.approx(1.0, abs=0.01)


def test_a_decaying_or_small_or_slow_signal_is_no_limit_cycle():
    decaying = 0.01 * np.exp(-T) * np.sin(2 * np.pi * T)  # a transient that dies out
    small = 1e-5 * np.sin(2 * np.pi * T / 0.2)  # below the threshold
    creep = 1e-3 * T  # a drift crosses its mean once
    assert not limit_cycle(T, np.array([decaying, small, creep]), threshold=1e-4)["limit_cycle"]


def test_a_growing_oscillation_is_flagged_by_its_growth():
    y = 1e-3 * np.exp(0.6 * T) * np.sin(2 * np.pi * T / 0.1)
    out = limit_cycle(T, y[None], threshold=1e-4)
    assert out["limit_cycle"] and out["growth"] > 1.5


def test_each_case_sets_its_effect_alone_and_all_sets_every_one():
    e = ad.default_scenario().drivetrain_experiment
    cases = {c: case_drivetrain(e, c) for c in CASES}
    assert not cases["ideal"].active()
    assert cases["friction"].coulomb_friction_Nm == [e.coulomb_friction_Nm] * 3 and not cases["friction"].elastic()
    assert cases["backlash"].backlash_rad == [e.backlash_rad] * 3
    assert cases["backlash"].joint_stiffness_Nm_per_rad == [e.mesh_stiffness_Nm_per_rad] * 3
    assert cases["elasticity"].joint_stiffness_Nm_per_rad == [e.joint_stiffness_Nm_per_rad] * 3
    assert not any(cases["elasticity"].backlash_rad) and cases["elasticity"].motor is None
    assert cases["motor_limits"].motor == e.motor and not cases["motor_limits"].elastic()
    a = cases["all"]
    assert a.elastic() and a.motor == e.motor and any(a.backlash_rad) and any(a.coulomb_friction_Nm)
    assert case_drivetrain(e, "motor_limits", 2.0).motor.current_limit_A == [2.0] * 3


@pytest.fixture(scope="module")
def short():
    """Pole placement, a 3 s horizon."""
    return ad.load_scenario(text="drivetrain_experiment: {designs: [pole_placement], sweep_designs: [pole_placement], "
                                 "remedies: [], simulation: {t_final: 3.0}}")


def _unit(job, case, value=None):
    return next(i for i, u in enumerate(job.units) if u[0] == case and u[1] == value)


def test_backlash_leaves_the_link_where_the_gear_holds_it_beyond_the_motor(short):
    """The encoder reads the motor: at rest the link hangs past it by half the play plus g(q)/k (g from the
    symbolic model), which no pair's final error can hide."""
    job = make_drivetrain_job(short)
    ideal, _ = evaluate_unit(job, _unit(job, "ideal"))
    entry, runs = evaluate_unit(job, _unit(job, "backlash"))
    e = short.drivetrain_experiment
    for run in runs:
        q_end, motor_end = run.x[:3, -1], run.x_sensed[:3, -1]
        g = derive("corrected", "full").g(q_end, param_vector(short.arm))
        expected = np.sign(g) * 0.5 * e.backlash_rad + g / e.mesh_stiffness_Nm_per_rad
        np.testing.assert_allclose(motor_end - q_end, expected, rtol=1e-4)
    # the play is 17 % of the 0.05 rad step: no pair ends within 2 % of its target
    assert entry["pairs_meeting_spec"] == 0 and ideal["pairs_meeting_spec"] == 9
    assert entry["max_final_error_rad"] == pytest.approx(
        max(abs(r.y[j, -1] - (r.amplitude if j == r.input - 1 else 0)) for r in runs for j in range(3)))


def test_the_motors_current_limit_caps_the_applied_torque_and_the_current(short):
    s = dataclasses.replace(short, drivetrain_experiment=dataclasses.replace(
        short.drivetrain_experiment, current_limit_sweep_A=[2.0]))
    job = make_drivetrain_job(s)
    entry, runs = evaluate_unit(job, _unit(job, "motor_limits", 2.0))
    m, k = s.drivetrain_experiment.motor, np.asarray(s.arm.gear_ratios)
    cap = k * np.asarray(m.torque_constant_Nm_per_A) * 2.0  # k_r Kt I_max [N m]
    for run in runs:
        assert np.all(np.abs(run.u_applied) <= cap[:, None] * (1 + 1e-9))
        np.testing.assert_allclose(run.motor_current, run.u_applied / cap[:, None] * 2.0, rtol=1e-9)
    assert max(entry["peak_current_A"]) == pytest.approx(2.0)  # the 7.4 N m hold needs more than 6 N m
    assert max(np.max(np.abs(run.u)) for run in runs) > cap[0]  # the command asks for more than it gets


@pytest.fixture(scope="module")
def small():
    return ad.load_scenario(text="""
drivetrain_experiment:
  designs: [pole_placement, lqr]
  sweep_designs: [pole_placement]
  remedies: []
  mesh_stiffness_Nm_per_rad: 5000.0  # soft springs: the fewest integrator steps
  joint_stiffness_Nm_per_rad: 2000.0
  coulomb_sweep_Nm: [0.05, 2.0]
  backlash_sweep_rad: [0.001]
  stiffness_sweep_Nm_per_rad: [1000.0]
  current_limit_sweep_A: [6.0, 1.0]
  simulation: {t_final: 2.0}
""")


@pytest.mark.slow
def test_the_sweeps_find_where_a_design_stops_meeting_the_spec_and_the_pool_changes_nothing(small):
    job = make_drivetrain_job(small)
    parts, runs = run_drivetrain(job)
    friction = parts["sweeps"]["friction"]
    assert friction["values"] == [0.05, 2.0]
    (pp,) = friction["designs"]
    counts = [p["pairs_meeting_spec"] for p in pp["points"]]
    assert counts[0] > counts[1]  # 2 N m of Coulomb friction stops joints short
    assert pp["fails_from"] == next(p["value"] for p in pp["points"] if p["pairs_meeting_spec"] < pp[
        "ideal_pairs_meeting_spec"])
    assert parts["sweeps"]["elasticity"]["values"] == [1000.0]
    assert parts["sweeps"]["motor_limits"]["values"] == [6.0, 1.0]  # severity: the current limit going down
    assert [c["name"] for c in parts["cases"]] == list(CASES)
    assert set(runs) == set(CASES)
    # every case runs both designs; the sweeps only the swept one
    assert all([d["design"] for d in c["designs"]] == ["pole_placement", "lqr"] for c in parts["cases"])
    assert all([d["name"] for d in sw["designs"]] == ["pole_placement"] for sw in parts["sweeps"].values())
    from arm_drake.experiments.parallel import ProcessPool

    with ProcessPool(2) as pool:
        pooled, _ = run_drivetrain(job, executor=pool)
    assert json.dumps(pooled, default=str, sort_keys=True) == json.dumps(parts, default=str, sort_keys=True)


def test_by_default_every_registered_kind_runs_the_cases_and_the_swept_ones_the_sweeps():
    s = ad.default_scenario()
    job = make_drivetrain_job(s)
    names = [n for n, _, _ in job.designs]
    remedies = [r.name for r in s.drivetrain_experiment.remedies]
    assert names == list(ad.controller_kinds()) + remedies
    # each remedy on pole placement and on integral action
    for kind in ("pole_placement", "integral"):
        for remedy in ("friction_compensation", "disturbance_observer", "dual_encoders"):
            assert f"{kind}+{remedy}" in remedies
    swept = {names[i] for (effect, value, i) in job.units if value is not None and effect != "friction_model"}
    assert swept == {"pole_placement", "integral"}
    # the wrong-model sweep: the friction-compensating remedies of those kinds
    assert {names[i] for (effect, _, i) in job.units if effect == "friction_model"} == {
        r.name for r in s.drivetrain_experiment.remedies if r.friction_compensation is not None}
    assert {(c, names[i]) for (c, v, i) in job.units if v is None} == {(c, n) for c in CASES for n in names}


def test_the_experiment_refuses_the_linear_plant_and_an_arm_with_its_own_drivetrain():
    with pytest.raises(ad.ConfigError, match=r"^--plant: the drivetrain acts on the nonlinear arm"):
        ad.run_experiment("drivetrain", ad.default_scenario(), "linear")
    s = ad.load_scenario(text="arm: {drivetrain: {coulomb_friction_Nm: [0.1, 0.1, 0.1]}}")
    with pytest.raises(ad.ConfigError, match=r"^arm\.drivetrain: experiment drivetrain sets each case's drivetrain"):
        ad.run_experiment("drivetrain", s)


@pytest.mark.slow
def test_the_sweep_perturbs_the_drivetrain_and_gives_the_same_result_on_a_pool():
    s = ad.load_scenario(text="""
arm: {drivetrain: {coulomb_friction_Nm: [0.3, 0.3, 0.3], viscous_friction_Nm_s_per_rad: [0.1, 0.1, 0.1],
                   joint_stiffness_Nm_per_rad: [20000, 20000, 20000], backlash_rad: [0.004, 0.004, 0.004]}}
robustness:
  samples: 2
  block: 1
  uncertainty: {coulomb_friction_Nm: 0.5, viscous_friction_Nm_s_per_rad: 0.5, backlash_rad: 0.5}
  simulation: {t_final: 1.0}
""")
    from arm_drake.experiments.robustness import sample_arm

    arm, factors, _ = sample_arm(s.arm, s.robustness.uncertainty, s.robustness.seed, 0)
    assert arm.drivetrain.coulomb_friction_Nm != s.arm.drivetrain.coulomb_friction_Nm
    assert arm.drivetrain.backlash_rad != s.arm.drivetrain.backlash_rad
    np.testing.assert_allclose(np.asarray(arm.drivetrain.backlash_rad) / 0.004, factors[-1])
    from arm_drake.experiments.parallel import ProcessPool

    job = ad.make_job(s)
    inline = ad.summarize(ad.run_sweep(job, 2, block=1, executor=ad.InlineExecutor()))
    with ProcessPool(2) as pool:
        pooled = ad.summarize(ad.run_sweep(job, 2, block=1, executor=pool))
    assert inline["n_valid"] == 2
    assert json.dumps(pooled, default=str, sort_keys=True) == json.dumps(inline, default=str, sort_keys=True)


def _remedy_unit(job, case, design):
    names = [n for n, _, _ in job.designs]
    return next(i for i, u in enumerate(job.units) if u[0] == case and u[1] is None and names[u[2]] == design)


@pytest.mark.slow
def test_the_remedies_meet_the_spec_where_the_reports_design_does_not():
    """The issue's targets at the cases' typical values: 9/9 with the friction, with the elasticity, with the
    play on link-side (dual) encoders, and at least 7/9 with everything at once (9/9 measured), where the
    report's pole placement meets 0/9, 3/9, 0/9 and 0/9 (each count from the runs' own pairs)."""
    s = ad.load_scenario(text="drivetrain_experiment: {designs: [pole_placement], sweep_designs: [pole_placement]}")
    job = make_drivetrain_job(s)
    both = "pole_placement+friction_compensation+dual_encoders"
    for case, design, least in (("friction", "pole_placement+friction_compensation", 9),
                                ("elasticity", "pole_placement+dual_encoders", 9),
                                ("backlash", "pole_placement+dual_encoders", 9),
                                # the issue asks 7/9 with everything; the README says the two together meet
                                # 9/9 with each effect and with all of them
                                ("friction", both, 9), ("elasticity", both, 9), ("backlash", both, 9),
                                ("all", both, 9)):
        entry, runs = evaluate_unit(job, _remedy_unit(job, case, design))
        report, _ = evaluate_unit(job, _remedy_unit(job, case, "pole_placement"))
        assert entry["pairs_meeting_spec"] >= least > report["pairs_meeting_spec"], (case, design)
        # within 2 % of each target at the end, recomputed from the runs
        ends = [abs(r.y[j, -1] - (r.amplitude if j == r.input - 1 else 0.0)) for r in runs for j in range(3)]
        assert max(ends) == pytest.approx(entry["max_final_error_rad"])


def test_link_encoders_without_an_observer_excite_the_spring():
    """Why the link-encoder remedy has an observer: feeding back the link's own velocity through the spring
    (non-collocated) diverges on the 5000 N m/rad joints, where dual encoders meet the spec."""
    s = ad.load_scenario(text="drivetrain_experiment: {designs: [pole_placement], sweep_designs: [pole_placement], "
                              "remedies: [{encoders: link}], simulation: {t_final: 2.0}}")
    job = make_drivetrain_job(s)
    entry, _ = evaluate_unit(job, _remedy_unit(job, "elasticity", "pole_placement+link_encoders"))
    assert entry["status"] == "failed" and "diverged" in entry["reason"]


def test_the_best_design_has_the_most_pairs_then_the_larger_margin_then_the_smaller_torque():
    from arm_drake.experiments.drivetrain import best_designs

    def d(name, pairs, torque):
        return {"design": name, "status": "ok", "pairs_meeting_spec": pairs, "peak_torque_Nm": [torque, 1, 1]}

    cases = [{"name": "friction", "designs": [d("a", 9, 12.0), d("b", 9, 11.0), d("c", 9, 10.0), d("e", 8, 1.0)]},
             {"name": "all", "designs": [{"design": "a", "status": "failed", "reason": "x"}]}]
    margins = {"a": {"input_disk_margin": 1.0, "output_disk_margin": 0.5},
               "b": {"input_disk_margin": 1.0, "output_disk_margin": 0.4},
               "c": {"input_disk_margin": 0.6, "output_disk_margin": 0.6},
               "e": {"input_disk_margin": 1.5, "output_disk_margin": 0.6}}
    best = best_designs(cases, margins)
    assert best[0]["design"] == "b" and best[0]["input_disk_margin"] == 1.0 and best[0]["peak_torque_Nm"][0] == 11.0
    assert best[1] == {"case": "all", "design": None}


@pytest.mark.parametrize("text, message", [
    ("[{kind: pole_placement}]", r"drivetrain_experiment\.remedies\[0\]: expected at least one remedy"),
    ("[{kind: nothing, encoders: both}]", r"drivetrain_experiment\.remedies\[0\]\.kind: expected one of"),
    ("[{encoders: both}, {encoders: both}]", r"drivetrain_experiment\.remedies\[1\]: expected each design once"),
    ("[{encoders: wrist}]", r"drivetrain_experiment\.remedies\[0\]\.encoders: expected one of motor, link, both"),
    ("[{disturbance_observer: {bandwidth_hz: 0}}]",
     r"drivetrain_experiment\.remedies\[0\]\.disturbance_observer\.bandwidth_hz: expected"),
    ("[{friction_compensation: {scale: .inf}}]",
     r"drivetrain_experiment\.remedies\[0\]\.friction_compensation\.scale: expected a finite number"),
])
def test_a_bad_remedy_is_refused_naming_the_field(text, message):
    with pytest.raises(ad.ConfigError, match=message):
        ad.load_scenario(text=f"drivetrain_experiment: {{remedies: {text}}}")



def test_a_wrong_friction_model_is_swept_on_the_friction_case_in_growing_error():
    from arm_drake.experiments.drivetrain import FRICTION_MODEL, drivetrain_units

    s = ad.load_scenario(text="drivetrain_experiment: {designs: [pole_placement], sweep_designs: [pole_placement], "
                              "friction_scale_sweep: [2.0, 0.5, 0.9, 1.25], remedies: [{friction_compensation: {}}, "
                              "{kind: lqr, friction_compensation: {}}, {encoders: both}]}")
    designs, units = drivetrain_units(s.drivetrain_experiment)
    swept = [(v, designs[i][0]) for (effect, v, i) in units if effect == FRICTION_MODEL]
    # only the compensating remedy of a swept kind; |log scale| growing, the smaller first on a tie
    assert swept == [(0.9, "pole_placement+friction_compensation"), (1.25, "pole_placement+friction_compensation"),
                     (0.5, "pole_placement+friction_compensation"), (2.0, "pole_placement+friction_compensation")]
    job = make_drivetrain_job(dataclasses.replace(s, drivetrain_experiment=dataclasses.replace(
        s.drivetrain_experiment, simulation=dataclasses.replace(s.drivetrain_experiment.simulation, t_final=3.0))))
    k = next(k for k, (effect, v, _) in enumerate(job.units) if effect == FRICTION_MODEL and v == 0.5)
    under, _ = evaluate_unit(job, k)
    exact, _ = evaluate_unit(job, next(k for k, (c, v, i) in enumerate(job.units) if c == "friction" and v is None
                                       and job.designs[i][0] == "pole_placement+friction_compensation"))
    assert under["effect"] == FRICTION_MODEL and under["value"] == 0.5
    assert under["max_final_error_rad"] > 10 * exact["max_final_error_rad"]  # half the friction left uncancelled


@pytest.mark.parametrize("text, message", [
    ("{friction_scale_sweep: [0]}", r"drivetrain_experiment\.friction_scale_sweep\[0\]: expected a factor > 0"),
    ("{friction_scale_sweep: [11]}", r"drivetrain_experiment\.friction_scale_sweep\[0\]: expected a factor > 0 and <= 10"),
    ("{friction_scale_sweep: [.nan]}", r"drivetrain_experiment\.friction_scale_sweep\[0\]: expected a finite number"),
])
def test_a_bad_friction_scale_sweep_is_refused(text, message):
    with pytest.raises(ad.ConfigError, match=message):
        ad.load_scenario(text=f"drivetrain_experiment: {text}")

"""Every leaf field of a Scenario changes the output of the command that reads it, or is refused where it
does not apply: no field is validated and then silently ignored.

Each field gets a new value and a witness: the public function a command runs for that section (the
design, a run, the sweep's job, the map's job, ...) on a short horizon. The witness's output with the new
value must differ from its output with the default. A field whose new value must be refused says so; a
field that by design changes no output (a label, how work is chunked, the wall clock) is listed in
EXEMPT with its reason, and the test checks that the list covers exactly the rest.
"""

import dataclasses
import json

import numpy as np
import pytest

import arm_drake as ad

#: A short horizon for every run a witness makes.
BASE = "simulation: {t_final: 1.0}\nnoise: {sample_period_s: 0.01}\n"
#: The digital sweep's witness runs a small sweep (4 runs and the coarse one, not 42 and 5 kHz): each digital
#: field's new value below still differs from this base's.
DIGITAL_BASE = "digital: {sample_rates_hz: [50.0, 200.0], velocity_sources: [ideal, difference], designs: [pole_placement]}\n"


def _fingerprint(value) -> str:
    """A comparable text of a witness's output (arrays as lists, infinities and complex numbers kept)."""
    return json.dumps(value, sort_keys=True, default=lambda o: repr(np.asarray(o).tolist()))


def _model(s):
    m = ad.linear_model(s, "drake", "equilibrium")
    return {"A": m.A, "B": m.B, "q0": m.q0}


def _report_model(s):
    m = ad.linear_model(s, "drake", "report")
    return {"A": m.A, "u0": m.u0}


def _design(s):
    model = ad.linear_model(s, "drake", "equilibrium")
    comp = ad.design_controller(model, s.design, noise=s.noise)
    return {"K": comp.sf.K, "G": comp.sf.G, "L": comp.L}


def _limits(s):
    return ad.build_for(s, "sf", "nonlinear").loop.torque_limits


def _fig5(s):
    model = ad.linear_model(s, "eq15", "report")
    comp = ad.design_controller(model, s.design)
    from arm_drake.experiments.compare import compare  # what `arm-drake compare` runs

    return compare(model, comp, s.design.estimation_error, 1.0, log_period=0.01).payload()


def _search(s):
    model = ad.linear_model(s, "eq15", "report")
    from arm_drake.search import search  # what `arm-drake search` runs

    return search(model, s.search).payload()


def _steps(s, plant="linear"):
    res = ad.simulate_steps(ad.build_for(s, "sf", plant), s)
    run = res.runs[0]
    return {"t": run.t, "y": run.y[:, ::50], "steps": run.steps}


def _nonlinear_steps(s):
    return _steps(s, "nonlinear")


def _step_verdicts(s):
    """Each pair's settling verdict on the nonlinear arm (``settled``, ``settled off target``, ``not settled``)."""
    return [p["settling"] for p in ad.simulate_steps(ad.build_for(s, "sf", "nonlinear"), s).payload()["pairs"]]


def _elastic_steps(s):
    """The nonlinear steps on elastic joints, where the encoders' side matters (on rigid joints it reads the
    same state: tests/systems/test_remedies.py)."""
    arm = dataclasses.replace(s.arm, drivetrain=ad.Drivetrain(joint_stiffness_Nm_per_rad=[2000.0] * 3))
    return _steps(dataclasses.replace(s, arm=arm), "nonlinear")


def _drivetrain_job(s):
    """What `experiment drivetrain` runs: each case's drivetrain, the units and sweeps, the designs, each run."""
    from arm_drake.experiments.drivetrain import CASES, case_drivetrain, drivetrain_units

    e = s.drivetrain_experiment
    kinds, units = drivetrain_units(e)  # what make_drivetrain_job designs and runs (designing all is slow)
    return {"cases": {c: dataclasses.asdict(case_drivetrain(e, c)) for c in CASES}, "kinds": kinds,
            "units": units, "simulation": e.simulation}


def _drivetrain_unit(case, design):
    """One unit's verdicts: the spec with the final error, the limit cycle."""
    def witness(s):
        from arm_drake.experiments.drivetrain import evaluate_unit, make_drivetrain_job

        s = dataclasses.replace(s, drivetrain_experiment=dataclasses.replace(
            s.drivetrain_experiment, designs=[design], sweep_designs=[design], joint_stiffness_Nm_per_rad=1000.0))
        s.drivetrain_experiment.simulation.t_final = 3.0
        job = make_drivetrain_job(s)
        entry, _ = evaluate_unit(job, next(i for i, u in enumerate(job.units) if u[0] == case and u[1] is None))
        return entry

    witness.__name__ = f"_drivetrain_unit_{case}_{design}"
    return witness


_IDEAL_UNIT = _drivetrain_unit("ideal", "pole_placement")
_ELASTIC_UNIT = _drivetrain_unit("elasticity", "integral")


def _identification_motion(s):
    """What `excite` runs: the motion (its coefficients, scaled), the controller's gains, the log's noise."""
    from arm_drake.experiments.identification import excitation_motion

    c, cond = excitation_motion(s)
    return {"c": c, "cond": cond, "design": s.identification.design}


_IDENT_RUN = {}


def _identification_fit(s):
    """What `identify` computes from one short noise-free log of the default arm with friction, the section's
    fit settings applied."""
    import dataclasses as dc

    from arm_drake.experiments.identification import identify, run_excitation, with_noise

    base = ad.load_scenario(text="arm: {drivetrain: {coulomb_friction_Nm: [0.5, 0.3, 0.2]}}\n"
                                 "identification: {duration_s: 4.0}")
    if "log" not in _IDENT_RUN:
        _IDENT_RUN["log"] = run_excitation(base, noise=False)
    ident = dc.replace(s.identification, duration_s=4.0)
    log = with_noise(_IDENT_RUN["log"], ident, ident.seed)
    out = identify(log, dc.replace(base, identification=ident))
    return {"fit": out["fit"], "validation": out["validation"], "q": log.q[:, ::100]}


def _identification_log(s):
    """The log `excite` writes: its length and sampling (short runs)."""
    from arm_drake.experiments.identification import run_excitation

    s = dataclasses.replace(s, identification=dataclasses.replace(
        s.identification, duration_s=min(s.identification.duration_s, 2.0), candidates=2))
    log = run_excitation(s)
    return {"t": log.t, "q": log.q[:, ::50]}


def _unstable(s):
    """What `simulate` says of a loop that diverges (a 4 Hz sampled controller): it stops at the bound."""
    slow = dataclasses.replace(s, implementation=ad.Implementation(sample_period_s=0.25))
    try:
        ad.simulate_steps(ad.build_for(slow, "sf", "nonlinear"), slow)
    except ad.SimulationError as exc:
        return str(exc)
    return "settled"


def _disturbance(s):
    return ad.run_experiment("disturbance", s, "linear", only=["pole_placement"]).payload["designs"]


def _noise(s):
    return ad.run_experiment("kalman", s, "linear", only=["pole_placement+kalman"]).payload["designs"][0]["noise"]


def _job(s):
    job = ad.make_job(s)
    arms = [ad.sample_arm(job.arm, job.uncertainty, job.seed, k) for k in range(3)]
    return {"designs": [n for n, _ in job.designs], "simulation": job.simulation, "spec": job.spec,
            "disturbance": repr(job.disturbance), "arms": [repr(a) for a in arms]}


def _sweep_size(s):
    return s.robustness.samples  # what the CLI's sweep runs: tests/experiments/test_robustness.py checks it runs


def _sampled(s):
    return _steps(s, "nonlinear")


def _digital(s):
    runs = ad.run_experiment("digital", s).payload["runs"]
    return [{k: r[k] for k in ("velocity_source", "sample_rate_hz", "delay_samples", "encoder_counts_per_rev",
                               "gain", "K", "max_overshoot_pct")} for r in runs]


def _trajectory(s):
    traj, t_end = ad.trajectory_of(s)
    t = np.linspace(traj.start_time(), traj.end_time(), 7)
    return {"t_end": t_end, "q": [traj.value(float(v)).ravel() for v in t]}


def _tracking_designs(s):
    return [d["name"] for d in ad.run_experiment("tracking", s, only=["pole_placement"]).payload["designs"]] + \
        list(s.trajectory.designs)


def _workspace(s):
    job = ad.make_workspace_job(s)
    return {"designs": [n for n, _ in job.designs], "targets": job.targets, "simulation": job.simulation,
            "spec": job.spec}


#: path -> (YAML of the new value, witness) or (YAML, "refused", the message's start).
FIELDS = {
    "arm.link_lengths": ("arm: {link_lengths: [0.6, 0.5, 0.5]}", _model),
    "arm.com_distances": ("arm: {com_distances: [0.3, 0.25, 0.25]}", _model),
    "arm.link_masses": ("arm: {link_masses: [0.6, 0.5, 0.5]}", _model),
    "arm.link_inertias": ("arm: {link_inertias: [0.02, 0.01, 0.01]}", _model),
    "arm.motor_masses": ("arm: {motor_masses: [0.3, 0.2, 0.2]}", _model),
    "arm.rotor_inertias": ("arm: {rotor_inertias: [1e-4, 1e-5, 1e-5]}", _model),
    "arm.gear_ratios": ("arm: {gear_ratios: [60, 50, 50]}", _model),
    "arm.gravity": ("arm: {gravity: 1.62}", _model),
    "arm.rotor_model": ("arm: {rotor_model: reflected}", _model),
    "arm.effort_limits": ("arm: {effort_limits: [40, 20, 5]}", _limits),
    "arm.drivetrain.viscous_friction_Nm_s_per_rad": (
        "arm: {drivetrain: {viscous_friction_Nm_s_per_rad: [0.5, 0.5, 0.5]}}", _nonlinear_steps),
    "arm.drivetrain.coulomb_friction_Nm": ("arm: {drivetrain: {coulomb_friction_Nm: [0.5, 0.5, 0.5]}}",
                                           _nonlinear_steps),
    "arm.drivetrain.stiction_velocity_rad_per_s": (
        "arm: {drivetrain: {stiction_velocity_rad_per_s: [0.1, 0.01, 0.01]}}", "refused",
        "arm.drivetrain.stiction_velocity_rad_per_s"),
    "arm.drivetrain.backlash_rad": ("arm: {drivetrain: {backlash_rad: [0.01, 0, 0]}}", "refused",
                                    "arm.drivetrain.backlash_rad"),
    "arm.drivetrain.joint_stiffness_Nm_per_rad": (
        "arm: {drivetrain: {joint_stiffness_Nm_per_rad: [2000, 2000, 2000]}}", _nonlinear_steps),
    "arm.drivetrain.motor": ("arm: {drivetrain: {motor: {current_limit_A: [1, 1, 1]}}}", _nonlinear_steps),
    "operating_point.q": ("operating_point: {q: [-1.5, 1.5, 0.1]}", _model),
    "operating_point.tau": ("operating_point: {tau: [0.5, 0, 0]}", _report_model),
    "design.controller.alpha": ("design: {controller: {alpha: [4, 7, 7]}}", _design),
    "design.controller.allow_unstable": ("design: {controller: {alpha: [-1, 5, 5], allow_unstable: true}}",
                                         _design),
    "design.observer.factor": ("design: {observer: {factor: 4}}", _design),
    "design.estimation_error": ("design: {estimation_error: [0.1, 0, 0, 0, 0, 0]}", _fig5),
    "design.alpha": ("design: {alpha: [4, 7, 7]}", _design),
    "design.observer_factor": ("design: {observer_factor: 4}", _design),
    "design.allow_unstable": ("design: {alpha: [-1, 5, 5], allow_unstable: true}", _design),
    "search.alpha1": ("search: {alpha1: [4.0, 5.0, 0.5]}", _search),
    "search.alpha2": ("search: {alpha2: [7.0, 7.5, 0.5]}", _search),
    "search.alpha3": ("search: {alpha3: [7.0, 7.3, 0.3]}", _search),
    "search.max_overshoot_pct": ("search: {max_overshoot_pct: 0.01}", _search),
    "search.max_settling_time_s": ("search: {max_settling_time_s: 0.9}", _search),
    "search.max_final_error_pct": ("search: {max_final_error_pct: 0.01}", _step_verdicts),
    "search.placement": ("search: {placement: decoupling}", _search),
    "simulation.t_final": ("simulation: {t_final: 1.5}", _steps),
    "simulation.log_period": ("simulation: {log_period: 0.002}", _steps),
    "simulation.nonlinear_step": ("simulation: {nonlinear_step: 0.1}", lambda s: _steps(s, "nonlinear")),
    "simulation.divergence_bound": ("simulation: {divergence_bound: 50}", _unstable),
    "simulation.simulator.accuracy": ("simulation: {simulator: {accuracy: 1e-5}}", _steps),
    "simulation.simulator.integration_scheme": ("simulation: {simulator: {integration_scheme: runge_kutta3}}",
                                                _steps),
    "simulation.simulator.max_step_size": ("simulation: {simulator: {max_step_size: 0.001}}", _steps),
    "simulation.simulator.use_error_control": ("simulation: {simulator: {use_error_control: false, "
                                               "max_step_size: 0.01}}", _steps),
    "simulation.simulator.publish_every_time_step": ("simulation: {simulator: {publish_every_time_step: true}}",
                                                     "refused", "simulation.simulator.publish_every_time_step:"),
    "simulation.simulator.start_time": ("simulation: {simulator: {start_time: 1.0}}", "refused",
                                        "simulation.simulator.start_time:"),
    "simulation.accuracy": ("simulation: {accuracy: 1e-5}", _steps),
    "disturbance.shape": ("disturbance: {shape: pulse}", _disturbance),
    "disturbance.joint": ("disturbance: {joint: 2}", _disturbance),
    "disturbance.torque_Nm": ("disturbance: {torque_Nm: 0.5}", _disturbance),
    "disturbance.start_s": ("disturbance: {start_s: 0.2}", _disturbance),
    "disturbance.duration_s": ("disturbance: {shape: pulse, duration_s: 0.2}", _disturbance),
    "disturbance.frequency_hz": ("disturbance: {shape: sine, frequency_hz: 2.0}", _disturbance),
    "noise.measurement_intensity": ("noise: {measurement_intensity: [1e-6, 1e-6, 1e-6]}", _noise),
    "noise.process_intensity": ("noise: {process_intensity: [1e-3, 1e-3, 1e-3]}", _noise),
    "noise.sample_period_s": ("noise: {sample_period_s: 0.005}", _noise),
    "noise.seed": ("noise: {seed: 9}", _noise),
    "noise.simulator.accuracy": ("noise: {simulator: {accuracy: 1e-3}}", _noise),
    "noise.simulator.integration_scheme": ("noise: {simulator: {integration_scheme: runge_kutta2}}", _noise),
    "noise.simulator.max_step_size": ("noise: {simulator: {max_step_size: 0.001}}", _noise),
    "noise.simulator.use_error_control": ("noise: {simulator: {use_error_control: false, max_step_size: 0.01}}",
                                          _noise),
    "noise.simulator.publish_every_time_step": ("noise: {simulator: {publish_every_time_step: true}}", "refused",
                                                "noise.simulator.publish_every_time_step:"),
    "noise.simulator.start_time": ("noise: {simulator: {start_time: 1.0}}", "refused",
                                   "noise.simulator.start_time:"),
    "robustness.samples": ("robustness: {samples: 8}", _sweep_size),
    "robustness.seed": ("robustness: {seed: 5}", _job),
    "robustness.uncertainty.link_masses": ("robustness: {uncertainty: {link_masses: 0.3}}", _job),
    "robustness.uncertainty.viscous_friction_Nm_s_per_rad": (
        "robustness: {uncertainty: {viscous_friction_Nm_s_per_rad: 0.3}}", "refused",
        "robustness.uncertainty.viscous_friction_Nm_s_per_rad"),
    "robustness.uncertainty.coulomb_friction_Nm": ("robustness: {uncertainty: {coulomb_friction_Nm: 0.3}}", "refused",
                                                   "robustness.uncertainty.coulomb_friction_Nm"),
    "robustness.uncertainty.backlash_rad": ("robustness: {uncertainty: {backlash_rad: 0.3}}", "refused",
                                            "robustness.uncertainty.backlash_rad"),
    "robustness.uncertainty.motor_masses": ("robustness: {uncertainty: {motor_masses: 0.3}}", _job),
    "robustness.uncertainty.link_lengths": ("robustness: {uncertainty: {link_lengths: 0.05}}", _job),
    "robustness.uncertainty.com_distances": ("robustness: {uncertainty: {com_distances: 0.3}}", _job),
    "robustness.uncertainty.link_inertias": ("robustness: {uncertainty: {link_inertias: 0.3}}", _job),
    "robustness.uncertainty.rotor_inertias": ("robustness: {uncertainty: {rotor_inertias: 0.3}}", _job),
    "robustness.uncertainty.gear_ratios": ("robustness: {uncertainty: {gear_ratios: 0.05}}", _job),
    "robustness.uncertainty.distribution": ("robustness: {uncertainty: {distribution: normal}}", _job),
    "robustness.designs": ("robustness: {designs: [pole_placement, lqr]}", _job),
    "robustness.disturbance": ("robustness: {disturbance: true}", _job),
    "robustness.simulation.t_final": ("robustness: {simulation: {t_final: 2.0}}", _job),
    "robustness.simulation.log_period": ("robustness: {simulation: {log_period: 0.005}}", _job),
    "robustness.simulation.nonlinear_step": ("robustness: {simulation: {nonlinear_step: 0.1}}", _job),
    "robustness.simulation.divergence_bound": ("robustness: {simulation: {divergence_bound: 50}}", _job),
    "robustness.simulation.simulator.accuracy": ("robustness: {simulation: {simulator: {accuracy: 1e-5}}}", _job),
    "robustness.simulation.simulator.integration_scheme": (
        "robustness: {simulation: {simulator: {integration_scheme: runge_kutta3}}}", _job),
    "robustness.simulation.simulator.max_step_size": (
        "robustness: {simulation: {simulator: {max_step_size: 0.01}}}", _job),
    "robustness.simulation.simulator.use_error_control": (
        "robustness: {simulation: {simulator: {use_error_control: false, max_step_size: 0.01}}}", _job),
    "robustness.simulation.simulator.publish_every_time_step": (
        "robustness: {simulation: {simulator: {publish_every_time_step: true}}}", "refused",
        "robustness.simulation.simulator.publish_every_time_step:"),
    "robustness.simulation.simulator.start_time": (
        "robustness: {simulation: {simulator: {start_time: 1.0}}}", "refused",
        "robustness.simulation.simulator.start_time:"),
    "robustness.simulation.accuracy": ("robustness: {simulation: {accuracy: 1e-5}}", _job),
    "implementation.sample_period_s": ("implementation: {sample_period_s: 0.01}", _sampled),
    "implementation.delay_samples": ("implementation: {sample_period_s: 0.01, delay_samples: 1}", _sampled),
    "implementation.encoder_counts_per_rev": ("implementation: {sample_period_s: 0.01, encoder_counts_per_rev: 64}",
                                              _sampled),
    "implementation.velocity_source": ("implementation: {sample_period_s: 0.01, velocity_source: difference}",
                                       _sampled),
    "implementation.velocity_filter_hz": ("implementation: {sample_period_s: 0.01, velocity_source: difference, "
                                          "velocity_filter_hz: 20}", _sampled),
    "implementation.gain": ("implementation: {sample_period_s: 0.01, gain: discrete}", _sampled),
    "implementation.encoders": ("implementation: {encoders: both}", _elastic_steps),
    "design.friction_compensation": ("design: {friction_compensation: {viscous_Nm_s_per_rad: [0.1, 0.1, 0.1], "
                                     "coulomb_Nm: [0.2, 0.2, 0.2]}}", _nonlinear_steps),
    "design.disturbance_observer": ("design: {disturbance_observer: {bandwidth_hz: 3}}", _nonlinear_steps),
    "digital.sample_rates_hz": ("digital: {sample_rates_hz: [100.0]}", _digital),
    "digital.velocity_sources": ("digital: {velocity_sources: [difference]}", _digital),
    "digital.designs": ("digital: {designs: [lqr]}", _digital),
    "digital.gain": ("digital: {gain: discrete}", _digital),
    "digital.coarse_rate_hz": ("digital: {coarse_rate_hz: 100.0}", _digital),
    "digital.coarse_delay_samples": ("digital: {coarse_delay_samples: 2}", _digital),
    "digital.coarse_encoder_counts_per_rev": ("digital: {coarse_encoder_counts_per_rev: 64}", _digital),
    "trajectory.waypoints_rad": ("trajectory: {waypoints_rad: [[-1.5707963267948966, 1.5707963267948966, 0], "
                                 "[-1.0, 1.0, 0.3]]}", _trajectory),
    "trajectory.end_effector_targets_m": ("trajectory: {end_effector_targets_m: [[0.5, 0.5, 0.0], "
                                          "[0.8, 0.3, 0.0]]}", _trajectory),
    "trajectory.elbow": ("trajectory: {end_effector_targets_m: [[0.5, 0.5, 0.0], [0.8, 0.3, 0.0]], elbow: up}",
                         _trajectory),
    "trajectory.duration_s": ("trajectory: {duration_s: 1.0}", _trajectory),
    "trajectory.profile": ("trajectory: {profile: cubic}", "refused", "trajectory.profile:"),
    "trajectory.hold_s": ("trajectory: {hold_s: 0.2}", _trajectory),
    "trajectory.designs": ("trajectory: {designs: [pole_placement]}", _tracking_designs),
    "workspace.q1_offsets_rad": ("workspace: {q1_offsets_rad: [-0.5, 0.5]}", _workspace),
    "workspace.q2_offsets_rad": ("workspace: {q2_offsets_rad: [-0.5, 0.5]}", _workspace),
    "workspace.cells": ("workspace: {cells: [2, 3]}", _workspace),
    "workspace.max_final_error_pct": ("workspace: {max_final_error_pct: 5.0}", _workspace),
    "workspace.designs": ("workspace: {designs: [pole_placement]}", _workspace),
    "workspace.simulation.t_final": ("workspace: {simulation: {t_final: 2.0}}", _workspace),
    "workspace.simulation.log_period": ("workspace: {simulation: {log_period: 0.005}}", _workspace),
    "workspace.simulation.nonlinear_step": ("workspace: {simulation: {nonlinear_step: 0.1}}", "refused",
                                            "workspace.simulation.nonlinear_step:"),
    "workspace.simulation.divergence_bound": ("workspace: {simulation: {divergence_bound: 50}}", _workspace),
    "workspace.simulation.simulator.accuracy": ("workspace: {simulation: {simulator: {accuracy: 1e-5}}}",
                                                _workspace),
    "workspace.simulation.simulator.integration_scheme": (
        "workspace: {simulation: {simulator: {integration_scheme: runge_kutta3}}}", _workspace),
    "workspace.simulation.simulator.max_step_size": (
        "workspace: {simulation: {simulator: {max_step_size: 0.01}}}", _workspace),
    "workspace.simulation.simulator.use_error_control": (
        "workspace: {simulation: {simulator: {use_error_control: false, max_step_size: 0.01}}}", _workspace),
    "workspace.simulation.simulator.publish_every_time_step": (
        "workspace: {simulation: {simulator: {publish_every_time_step: true}}}", "refused",
        "workspace.simulation.simulator.publish_every_time_step:"),
    "workspace.simulation.simulator.start_time": (
        "workspace: {simulation: {simulator: {start_time: 1.0}}}", "refused",
        "workspace.simulation.simulator.start_time:"),
    "workspace.simulation.accuracy": ("workspace: {simulation: {accuracy: 1e-5}}", _workspace),
    "drivetrain_experiment.viscous_friction_Nm_s_per_rad": (
        "drivetrain_experiment: {viscous_friction_Nm_s_per_rad: 0.4}", _drivetrain_job),
    "drivetrain_experiment.coulomb_friction_Nm": ("drivetrain_experiment: {coulomb_friction_Nm: 1.0}", _drivetrain_job),
    "drivetrain_experiment.stiction_velocity_rad_per_s": (
        "drivetrain_experiment: {stiction_velocity_rad_per_s: 0.01}", _drivetrain_job),
    "drivetrain_experiment.backlash_rad": ("drivetrain_experiment: {backlash_rad: 0.02}", _drivetrain_job),
    "drivetrain_experiment.mesh_stiffness_Nm_per_rad": (
        "drivetrain_experiment: {mesh_stiffness_Nm_per_rad: 10000.0}", _drivetrain_job),
    "drivetrain_experiment.joint_stiffness_Nm_per_rad": (
        "drivetrain_experiment: {joint_stiffness_Nm_per_rad: 2000.0}", _drivetrain_job),
    "drivetrain_experiment.motor.torque_constant_Nm_per_A": (
        "drivetrain_experiment: {motor: {torque_constant_Nm_per_A: [0.05, 0.05, 0.05]}}", _drivetrain_job),
    "drivetrain_experiment.motor.resistance_ohm": (
        "drivetrain_experiment: {motor: {resistance_ohm: [1.0, 1.0, 1.0]}}", _drivetrain_job),
    "drivetrain_experiment.motor.voltage_limit_V": (
        "drivetrain_experiment: {motor: {voltage_limit_V: [12.0, 12.0, 12.0]}}", _drivetrain_job),
    "drivetrain_experiment.motor.current_limit_A": (
        "drivetrain_experiment: {motor: {current_limit_A: [3.0, 3.0, 3.0]}}", _drivetrain_job),
    "drivetrain_experiment.designs": ("drivetrain_experiment: {designs: [lqr]}", _drivetrain_job),
    "drivetrain_experiment.friction_scale_sweep": ("drivetrain_experiment: {friction_scale_sweep: [0.7]}",
                                                    _drivetrain_job),
    "drivetrain_experiment.remedies": ("drivetrain_experiment: {remedies: [{encoders: both}]}", _drivetrain_job),
    "drivetrain_experiment.sweep_designs": ("drivetrain_experiment: {sweep_designs: [lqr]}", _drivetrain_job),
    "drivetrain_experiment.coulomb_sweep_Nm": ("drivetrain_experiment: {coulomb_sweep_Nm: [0.3]}", _drivetrain_job),
    "drivetrain_experiment.backlash_sweep_rad": ("drivetrain_experiment: {backlash_sweep_rad: [0.003]}",
                                                 _drivetrain_job),
    "drivetrain_experiment.stiffness_sweep_Nm_per_rad": (
        "drivetrain_experiment: {stiffness_sweep_Nm_per_rad: [3000.0]}", _drivetrain_job),
    "drivetrain_experiment.current_limit_sweep_A": ("drivetrain_experiment: {current_limit_sweep_A: [2.0]}",
                                                    _drivetrain_job),
    "drivetrain_experiment.max_final_error_pct": ("drivetrain_experiment: {max_final_error_pct: 0.1}", _IDEAL_UNIT),
    "drivetrain_experiment.limit_cycle_amplitude_rad": (
        "drivetrain_experiment: {limit_cycle_amplitude_rad: 0.1}", _ELASTIC_UNIT),
    "drivetrain_experiment.simulation.t_final": ("drivetrain_experiment: {simulation: {t_final: 5.0}}",
                                                 _drivetrain_job),
    "drivetrain_experiment.simulation.log_period": ("drivetrain_experiment: {simulation: {log_period: 0.004}}",
                                                    _drivetrain_job),
    "drivetrain_experiment.simulation.nonlinear_step": (
        "drivetrain_experiment: {simulation: {nonlinear_step: 0.1}}", _drivetrain_job),
    "drivetrain_experiment.simulation.divergence_bound": (
        "drivetrain_experiment: {simulation: {divergence_bound: 10.0}}", _drivetrain_job),
    "drivetrain_experiment.simulation.accuracy": ("drivetrain_experiment: {simulation: {accuracy: 1e-6}}",
                                                  _drivetrain_job),
    "drivetrain_experiment.simulation.simulator.integration_scheme": (
        "drivetrain_experiment: {simulation: {simulator: {integration_scheme: runge_kutta3}}}", _drivetrain_job),
    "drivetrain_experiment.simulation.simulator.accuracy": (
        "drivetrain_experiment: {simulation: {simulator: {accuracy: 1e-6}}}", _drivetrain_job),
    "drivetrain_experiment.simulation.simulator.max_step_size": (
        "drivetrain_experiment: {simulation: {simulator: {max_step_size: 0.01}}}", _drivetrain_job),
    "drivetrain_experiment.simulation.simulator.use_error_control": (
        "drivetrain_experiment: {simulation: {simulator: {use_error_control: false}}}", _drivetrain_job),
    "drivetrain_experiment.simulation.simulator.publish_every_time_step": (
        "drivetrain_experiment: {simulation: {simulator: {publish_every_time_step: true}}}", "refused",
        "drivetrain_experiment.simulation.simulator.publish_every_time_step"),
    "drivetrain_experiment.simulation.simulator.start_time": (
        "drivetrain_experiment: {simulation: {simulator: {start_time: 1.0}}}", "refused",
        "drivetrain_experiment.simulation.simulator.start_time"),
    "identification.duration_s": ("identification: {duration_s: 1.0}", _identification_log),
    "identification.sample_period_s": ("identification: {sample_period_s: 0.005}", _identification_log),
    "identification.base_frequency_hz": ("identification: {base_frequency_hz: 0.2}", _identification_motion),
    "identification.harmonics": ("identification: {harmonics: 3}", _identification_motion),
    "identification.amplitude_rad": ("identification: {amplitude_rad: [0.5, 0.8, 0.8]}", _identification_motion),
    "identification.candidates": ("identification: {candidates: 5}", _identification_motion),
    "identification.design": ("identification: {design: pole_placement}", _identification_log),
    "identification.measurement_noise_std_rad": ("identification: {measurement_noise_std_rad: 1e-3}",
                                                  _identification_fit),
    "identification.torque_noise_std_Nm": ("identification: {torque_noise_std_Nm: 0.1}", _identification_fit),
    "identification.seed": ("identification: {seed: 3}", _identification_motion),
    "identification.filter_window_s": ("identification: {filter_window_s: 0.05}", _identification_fit),
    "identification.validation_fraction": ("identification: {validation_fraction: 0.4}", _identification_fit),
}

#: Fields that change no output by design, with the reason (each is tested where it is used).
EXEMPT = {
    "name": "a label: the reproduce report's and a result's heading",
    "robustness.block": "how the sweep chunks its samples: results are identical for any block (test_robustness)",
    "workspace.block": "how the map chunks its cells: results are identical for any block (test_workspace)",
    "simulation.simulator.target_realtime_rate": "paces the wall clock (Drake's Simulator), not the result",
    "noise.simulator.target_realtime_rate": "paces the wall clock (Drake's Simulator), not the result",
    "robustness.simulation.simulator.target_realtime_rate": "paces the wall clock, not the result",
    "workspace.simulation.simulator.target_realtime_rate": "paces the wall clock, not the result",
    "drivetrain_experiment.simulation.simulator.target_realtime_rate": "paces the wall clock, not the result",
}


def _leaves(obj, path=""):
    if dataclasses.is_dataclass(obj):
        for f in dataclasses.fields(obj):
            yield from _leaves(getattr(obj, f.name), f"{path}.{f.name}" if path else f.name)
    elif type(obj).__module__.startswith("pydrake"):  # an embedded Drake config struct
        for name in dir(obj):
            if not name.startswith("_") and not callable(getattr(obj, name)):
                yield f"{path}.{name}"
    else:
        yield path


def test_the_table_covers_every_leaf_field_of_the_scenario():
    leaves = set(_leaves(ad.default_scenario()))
    assert leaves == set(FIELDS) | set(EXEMPT), (leaves - set(FIELDS) - set(EXEMPT), set(FIELDS) - leaves)
    assert not set(FIELDS) & set(EXEMPT)


_BASELINES = {}


def _base(witness) -> list:
    """The scenario text a witness's runs start from (both the baseline and the changed field)."""
    return [BASE, DIGITAL_BASE] if witness is _digital else [BASE]


def _baseline(witness):
    if witness not in _BASELINES:
        _BASELINES[witness] = _fingerprint(witness(ad.load_scenario(text=_base(witness))))
    return _BASELINES[witness]


@pytest.mark.slow
@pytest.mark.parametrize("path", sorted(FIELDS))
def test_a_field_changes_what_its_command_computes_or_is_refused(path):
    yaml, witness, *message = FIELDS[path]
    text = [BASE, yaml]  # the new value merged over the short horizon, as --set does
    if witness == "refused":
        with pytest.raises(ad.ConfigError, match="^" + message[0].replace(".", r"\.")):
            ad.load_scenario(text=text)
        return
    s = ad.load_scenario(text=[*_base(witness), yaml])
    assert _fingerprint(witness(s)) != _baseline(witness), f"{path}: {yaml} changed nothing the command computes"


def test_the_witnesses_fingerprints_are_deterministic():
    s = ad.load_scenario(text=BASE)
    assert _fingerprint(_design(s)) == _fingerprint(_design(s))
    assert _fingerprint({"a": np.arange(3)}) != _fingerprint({"a": np.arange(3) + 1e-12})

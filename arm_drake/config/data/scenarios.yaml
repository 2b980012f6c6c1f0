# Named scenarios: `arm-drake ... --scenario NAME`. Each is merged over the
# defaults (arm_drake/config/data/default.yaml spells them out); the comment
# right above a scenario is its description (`arm-drake scenarios`).

# The report's arm, operating point, pole placement and observer: every default.
Default: {}

# The same arm on the Moon.
Moon:
  arm: {gravity: 1.62}

# Drake's diagonal-only reflected rotor inertia instead of the report's J_OM.
ReflectedRotor:
  arm: {rotor_model: reflected}

# The report's LQR weights (Q = I, R = 0.1 I) in place of pole placement.
Lqr:
  design:
    controller: !Lqr {Q: [1, 1, 1, 1, 1, 1], R: [0.1, 0.1, 0.1]}

# Slower, coarser search around the printed best.
CoarseSearch:
  search:
    alpha1: [4.0, 5.0, 0.25]
    alpha2: [7.0, 8.0, 0.25]
    alpha3: [7.0, 8.0, 0.25]

# The report's poles with each pair on its own joint: no cross-coupling.
Decoupling:
  design:
    controller: !Decoupling {alpha: [5.0, 7.5, 7.3]}

# The report's pole placement plus the integral of the tracking error.
Integral:
  design:
    controller: !Integral {alpha: [5.0, 7.5, 7.3], integrator_poles: [-2.0, -2.5, -3.0]}

# The report's pole placement with Drake's steady-state Kalman filter as the observer (W, V from noise).
Kalman:
  design:
    observer: !Kalman {}

# Every section and every option set at once (as Drake's hardware_sim "OneOfEverything"): a model-based
# law sampled at 200 Hz with encoders, differenced and filtered velocities and a delay, torque limits, the
# Kalman filter, a pulse disturbance, noise, a small sweep, map and motion. A test loads it and runs every
# command on it: each applies what it honours and refuses the rest in one line.
OneOfEverything:
  arm: {gravity: 9.81, effort_limits: [40.0, 20.0, 5.0], rotor_model: full}
  operating_point: {q: [-1.5, 1.5, 0.1], tau: [0.5, 0.0, 0.0]}
  design:
    controller: !GravityCompensated {alpha: [5.0, 7.5, 7.3]}
    observer: !Kalman {}
    estimation_error: [0.02, 0.02, 0.02, 0.0, 0.0, 0.0]
  search:
    alpha1: [4.8, 5.0, 0.2]
    alpha2: [7.3, 7.5, 0.2]
    alpha3: [7.1, 7.3, 0.2]
    max_overshoot_pct: 5.0
    max_settling_time_s: 3.0
  simulation: {t_final: 3.0, log_period: 0.002, nonlinear_step: 0.05}
  disturbance: {shape: pulse, joint: 2, torque_Nm: 0.5, start_s: 0.5, duration_s: 0.2}
  noise: {seed: 7, sample_period_s: 0.002}
  robustness: {samples: 4, seed: 3, block: 2, designs: [pole_placement, gravity_compensated]}
  implementation:
    sample_period_s: 0.005
    delay_samples: 1
    encoder_counts_per_rev: 4096
    velocity_source: difference
    velocity_filter_hz: 40.0
    gain: emulation
  digital: {sample_rates_hz: [50.0, 200.0], velocity_sources: [ideal, difference], designs: [pole_placement]}
  trajectory: {waypoints_rad: [[-1.5, 1.5, 0.1], [-1.2, 1.4, 0.2]],
               duration_s: 1.0, hold_s: 0.5, designs: [pole_placement, gravity_compensated]}
  workspace: {cells: [2, 2], q1_offsets_rad: [-0.3, 0.3], q2_offsets_rad: [-0.3, 0.3],
              designs: [pole_placement, gravity_compensated]}
  drivetrain_experiment: {designs: [pole_placement], sweep_designs: [pole_placement], coulomb_sweep_Nm: [0.1],
                          remedies: [{friction_compensation: {}, encoders: both}],
                          backlash_sweep_rad: [0.001], stiffness_sweep_Nm_per_rad: [10000.0],
                          current_limit_sweep_A: [3.0], simulation: {t_final: 2.0}}
  identification: {duration_s: 6.0, seed: 3, candidates: 10}

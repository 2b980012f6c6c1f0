# arm_drake default scenario, written out: the report's Eq14 and its experiments.
# Units: metres, kilograms, kg m^2, radians, newton metres, m/s^2, seconds.
# A configuration file only needs the keys it changes.
arm:
  link_lengths: [0.5, 0.5, 0.5]            # a_i [m]
  com_distances: [0.25, 0.25, 0.25]        # l_i, joint i to centre of mass of link i [m]
  link_masses: [0.5, 0.5, 0.5]             # m_l,i [kg]
  # I_l,i about the link's centre of mass, about the joint axis: m a^2 / 12 [kg m^2]
  link_inertias: [0.010416666666666666, 0.010416666666666666, 0.010416666666666666]
  motor_masses: [0.5, 0.5, 0.5]            # m_m,i, point mass at joint i [kg]
  rotor_inertias: [5.0e-5, 5.0e-5, 5.0e-5] # I_m,i = m_m r^2 with r = 0.01 m [kg m^2]
  gear_ratios: [100.0, 100.0, 100.0]       # k_r,i [-]
  gravity: 9.81                            # magnitude of g along -y of the arm plane [m/s^2]
  rotor_model: full                        # full (report's J_OM) | reflected (Drake diagonal only)
  effort_limits: null                      # joint torque limits [N m] (URDF <limit effort>, a Saturation); null: none
  drivetrain:                              # the nonlinear arm's gearbox and motors (all off: the report's ideal arm)
    viscous_friction_Nm_s_per_rad: [0.0, 0.0, 0.0]  # -b w on the motor side of the gear [N m s/rad]
    coulomb_friction_Nm: [0.0, 0.0, 0.0]            # -F_c tanh(w / w_s) [N m]
    stiction_velocity_rad_per_s: [0.001, 0.001, 0.001] # w_s, the regularization's width [rad/s]
    backlash_rad: [0.0, 0.0, 0.0]                   # total play motor-link [rad]; needs a joint stiffness
    joint_stiffness_Nm_per_rad: null                # null: rigid; else motor and link coupled by a spring [N m/rad]
    motor: null                                     # null: ideal torques; else {torque_constant_Nm_per_A, resistance_ohm, voltage_limit_V, current_limit_A}
operating_point:
  q: [-1.5707963267948966, 1.5707963267948966, 0.0]  # theta_1..3 [rad]; -pi/2, pi/2, 0
  tau: [0.0, 0.0, 0.0]                                 # joint torques [N m]
design:
  controller: !PolePlacement               # or !Lqr {Q, R}, !Decoupling {alpha}, !Integral {alpha, integrator_poles}
    alpha: [5.0, 7.5, 7.3]                 # poles -alpha_k +- j w_k [1/s] (Eq19's printed best)
    allow_unstable: false                  # accept poles with Re > 0
  observer: !Luenberger                    # poles at factor x the controller poles; or !Kalman {} (W, V from noise)
    factor: 5.0
  estimation_error: [0.05, 0.05, 0.05, 0.0, 0.0, 0.0]  # x_hat(0) - x(0) of the Fig5 variant [rad, rad/s]
  friction_compensation: null              # or {viscous_Nm_s_per_rad, coulomb_Nm | identification: FILE,
                                           #     sign_width_rad_per_s, scale, velocity: measured|reference|blend}
  disturbance_observer: null               # or {bandwidth_hz: 2.0, state_factor: 5.0}: the law cancels d_hat
search:
  alpha1: [3.0, 5.0, 0.1]                  # [start, stop, step] [1/s], MATLAB's 3:0.1:5
  alpha2: [6.0, 8.0, 0.1]
  alpha3: [6.0, 8.0, 0.1]
  max_overshoot_pct: 5.0                   # spec [%]
  max_settling_time_s: 3.0                 # spec, 2 % band [s]
  max_final_error_pct: 2.0                 # settled farther than this % of the step off: "settled off target"
  placement: robust                        # robust (Tits-Yang, the report's) | decoupling (one pair per joint)
simulation:
  t_final: 6.0                             # per step response [s]
  log_period: 0.001                        # sample period of recorded trajectories [s]
  nonlinear_step: 0.05                     # reference step on the nonlinear arm [rad]
  divergence_bound: 1000.0                 # stop a run once |x - x0| exceeds this [rad, rad/s]
  simulator:                               # Drake's SimulatorConfig
    integration_scheme: runge_kutta5
    accuracy: 1.0e-9
    max_step_size: 0.1
    use_error_control: true
    start_time: 0.0
    target_realtime_rate: 0.0
    publish_every_time_step: false
disturbance:                               # the disturbance experiment's joint torque
  shape: step                              # step | pulse | sine
  joint: 1                                 # 1, 2 or 3
  torque_Nm: 1.0                           # size, or the sine's amplitude [N m]
  start_s: 0.5                             # [s]
  duration_s: 0.5                          # pulse length [s]
  frequency_hz: 1.0                        # sine frequency [Hz]
noise:                                     # the Kalman experiment's noise (Drake RandomSource, zero-order hold)
  measurement_intensity: [1.0e-9, 1.0e-9, 1.0e-9]  # on y [rad^2 s]; 1 mrad std at 1 ms
  process_intensity: [1.0e-4, 1.0e-4, 1.0e-4]      # on the joint torques [N^2 m^2 s]; 0.32 N m std at 1 ms
  sample_period_s: 0.001                   # hold period dt [s]
  seed: 1                                  # Drake RandomGenerator seed
  simulator:                               # the noise runs' integrator (restarted every sample period)
    integration_scheme: runge_kutta3
    accuracy: 1.0e-6
    max_step_size: 0.1
    use_error_control: true
    start_time: 0.0
    target_realtime_rate: 0.0
    publish_every_time_step: false
robustness:                                # arm-drake robustness: Monte Carlo over parameter errors
  samples: 64                              # perturbed arms
  seed: 0                                  # sample k is drawn from (seed, k) alone
  uncertainty:                             # relative spreads per parameter (0.1 = 10 %), per joint
    link_masses: 0.1
    motor_masses: 0.1
    link_lengths: 0.0                      # a change rebuilds the plant (the others are Context parameters)
    com_distances: 0.1
    link_inertias: 0.1
    rotor_inertias: 0.2
    gear_ratios: 0.0
    viscous_friction_Nm_s_per_rad: 0.0     # of arm.drivetrain: each needs the arm to have that effect
    coulomb_friction_Nm: 0.0
    backlash_rad: 0.0
    distribution: uniform                  # uniform: 1 + s U(-1, 1); normal: 1 + s N(0, 1); truncated to physical
  designs: [pole_placement]                # of pole_placement, lqr, decoupling, integral (designed on the nominal arm)
  disturbance: false                       # also run the scenario's disturbance on each sample
  block: 8                                 # samples per unit of parallel work and per results file
  simulation:                              # the sweep's runs (see benchmarks/robustness.py for the error)
    t_final: 4.0
    log_period: 0.002
    nonlinear_step: 0.05
    divergence_bound: 1000.0
    simulator:
      integration_scheme: runge_kutta5
      accuracy: 1.0e-7
      max_step_size: 0.1
      use_error_control: true
      start_time: 0.0
      target_realtime_rate: 0.0
      publish_every_time_step: false
implementation:                            # the controller as it runs on a processor (null period: continuous)
  sample_period_s: null                    # [s]; a period makes the design a sampled controller
  delay_samples: 0                         # whole samples between measurement and torque
  encoder_counts_per_rev: null             # motor-shaft encoder resolution; null: exact angles
  velocity_source: ideal                   # ideal | difference (of encoder angles) | observer (discrete)
  velocity_filter_hz: null                 # first-order filter on differenced velocities [Hz]; null: none
  gain: emulation                          # emulation (the continuous K) | discrete (designed on the ZOH model)
  encoders: motor                          # motor | link | both (link angle, motor velocity); elastic joints
digital:                                   # arm-drake experiment digital
  sample_rates_hz: [5.0, 10.0, 20.0, 50.0, 200.0, 1000.0, 5000.0]
  velocity_sources: [ideal, difference, observer]
  designs: [pole_placement, lqr]           # affine state-feedback kinds
  gain: emulation
  coarse_rate_hz: 1000.0                   # the run with delay and encoders
  coarse_delay_samples: 1
  coarse_encoder_counts_per_rev: 512
trajectory:                                # arm-drake experiment tracking: a large motion, rest to rest
  waypoints_rad: [[-1.5707963267948966, 1.5707963267948966, 0.0], [-0.4, 1.2, -0.6]]  # joint angles [rad]
  end_effector_targets_m: null             # or tool poses [x m, y m, phi rad] (inverse kinematics)
  elbow: down                              # down (q2 >= 0) | up: the inverse kinematics' branch
  duration_s: 2.0                          # per segment [s]
  profile: quintic                         # minimum jerk
  hold_s: 1.0                              # after the last waypoint [s]
  designs: [pole_placement, gravity_compensated, computed_torque, gain_scheduled, time_varying_lqr]
workspace:                                 # arm-drake experiment workspace: moves from the design pose
  q1_offsets_rad: [-1.5, 1.5]              # targets' range about operating_point.q [rad]
  q2_offsets_rad: [-1.5, 1.5]
  cells: [8, 8]                            # targets over q1, q2 (q3 held)
  max_final_error_pct: 2.0                 # the end within this % of the cell's largest move
  designs: [pole_placement, gravity_compensated, computed_torque, gain_scheduled]
  block: 8                                 # cells per unit of parallel work
  simulation:                              # each move's run
    t_final: 4.0
    log_period: 0.002
    nonlinear_step: 0.05
    divergence_bound: 1000.0
    simulator:
      integration_scheme: runge_kutta5
      accuracy: 1.0e-7
      max_step_size: 0.1
      use_error_control: true
      start_time: 0.0
      target_realtime_rate: 0.0
      publish_every_time_step: false
drivetrain_experiment:                     # arm-drake experiment drivetrain: one case per effect, then all
  viscous_friction_Nm_s_per_rad: 0.2       # friction case, every joint [N m s/rad]
  coulomb_friction_Nm: 0.5                 # a few % of the 7.4 N m holding joint 1 [N m]
  stiction_velocity_rad_per_s: 0.001       # the regularization's width [rad/s]
  backlash_rad: 0.0087                     # 0.5 deg: a low-cost planetary gearhead's play
  mesh_stiffness_Nm_per_rad: 20000.0       # the backlash case's mesh beyond the play
  joint_stiffness_Nm_per_rad: 5000.0       # elasticity case: a size-14..17 harmonic drive's order
  motor:                                   # motor-limits case: a 150 W brushed DC motor at 24 V
    torque_constant_Nm_per_A: [0.0302, 0.0302, 0.0302]
    resistance_ohm: [0.299, 0.299, 0.299]
    voltage_limit_V: [24.0, 24.0, 24.0]
    current_limit_A: [6.0, 6.0, 6.0]
  designs: null                            # each case's designs; null: every registered kind
  remedies:                                # designs with remedies, each run on every case
    - {kind: pole_placement, friction_compensation: {}}
    - {kind: pole_placement, disturbance_observer: {}}
    - {kind: pole_placement, encoders: both}
    - {kind: pole_placement, encoders: both, friction_compensation: {}}
    - {kind: integral, friction_compensation: {}}
    - {kind: integral, disturbance_observer: {}}
    - {kind: integral, encoders: both}
    - {kind: integral, encoders: both, friction_compensation: {}}
    - {kind: pole_placement, encoders: link, disturbance_observer: {}}
    - {kind: pole_placement, encoders: both, friction_compensation: {}, disturbance_observer: {}}
    - {kind: pole_placement, encoders: both, design_model: drivetrain}  # on the elastic arm's 12 states
  sweep_designs: [pole_placement, integral]  # each sweep's (they run the cases too)
  coulomb_sweep_Nm: [0.01, 0.03, 0.1, 0.3, 1.0]
  backlash_sweep_rad: [0.0002, 0.0005, 0.001, 0.002, 0.005, 0.01]
  stiffness_sweep_Nm_per_rad: [50000.0, 20000.0, 10000.0, 5000.0, 2000.0, 1000.0]
  current_limit_sweep_A: [6.0, 3.0, 1.5]
  friction_scale_sweep: [0.5, 0.8, 1.25, 2.0]  # a friction compensation's model scaled: a wrong model's cost
  max_final_error_pct: 2.0                 # a pair also ends within this % of its step
  limit_cycle_amplitude_rad: 1.0e-4        # the smallest persisting oscillation called a limit cycle
  simulation:                              # each run
    t_final: 6.0
    log_period: 0.002
    nonlinear_step: 0.05
    divergence_bound: 1000.0
    simulator:
      integration_scheme: runge_kutta5
      accuracy: 1.0e-7
      max_step_size: 0.1
      use_error_control: true
      start_time: 0.0
      target_realtime_rate: 0.0
      publish_every_time_step: false
identification:                            # arm-drake excite (the log) and identify (the fit)
  duration_s: 20.0                         # the log's length [s]
  sample_period_s: 0.002                   # [s]
  base_frequency_hz: 0.1                   # f0 of the Fourier series about operating_point.q [Hz]
  harmonics: 5                             # terms per joint
  amplitude_rad: [0.8, 0.8, 0.8]           # each joint's largest excursion [rad]
  candidates: 50                           # random coefficient sets; the best-conditioned regressor runs
  design: computed_torque                  # the controller that tracks the motion
  measurement_noise_std_rad: 1.0e-5        # on each logged angle (0: none); velocities get its difference
  torque_noise_std_Nm: 0.01                # on each logged torque (0: none)
  seed: 0
  filter_window_s: 0.1                     # identify's Savitzky-Golay window (cubic, zero phase) [s]
  validation_fraction: 0.25                # the log's last part, held out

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

# arm_drake default configuration: the report's Eq14 values.
# Units: metres, kilograms, kg m^2, radians, newton metres, m/s^2.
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
operating_point:
  q: [-1.5707963267948966, 1.5707963267948966, 0.0]  # theta_1..3 [rad]; -pi/2, pi/2, 0
  tau: [0.0, 0.0, 0.0]                                 # joint torques [N m]

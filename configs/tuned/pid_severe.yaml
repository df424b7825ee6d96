# pid for sensing_severe: pid_gains_for_bandwidth(4, 13, 2) (position 4, roll/pitch 13,
# yaw 2 rad/s), the lowest median RMSE of a bandwidth grid flown on sensing_severe, 20 seeds
# (w/a 1/4, 1.5/6, 2/8, 3/10, 3/12, 4/12, 5/12, 4/15, 4.5/12, 4/13, 3.5/13; the law had 16
# designs on the same scenario, docs/derivation.md). Every baseline of docs/results.md
# fails sensing_severe 20/20 at its own gains. Fly with --controller pid.
vehicle:
  name: paper_quad
  mass_kg: 4.9
  inertia_kg_m2:
  - [0.0216, 0.0, 0.0]
  - [0.0, 0.0216, 0.0]
  - [0.0, 0.0, 0.0432]
  rotor_inertia_kg_m2: 3.357e-05
  thrust_coefficient: 2.98e-05
  drag_coefficient: 1.14e-07
  arm_length_m: 0.45
  rotors:
  - position_m: [0.45, 0.0, 0.0]
    spin: 1
  - position_m: [0.0, -0.45, 0.0]
    spin: -1
  - position_m: [-0.45, 0.0, 0.0]
    spin: 1
  - position_m: [0.0, 0.45, 0.0]
    spin: -1
  omega_min_rad_s: 0.0
  omega_max_rad_s: 900.0
  motor_time_constant_s: 0.0
  gravity_m_s2: 9.81
controller:
  rate_hz: 250.0
  motor_sta:
    k1_rotation: [30.0, 30.0, 4.0]
    k2_rotation: [20.0, 20.0, 3.0]
    alpha_rotation: [20.0, 20.0, 2.0]
    boundary_layer_rotation: [0.1, 0.1, 0.1]
    k1_translation: [5.0, 5.0, 4.0]
    k2_translation: [2.0, 2.0, 14.0]
    alpha_translation: [2.0, 2.0, 20.0]
    boundary_layer_translation: [0.033, 0.033, 0.2]
    position_filter_rad_s: 2.0
    twisting: super
    linear:
      k_rotation: [63.2, 63.2, 9.49]
      ki_rotation: [200.0, 200.0, 20.0]
      k_translation: [11.0, 11.0, 31.3]
      ki_translation: [60.6, 60.6, 100.0]
    estimator: {enabled: true, order: 1, gamma1: 1.0, gamma2: 0.02, alpha1: 2.0, alpha2: 0.001}
  se3:
    kx: [115.5, 115.5, 224.92]
    kv: [16.0, 16.0, 35.3]
    ki: [302.5, 302.5, 398.88]
    kr: [1797.0, 1797.0, 25.2]
    kw: [89.9, 89.9, 10.3]
  pid:
    position_p: [1.333333, 1.333333, 1.333333]
    velocity_p: [9.0, 9.0, 9.0]
    velocity_i: [12.0, 12.0, 12.0]
    velocity_d: [0.0, 0.0, 0.0]
    velocity_i_limit_m_s2: 5.0
    velocity_d_cutoff_hz: 5.0
    tilt_max_rad: 0.785
    attitude_p: [6.5, 6.5, 1.0]
    rate_p: [26.0, 26.0, 4.0]
    rate_i: [0.0, 0.0, 0.0]
    rate_d: [0.0, 0.0, 0.0]
    rate_i_limit_rad_s2: 20.0
    rate_d_cutoff_hz: 30.0
autopilot:
  attitude_lead: true
  attitude_gain: [20.0, 20.0, 3.0]
  hover_correction: false

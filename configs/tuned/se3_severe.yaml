# se3 for sensing_severe: se3_gains_for_bandwidth(3, 12, 2) (position 3, roll/pitch 12,
# yaw 2 rad/s), the lowest median RMSE of a bandwidth grid flown on sensing_severe, 20 seeds
# (w/a 1.5/6, 2/8, 2.5/10, 3/10, 3/12, 3.5/12, 3/14, 2.5/12, 3/11; the law had 16 designs
# on the same scenario, docs/derivation.md). Every baseline of
# docs/results.md fails sensing_severe 20/20 at its own gains. Fly with --controller se3.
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
    kx: [27.0, 27.0, 27.0]
    kv: [9.0, 9.0, 9.0]
    ki: [27.0, 27.0, 27.0]
    integral_limit_m_s2: 5.0
    kr: [144.0, 144.0, 4.0]
    kw: [24.0, 24.0, 4.0]
    rate_feedforward: true
  pid:
    position_p: [3.221825, 3.221825, 2.415347]
    velocity_p: [13.278175, 13.278175, 33.244922]
    velocity_i: [42.779961, 42.779961, 80.298029]
    attitude_p: [19.988877, 19.988877, 2.446602]
    rate_p: [89.9, 89.9, 10.3]
autopilot:
  attitude_lead: true
  attitude_gain: [20.0, 20.0, 3.0]
  hover_correction: false

# The quadrotor of the paper's Table 1 (sec. 5), SI units, body frame FLU (x forward,
# y left, z up). "+" layout as in the paper's allocation matrix: rotor 1 front, 2 right,
# 3 back, 4 left; rotors 1 and 3 spin counter-clockwise seen from above (spin +1), whose
# drag torque on the body is -c w^2 about z, matching the sign (-1)^i of eq. (45).
vehicle:
  name: paper_quad
  mass_kg: 4.9
  inertia_kg_m2:
    - [21.6e-3, 0.0, 0.0]
    - [0.0, 21.6e-3, 0.0]
    - [0.0, 0.0, 43.2e-3]
  rotor_inertia_kg_m2: 3.357e-5
  thrust_coefficient: 2.98e-5     # b [N s^2]
  drag_coefficient: 1.14e-7       # c [N m s^2]
  arm_length_m: 0.45              # d [m]
  rotors:
    - {position_m: [0.45, 0.0, 0.0], spin: 1}
    - {position_m: [0.0, -0.45, 0.0], spin: -1}
    - {position_m: [-0.45, 0.0, 0.0], spin: 1}
    - {position_m: [0.0, 0.45, 0.0], spin: -1}
  # The paper gives no speed limit. Hover is w_h = sqrt(m g / (4 b)) = 635.1 rad/s;
  # 900 rad/s gives a thrust-to-weight ratio of 2.01 (1.54 after the +30 % mass event),
  # typical of a camera-carrying multicopter of this size.
  omega_min_rad_s: 0.0
  omega_max_rad_s: 900.0
  motor_time_constant_s: 0.0      # ideal motors, as in the paper
  gravity_m_s2: 9.81

controller:
  rate_hz: 250.0
  motor_sta:
    k1_rotation: [8.0, 8.0, 4.0]
    k1_translation: [3.0, 3.0, 3.0]
    k2_rotation: 2.0
    k2_translation: 2.0
    alpha_rotation: 1.0
    alpha_translation: 1.0
    estimator:
      enabled: true
      order: 1
      gamma1: 1.0
      gamma2: 1.0
      alpha1: 5.0
      alpha2: 0.01
  # Baselines (docs/results.md): gains normalised by mass / inertia, chosen for the same
  # closed-loop bandwidth as motor_sta. SE(3): triple translational pole at -5 rad/s
  # (kv = 3w, kx = 3w^2, ki = w^3), double roll/pitch pole at -20 rad/s (kw = 2a, kr = a^2),
  # double yaw pole at -3 rad/s (the rotors' reaction torque makes yaw faster than it looks).
  se3:
    kx: [75.0, 75.0, 75.0]
    kv: [15.0, 15.0, 15.0]
    ki: [125.0, 125.0, 125.0]
    kr: [400.0, 400.0, 9.0]
    kw: [40.0, 40.0, 6.0]
  # PX4-style cascade: double translational pole at -5 rad/s and the integrator pole at
  # -1.25 rad/s (the fastest real one the cascade allows), attitude poles as SE(3).
  pid:
    position_p: [1.6666666666666667, 1.6666666666666667, 1.6666666666666667]
    velocity_p: [11.25, 11.25, 11.25]
    velocity_i: [18.75, 18.75, 18.75]
    attitude_p: [10.0, 10.0, 1.5]
    rate_p: [40.0, 40.0, 6.0]

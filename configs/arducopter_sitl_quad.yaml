# ArduCopter SITL's "+" quad (--model quad), ../shared/firmware/arducopter-sitl/README.md:
# 3.0 kg, Ixx = Iyy = 0.02296875, Izz = 0.0459375 kg m^2 (SIM_Frame::init), motors 0.35 m
# from the centre, 18.859 N each at full command (b = 1.8859e-5 N s^2 at 1000 rad/s),
# yaw torque 0.05 * 0.35 * thrust (c = 0.0175 b), no motor lag. Body FLU. Frame "+":
# motor 1 right CCW, 2 left CCW, 3 front CW, 4 back CW (spin +1 = CCW seen from above).
#
# Gains: ArduCopter's attitude loop follows SET_ATTITUDE_TARGET through its input shaping
# (ATC_INPUT_TC 0.15 s) with a 0.112 s dead time and a 0.21 s lag (`mcopter-offboard
# identify`, docs/firmware.md), so the horizontal poles are at -1.5 rad/s (k1 = 1.5,
# k2 / sqrt(phi) = 3, alpha / phi = 2.25) and the acceleration feed-forward is taken the
# identified 0.322 s ahead; vertical poles -3 rad/s.
vehicle:
  name: arducopter_sitl_quad
  mass_kg: 3.0
  inertia_kg_m2:
    - [0.02296875, 0.0, 0.0]
    - [0.0, 0.02296875, 0.0]
    - [0.0, 0.0, 0.0459375]
  rotor_inertia_kg_m2: 0.0
  thrust_coefficient: 1.8859e-5
  drag_coefficient: 3.3e-7
  arm_length_m: 0.35
  rotors:
    - {position_m: [0.0, -0.35, 0.0], spin: 1}
    - {position_m: [0.0, 0.35, 0.0], spin: 1}
    - {position_m: [0.35, 0.0, 0.0], spin: -1}
    - {position_m: [-0.35, 0.0, 0.0], spin: -1}
  omega_min_rad_s: 0.0
  omega_max_rad_s: 1000.0
  motor_time_constant_s: 0.0
  gravity_m_s2: 9.80665
controller:
  rate_hz: 250.0
  motor_sta:
    k1_rotation: [30.0, 30.0, 4.0]
    k2_rotation: [20.0, 20.0, 3.0]
    alpha_rotation: [20.0, 20.0, 2.0]
    boundary_layer_rotation: [0.1, 0.1, 0.1]
    k1_translation: [1.5, 1.5, 3.0]
    k2_translation: [0.949, 0.949, 2.683]
    alpha_translation: [0.225, 0.225, 1.8]
    boundary_layer_translation: [0.1, 0.1, 0.2]
    position_filter_rad_s: 0.0
    max_tilt_deg: 30.0              # R_d's tilt bound, inside the mission's 45 deg limit
    twisting: super
    linear:
      k_rotation: [63.2, 63.2, 9.49]
      ki_rotation: [200.0, 200.0, 20.0]
      k_translation: [3.0, 3.0, 6.0]
      ki_translation: [2.25, 2.25, 9.0]
    estimator:
      enabled: true
      order: 1
      gamma1: 1.0
      gamma2: 0.02
      alpha1: 2.0
      alpha2: 0.001
# The autopilot closes its own attitude loop (attitude / rates outputs of fly).
autopilot:
  attitude_time_constant_s: 0.322

# PX4 SITL's SIH quad X (airframe 10040 sihsim_quadx), ../shared/firmware/px4-sih/README.md:
# SIH_MASS 1.0 kg, SIH_IXX/IYY/IZZ 0.025/0.025/0.030 kg m^2, rotors at (+-0.2, +-0.2) m FRD,
# SIH_T_MAX 5 N and SIH_Q_MAX 0.1 N m per rotor at full command (linear in the command:
# here b = 5e-6 N s^2 and omega_max = 1000 rad/s give the same 5 N), SIH_T_TAU 0.05 s.
# Body FLU (y = -FRD y). Rotors in PX4's quad X order: 0 front right CCW, 1 back left CCW,
# 2 front left CW, 3 back right CW (spin +1 = CCW seen from above).
#
# Gains: the law's translational block designed for PX4's attitude loop, which follows an
# attitude setpoint with a 0.112 s dead time and a 0.14 s lag on SIH (`mcopter-offboard
# identify` on a flight of configs/missions/identify.yaml, docs/firmware.md): poles -3 rad/s
# per axis (k1 = 3, and k2 / sqrt(phi) = 6, alpha / phi = 9 inside the boundary layer),
# below the attitude loop's bandwidth; the acceleration feed-forward is taken the identified
# 0.252 s ahead (0.1 s: one run of three with a 44 deg tilt and one tracking fault). The position filter is off: EKF2 publishes a filtered position at 125 Hz. The
# rotational gains only matter for the actuator outputs, which PX4 >= 1.14 does not take.
vehicle:
  name: px4_sih_quadx
  mass_kg: 1.0
  inertia_kg_m2:
    - [0.025, 0.0, 0.0]
    - [0.0, 0.025, 0.0]
    - [0.0, 0.0, 0.030]
  rotor_inertia_kg_m2: 0.0
  thrust_coefficient: 5.0e-6
  drag_coefficient: 1.0e-7
  arm_length_m: 0.2828
  rotors:
    - {position_m: [0.2, -0.2, 0.0], spin: 1}
    - {position_m: [-0.2, 0.2, 0.0], spin: 1}
    - {position_m: [0.2, 0.2, 0.0], spin: -1}
    - {position_m: [-0.2, -0.2, 0.0], spin: -1}
  omega_min_rad_s: 0.0
  omega_max_rad_s: 1000.0
  motor_time_constant_s: 0.05
  gravity_m_s2: 9.80665
controller:
  rate_hz: 250.0
  motor_sta:
    k1_rotation: [30.0, 30.0, 4.0]
    k2_rotation: [20.0, 20.0, 3.0]
    alpha_rotation: [20.0, 20.0, 2.0]
    boundary_layer_rotation: [0.1, 0.1, 0.1]
    k1_translation: [3.0, 3.0, 3.0]
    k2_translation: [1.897, 1.897, 2.683]
    alpha_translation: [0.9, 0.9, 1.8]
    boundary_layer_translation: [0.1, 0.1, 0.2]
    position_filter_rad_s: 0.0
    max_tilt_deg: 30.0              # R_d's tilt bound, inside the mission's 45 deg limit
    twisting: super
    linear:
      k_rotation: [63.2, 63.2, 9.49]
      ki_rotation: [200.0, 200.0, 20.0]
      k_translation: [6.0, 6.0, 6.0]
      ki_translation: [9.0, 9.0, 9.0]
    estimator:
      enabled: true
      order: 1
      gamma1: 1.0
      gamma2: 0.02
      alpha1: 2.0
      alpha2: 0.001
# The autopilot closes its own attitude loop (attitude / rates outputs of fly).
autopilot:
  attitude_time_constant_s: 0.252

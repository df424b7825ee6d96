# Sensing family (mild): what an autopilot's estimator hands a companion computer, on the
# paper's square (issue 13): a good estimator on a fast link (EKF2 / EKF3 with RTK or motion
# capture). Each error per axis is white + first-order Gauss-Markov (tau in *_markov_tau_s)
# + a bias drawn per flight (*_bias_sigma_*), see mcopter_sim/sensors.py. Total 1-sigma per
# axis: position 3.6 mm, velocity 0.71 cm/s, attitude 0.07 deg, rates 0.005 rad/s; latency 5
# / 5 ms, motor lag 20 ms. The family: sensing_mild, sensing_moderate, sensing_severe;
# configs/spreads/sensing.yaml draws across the same ranges around sensing_moderate. World
# ENU, SI units.
name: sensing_mild
description: >-
  paper_square with motor lag 20 ms; position+velocity 50 Hz, latency 5 ms, jitter 1 ms, 0
  % dropped; attitude+rates 250 Hz, latency 5 ms, jitter 0.5 ms, 0 % dropped; total
  1-sigma position 3.6 mm, velocity 0.71 cm/s, attitude 0.07 deg, rates 0.005 rad/s (white
  + Gauss-Markov + per-flight bias).
duration_s: 20.0
physics_rate_hz: 1000.0
controller_rate_hz: 250.0
initial:
  position_m: [0.0, 0.0, 1.0]
  yaw_rad: 0.0
  on_ground: false
trajectory:
  kind: waypoints
  points_m:
    - [0.0, 0.0, 1.0]
    - [1.0, 0.0, 1.0]
    - [1.0, 1.0, 1.0]
    - [0.0, 1.0, 1.0]
    - [0.0, 0.0, 1.0]
  segment_time_s: 4.0
  mode: smooth
  yaw_rad: 0.0
disturbances:
  acceleration_enu:
    sinusoids:
      - {amplitude_m_s2: [0.5, 0.0, 0.0], frequency_hz: 0.25}
      - {amplitude_m_s2: [0.0, 0.5, 0.0], frequency_hz: 0.2, phase_rad: 1.5707963267948966}
      - {amplitude_m_s2: [0.0, 0.0, 0.3], frequency_hz: 0.5}
    steps:
      - {t_s: 6.0, amplitude_m_s2: [0.5, 0.0, 0.0]}
events:
  - {t_s: 10.0, mass_scale: 1.3, inertia_scale: 1.3}
motor_time_constant_s: 0.02
sensors:
  position:
    rate_hz: 50.0
    latency_s: 0.005
    jitter_s: 0.001
    drop_fraction: 0.0
    position_sigma_m: 0.002
    position_markov_sigma_m: 0.003
    position_markov_tau_s: 2.0
    velocity_sigma_m_s: 0.005
    velocity_markov_sigma_m_s: 0.005
    velocity_markov_tau_s: 0.5
  attitude:
    rate_hz: 250.0
    latency_s: 0.005
    jitter_s: 0.0005
    drop_fraction: 0.0
    attitude_sigma_deg: 0.05
    attitude_markov_sigma_deg: 0.05
    attitude_markov_tau_s: 1.0
    rate_sigma_rad_s: 0.005
    rate_bias_sigma_rad_s: 0.002

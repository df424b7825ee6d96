# Sensing family (severe): what an autopilot's estimator hands a companion computer, on the
# paper's square (issue 13): the far end of the ranges: a loaded link and a poor estimate.
# Each error per axis is white + first-order Gauss-Markov (tau in *_markov_tau_s) + a bias
# drawn per flight (*_bias_sigma_*), see mcopter_sim/sensors.py. Total 1-sigma per axis:
# position 19.3 mm, velocity 5.00 cm/s, attitude 0.47 deg, rates 0.050 rad/s; latency 20 /
# 20 ms, motor lag 50 ms. The family: sensing_mild, sensing_moderate, sensing_severe;
# configs/spreads/sensing.yaml draws across the same ranges around sensing_moderate. World
# ENU, SI units.
name: sensing_severe
description: >-
  paper_square with motor lag 50 ms; position+velocity 30 Hz, latency 20 ms, jitter 5 ms,
  10 % dropped; attitude+rates 100 Hz, latency 20 ms, jitter 2 ms, 5 % dropped; total
  1-sigma position 19.3 mm, velocity 5.00 cm/s, attitude 0.47 deg, rates 0.050 rad/s
  (white + Gauss-Markov + per-flight bias).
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
motor_time_constant_s: 0.05
sensors:
  position:
    rate_hz: 30.0
    latency_s: 0.02
    jitter_s: 0.005
    drop_fraction: 0.1
    position_sigma_m: 0.01
    position_markov_sigma_m: 0.015
    position_markov_tau_s: 2.0
    position_bias_sigma_m: 0.007
    velocity_sigma_m_s: 0.03
    velocity_markov_sigma_m_s: 0.04
    velocity_markov_tau_s: 0.5
  attitude:
    rate_hz: 100.0
    latency_s: 0.02
    jitter_s: 0.002
    drop_fraction: 0.05
    attitude_sigma_deg: 0.3
    attitude_markov_sigma_deg: 0.3
    attitude_markov_tau_s: 1.0
    attitude_bias_sigma_deg: 0.2
    rate_sigma_rad_s: 0.04
    rate_bias_sigma_rad_s: 0.03

# Sensing family (moderate): what an autopilot's estimator hands a companion computer, on
# the paper's square (issue 13): a typical GNSS-aided estimator on a telemetry-grade link.
# Each error per axis is white + first-order Gauss-Markov (tau in *_markov_tau_s) + a bias
# drawn per flight (*_bias_sigma_*), see mcopter_sim/sensors.py. Total 1-sigma per axis:
# position 9.1 mm, velocity 1.87 cm/s, attitude 0.23 deg, rates 0.022 rad/s; latency 10 / 10
# ms, motor lag 35 ms. The family: sensing_mild, sensing_moderate, sensing_severe;
# configs/spreads/sensing.yaml draws across the same ranges around sensing_moderate. World
# ENU, SI units.
name: sensing_moderate
description: >-
  paper_square with motor lag 35 ms; position+velocity 30 Hz, latency 10 ms, jitter 3 ms,
  2 % dropped; attitude+rates 200 Hz, latency 10 ms, jitter 1 ms, 2 % dropped; total
  1-sigma position 9.1 mm, velocity 1.87 cm/s, attitude 0.23 deg, rates 0.022 rad/s (white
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
motor_time_constant_s: 0.035
sensors:
  position:
    rate_hz: 30.0
    latency_s: 0.01
    jitter_s: 0.003
    drop_fraction: 0.02
    position_sigma_m: 0.005
    position_markov_sigma_m: 0.007
    position_markov_tau_s: 2.0
    position_bias_sigma_m: 0.003
    velocity_sigma_m_s: 0.01
    velocity_markov_sigma_m_s: 0.015
    velocity_markov_tau_s: 0.5
    velocity_bias_sigma_m_s: 0.005
  attitude:
    rate_hz: 200.0
    latency_s: 0.01
    jitter_s: 0.001
    drop_fraction: 0.02
    attitude_sigma_deg: 0.15
    attitude_markov_sigma_deg: 0.15
    attitude_markov_tau_s: 1.0
    attitude_bias_sigma_deg: 0.1
    rate_sigma_rad_s: 0.02
    rate_bias_sigma_rad_s: 0.01

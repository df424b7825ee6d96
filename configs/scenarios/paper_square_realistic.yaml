# The paper's square (configs/scenarios/paper_square.yaml: the paper's waypoints, interval
# and mass event, the project's quintic segments and disturbance profile) with what a real
# vehicle adds: first-order motor lag of 30 ms and the state delivered as PX4 streams it
# (position + velocity 30 Hz like LOCAL_POSITION_NED, attitude + rates 100 Hz like
# ATTITUDE), 5 ms latency, Gaussian noise (1 sigma: position 5 mm, attitude 0.2 deg, rates
# 0.01 rad/s). Controller at 250 Hz. World ENU, SI units.
name: paper_square_realistic
description: >-
  paper_square plus motor lag 30 ms, position+velocity 30 Hz, attitude+rates 100 Hz,
  latency 5 ms, noise position 5 mm, attitude 0.2 deg, rates 0.01 rad/s (1 sigma).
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
motor_time_constant_s: 0.030
sensors:
  position:
    rate_hz: 30.0
    latency_s: 0.005
    position_sigma_m: 0.005
    velocity_sigma_m_s: 0.0
  attitude:
    rate_hz: 100.0
    latency_s: 0.005
    attitude_sigma_deg: 0.2
    rate_sigma_rad_s: 0.01

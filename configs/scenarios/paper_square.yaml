# The paper's square (sec. 5: waypoints 4 s apart, +30 % mass and inertia at t = 10 s) with
# the project's quintic segments between the waypoints and the project's reading of its Fig.
# 3 disturbance (sinusoids + a step; the paper prints no formula): a 1 m square at 1 m
# height, world ENU (x east, y north, z up), SI units. Ideal motors and exact, instantaneous
# state, as in the paper. The flight starts airborne and hovering at the first waypoint
# (rotors at the hover speed), so the trajectory starts at rest at its own first point.
name: paper_square
description: >-
  Paper sec. 5 waypoints (0,0,1) (1,0,1) (1,1,1) (0,1,1) (0,0,1) m every 4 s; mass and
  inertia +30 % at t = 10 s; the project's quintic segments and its reading of the paper's
  Fig. 3 disturbance (no formula printed) as the aerodynamic acceleration a_x = 0.5 sin(2
  pi 0.25 t) + 0.5 [t >= 6], a_y = 0.5 cos(2 pi 0.2 t), a_z = 0.3 sin(2 pi 0.5 t) m/s^2.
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
motor_time_constant_s: 0.0

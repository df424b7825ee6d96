# Hold (0, 0, 1) m for 10 s: no disturbance, ideal motors, exact state. World ENU, SI units.
name: hover
description: Airborne hover at 1 m, undisturbed.
duration_s: 10.0
physics_rate_hz: 1000.0
controller_rate_hz: 250.0
initial:
  position_m: [0.0, 0.0, 1.0]
trajectory:
  kind: hover
  position_m: [0.0, 0.0, 1.0]

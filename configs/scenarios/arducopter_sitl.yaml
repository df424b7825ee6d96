# Where ArduCopter SITL's quad starts, for `mcopter-sim --firmware --personality ardupilot
# --config configs/arducopter_sitl_quad.yaml --scenario THIS`: on the ground at the origin,
# heading 353 deg (the launcher's `--home -35.363261,149.165230,584,353`,
# ../shared/firmware/arducopter-sitl/README.md), so ENU yaw pi/2 - 353 deg = 1.6930 rad
# (fly's logs on the SITL read 1.658 at t = 0, EKF3's heading). A mission whose yaw is 0
# turns the vehicle by 95 deg at lift-off: in the rates output that turn goes through
# ArduCopter's integrated attitude target (sim/autopilot/ardupilot_input.py).
# The trajectory is not flown (fly flies the mission).
name: arducopter_sitl
description: ArduCopter SITL's quad on the ground at start, heading 353 deg.
duration_s: 3600.0
physics_rate_hz: 400.0
controller_rate_hz: 200.0
initial:
  position_m: [0.0, 0.0, 0.0]
  yaw_rad: 1.6929693
  on_ground: true
trajectory:
  kind: hover
  position_m: [0.0, 0.0, 1.0]

# Where ArduCopter SITL's quad starts, for `mcopter-sim --firmware --personality ardupilot
# --config configs/arducopter_sitl_quad.yaml --scenario THIS`: on the ground at the origin,
# heading 353 deg (the launcher's `--home -35.363261,149.165230,584,353`,
# ../shared/firmware/arducopter-sitl/README.md), so ENU yaw pi/2 - 353 deg = 1.6930 rad
# (fly's logs on the SITL read 1.658 at t = 0, EKF3's heading). A mission whose yaw is 0
# turns the vehicle by 95 deg at lift-off: in the rates output that turn goes through
# ArduCopter's integrated attitude target (sim/autopilot/ardupilot_input.py).
# What the SITL adds beyond the vehicle file, measured on it (docs/firmware.md):
# - It makes 5.7 % more thrust and torque than configs/arducopter_sitl_quad.yaml's model for
#   a given output: fly's hover-thrust estimate reads 1.0572 on it (6 flights, paper square,
#   2026-12-18). ArduPilot multiplies every motor output (throttle, roll, pitch, yaw) by
#   get_compensation_gain() = 1 / air density ratio (libraries/AP_Motors/
#   AP_Motors_Thrust_Linearization.cpp; home 584 m AMSL, baro 30 C), while the SITL's
#   motors lose less than that to the thin air. The event at t = 0 scales mass and inertia
#   by 1 / 1.057 instead: the same accelerations as every output times 1.057.
# - Yaw damping: the rotors' momentum drag on the in-plane airflow that a body rate makes
#   at each rotor (libraries/SITL/SIM_Motor.cpp). Identified from the SITL's BIN logs (PIDY
#   output at 10 Hz against fly's 200 Hz yaw rate, 6 rates flights): yaw acceleration =
#   k u - d r with d = 1.63-1.78 1/s (R^2 0.82-0.90; 0.65-0.73 without d), so
#   k_ang_z = 1.72 / s * J_zz * 0.946 = 0.0748 N m s/rad. Roll and pitch are too fast for
#   10 Hz logs to identify; none is modelled there.
# - Horizontal drag: the SITL's true acceleration (BIN SIM2 velocity) minus its thrust's
#   (BIN SIM attitude) on the fast circle is purely against the velocity, 0.274 and
#   0.278 1/s times the speed at 1.09 and 1.23 m/s (rates, attitude): linear, the rotors'
#   momentum drag (SIM_Motor.cpp). k_lin = 0.276 / s * 3.0 kg * 0.946 = 0.78 N s/m in
#   body x and y.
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
disturbances:
  drag:
    linear_n_s_m: [0.78, 0.78, 0.0]
    angular_n_m_s_rad: [0.0, 0.0, 0.0748]
events:
  - {t_s: 0.0, mass_scale: 0.946, inertia_scale: 0.946}

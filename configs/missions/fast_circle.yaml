# A faster trajectory than the paper's square: a horizontal circle of 1 m radius about the
# take-off point's column at 1 m height, one lap in 5 s (1.26 m/s, centripetal 1.58 m/s^2,
# about 9 deg of tilt), entered over a 2 s ramp, then a vertical landing and disarm.
# Positions are in the vehicle's local frame, ENU (z up).
name: fast_circle
takeoff:
  climb_speed_m_s: 0.5      # 1 m in 2 s
  settle_s: 1.0
trajectory:
  kind: circle
  center_m: [0.0, 0.0, 1.0]
  radius_m: 1.0
  period_s: 5.0
  yaw_rad: 0.0
  ramp_s: 2.0
trajectory_duration_s: 17.0  # the 2 s ramp and 3 laps
land:
  descent_speed_m_s: 0.4
safety:
  geofence:
    min_m: [-2.5, -2.5, -1.0]
    max_m: [2.5, 2.5, 3.0]
  max_state_age_s: 0.1
  link_timeout_s: 1.5
  max_tilt_deg: 45.0
  max_rate_rad_s: 5.0
  max_thrust_fraction: 0.95
  hold_s: 2.0

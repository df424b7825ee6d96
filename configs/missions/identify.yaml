# Identification manoeuvre for `mcopter-offboard identify`: after the take-off, lateral
# steps of 0.6 m in 1.5 s each (peak tilt about 10 deg on a quadrotor) that swing roll and
# pitch both ways, then a vertical landing. Fly it with the attitude or rates output, then
#     mcopter-offboard identify LOG_DIR --write VEHICLE.yaml
name: identify
takeoff:
  climb_speed_m_s: 0.5
  settle_s: 1.0
trajectory:
  kind: waypoints
  points_m:
    - [0.0, 0.0, 1.0]
    - [0.6, 0.0, 1.0]
    - [0.0, 0.0, 1.0]
    - [0.0, 0.6, 1.0]
    - [0.0, 0.0, 1.0]
    - [0.6, 0.6, 1.0]
    - [0.0, 0.0, 1.0]
  segment_time_s: 1.5
  mode: smooth
  yaw_rad: 0.0
trajectory_duration_s: 11.0
land:
  descent_speed_m_s: 0.4
safety:
  geofence:
    min_m: [-2.0, -2.0, -1.0]
    max_m: [3.0, 3.0, 3.0]
  max_state_age_s: 0.1
  link_timeout_s: 1.5
  max_tilt_deg: 45.0
  max_rate_rad_s: 5.0
  max_thrust_fraction: 0.95
  hold_s: 2.0

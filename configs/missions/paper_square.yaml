# The paper's scenario (sec. 5) as a flight: waypoints (0,0,1), (1,0,1), (1,1,1), (0,1,1),
# (0,0,1) m, ENU (z up), 4 s apart, flown after a take-off from the ground below the first
# one, then a vertical landing and disarm. Positions are in the vehicle's local frame.
name: paper_square
takeoff:
  climb_speed_m_s: 0.5      # 1 m in 2 s
  settle_s: 1.0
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
trajectory_duration_s: 20.0  # 16 s of waypoints, then 4 s holding the last one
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

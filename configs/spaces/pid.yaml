# tune SPACE for the PX4-style cascade baseline (controller.pid of the vehicle YAML; gains
# normalised by mass / inertia). x and y share a value ([0,1]), z its own. Ranges: a decade
# or more around pid_realistic (baseline_gains.REALISTIC_PID_BANDWIDTH = position 8,
# roll/pitch 25, yaw 4 rad/s), which is the first trial (start).
controller: pid
parameters:
  controller.pid.position_p[0,1]: {low: 0.5, high: 10.0, log: true}   # [1/s]
  controller.pid.position_p[2]: {low: 0.5, high: 10.0, log: true}
  controller.pid.velocity_p[0,1]: {low: 2.0, high: 60.0, log: true}   # [1/s]
  controller.pid.velocity_p[2]: {low: 2.0, high: 60.0, log: true}
  controller.pid.velocity_i[0,1]: {low: 1.0, high: 300.0, log: true}  # [1/s^2]
  controller.pid.velocity_i[2]: {low: 1.0, high: 300.0, log: true}
  controller.pid.attitude_p[0,1]: {low: 2.0, high: 50.0, log: true}   # [1/s]
  controller.pid.attitude_p[2]: {low: 0.5, high: 10.0, log: true}
  controller.pid.rate_p[0,1]: {low: 10.0, high: 150.0, log: true}     # [1/s]
  controller.pid.rate_p[2]: {low: 2.0, high: 40.0, log: true}
start:  # pid_gains_for_bandwidth(8, 25, 4)
  controller.pid.position_p[0,1]: 2.666667
  controller.pid.position_p[2]: 2.666667
  controller.pid.velocity_p[0,1]: 18.0
  controller.pid.velocity_p[2]: 18.0
  controller.pid.velocity_i[0,1]: 48.0
  controller.pid.velocity_i[2]: 48.0
  controller.pid.attitude_p[0,1]: 12.5
  controller.pid.attitude_p[2]: 2.0
  controller.pid.rate_p[0,1]: 50.0
  controller.pid.rate_p[2]: 8.0

# tune SPACE for the SE(3) geometric baseline (controller.se3 of the vehicle YAML; gains
# normalised by mass / inertia, docs/results.md). x and y share a value ([0,1]), z its own.
# Ranges: a decade or more around se3_realistic (baseline_gains.REALISTIC_SE3_BANDWIDTH =
# position 5, roll/pitch 25, yaw 4 rad/s), which is the first trial (start).
controller: se3
parameters:
  controller.se3.kx[0,1]: {low: 5.0, high: 1000.0, log: true}     # [1/s^2]
  controller.se3.kx[2]: {low: 5.0, high: 1000.0, log: true}
  controller.se3.kv[0,1]: {low: 2.0, high: 60.0, log: true}       # [1/s]
  controller.se3.kv[2]: {low: 2.0, high: 60.0, log: true}
  controller.se3.ki[0,1]: {low: 1.0, high: 2000.0, log: true}     # [1/s^3]
  controller.se3.ki[2]: {low: 1.0, high: 2000.0, log: true}
  controller.se3.kr[0,1]: {low: 50.0, high: 5000.0, log: true}    # [1/s^2]
  controller.se3.kr[2]: {low: 2.0, high: 200.0, log: true}
  controller.se3.kw[0,1]: {low: 5.0, high: 150.0, log: true}      # [1/s]
  controller.se3.kw[2]: {low: 1.0, high: 40.0, log: true}
start:  # se3_gains_for_bandwidth(5, 25, 4)
  controller.se3.kx[0,1]: 75.0
  controller.se3.kx[2]: 75.0
  controller.se3.kv[0,1]: 15.0
  controller.se3.kv[2]: 15.0
  controller.se3.ki[0,1]: 125.0
  controller.se3.ki[2]: 125.0
  controller.se3.kr[0,1]: 625.0
  controller.se3.kr[2]: 16.0
  controller.se3.kw[0,1]: 50.0
  controller.se3.kw[2]: 8.0

# The random search behind configs/paper_quad_sensing.yaml (bench/sensing_design.py): the
# law designed for real sensing scored on sensing_moderate and on the family's ranges
# (configs/spreads/sensing.yaml) together. x and y share a value ([0,1]); [2] is z. Every
# range is sampled log-uniformly in this order (the script's draws depend on it); yaw, the
# rotational super-twisting and the estimator keep the file's values. Usable by `tune` too
# (its cost's default weights).
controller: motor_sta
parameters:
  controller.motor_sta.k1_rotation[0,1]: {low: 12.0, high: 25.0, log: true}          # [1/s]
  controller.motor_sta.sensing.horizon_rotation_s: {low: 0.018, high: 0.04, log: true}  # [s]
  controller.motor_sta.k1_translation[0,1]: {low: 3.5, high: 6.0, log: true}         # [1/s]
  controller.motor_sta.k2_translation[0,1]: {low: 1.4, high: 2.8, log: true}
  controller.motor_sta.alpha_translation[0,1]: {low: 1.0, high: 2.8, log: true}
  controller.motor_sta.boundary_layer_translation[0,1]: {low: 0.02, high: 0.06, log: true}  # [m/s]
  controller.motor_sta.sensing.predictor_velocity_rad_s: {low: 20.0, high: 120.0, log: true}
  controller.motor_sta.sensing.predictor_position_rad_s: {low: 2.0, high: 12.0, log: true}
  controller.motor_sta.k1_translation[2]: {low: 3.0, high: 6.0, log: true}
  controller.motor_sta.k2_translation[2]: {low: 8.0, high: 20.0, log: true}
  controller.motor_sta.alpha_translation[2]: {low: 10.0, high: 35.0, log: true}

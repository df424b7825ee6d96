# tune SPACE for the law designed for real sensing (configs/paper_quad_sensing.yaml:
# predictor, implicit rotational super-twisting), meant for sensing_moderate +
# configs/spreads/sensing.yaml (the family's ranges). x and y share a value ([0,1]); z and
# yaw keep the file's values. The rotational block is lowered against the motor lag and the
# delay (docs/derivation.md, "The rotational block against the motor lag and the delay"),
# the translational block with it. The cost weighs the rotor-command slew, the saturation and
# the error after the step as much as the RMSE (the issue's targets); configs/spaces/
# pid_sensing.yaml and se3_sensing.yaml give the baselines the same cost and budget.
controller: motor_sta
parameters:
  controller.motor_sta.k1_rotation[0,1]: {low: 3.0, high: 30.0, log: true}          # [1/s]
  controller.motor_sta.k2_rotation[0,1]: {low: 2.0, high: 30.0, log: true}
  controller.motor_sta.alpha_rotation[0,1]: {low: 1.0, high: 40.0, log: true}
  controller.motor_sta.sensing.horizon_rotation_s: {low: 0.01, high: 0.12, log: true}  # [s]
  controller.motor_sta.k1_translation[0,1]: {low: 0.8, high: 6.0, log: true}         # [1/s]
  controller.motor_sta.k2_translation[0,1]: {low: 0.2, high: 4.0, log: true}
  controller.motor_sta.alpha_translation[0,1]: {low: 0.1, high: 4.0, log: true}
  controller.motor_sta.boundary_layer_translation[0,1]: {low: 0.01, high: 0.3, log: true}
  controller.motor_sta.sensing.predictor_velocity_rad_s: {low: 4.0, high: 60.0, log: true}
  controller.motor_sta.sensing.predictor_position_rad_s: {low: 0.5, high: 10.0, log: true}
cost:
  max_error_weight: 1.0
  saturation_weight_mm: 2000.0
  slew_weight_mm_per_rad_s2: 0.01

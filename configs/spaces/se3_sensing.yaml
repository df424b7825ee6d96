# tune SPACE for the SE(3) baseline on the sensing family (sensing_moderate +
# configs/spreads/sensing.yaml): configs/spaces/se3.yaml's gains and ranges, the attitude
# gains reaching lower (the family's 50 ms motor lag and 20 ms latency), the cost and budget
# of configs/spaces/motor_sta_sensing.yaml. First trial: the model-error retune
# (configs/tuned/se3_model_error.yaml), the SE(3) gains that fly sensing_moderate.
controller: se3
parameters:
  controller.se3.kx[0,1]: {low: 2.0, high: 1000.0, log: true}     # [1/s^2]
  controller.se3.kx[2]: {low: 2.0, high: 1000.0, log: true}
  controller.se3.kv[0,1]: {low: 1.0, high: 60.0, log: true}       # [1/s]
  controller.se3.kv[2]: {low: 1.0, high: 60.0, log: true}
  controller.se3.ki[0,1]: {low: 0.5, high: 2000.0, log: true}     # [1/s^3]
  controller.se3.ki[2]: {low: 0.5, high: 2000.0, log: true}
  controller.se3.kr[0,1]: {low: 10.0, high: 5000.0, log: true}    # [1/s^2]
  controller.se3.kr[2]: {low: 1.0, high: 200.0, log: true}
  controller.se3.kw[0,1]: {low: 2.0, high: 150.0, log: true}      # [1/s]
  controller.se3.kw[2]: {low: 0.5, high: 40.0, log: true}
cost:  # the same cost as configs/spaces/motor_sta_sensing.yaml
  max_error_weight: 1.0
  saturation_weight_mm: 2000.0
  slew_weight_mm_per_rad_s2: 0.01
start:  # configs/tuned/se3_model_error.yaml
  controller.se3.kx[0,1]: 38.2031
  controller.se3.kx[2]: 40.4458
  controller.se3.kv[0,1]: 15.501
  controller.se3.kv[2]: 5.06025
  controller.se3.ki[0,1]: 2.78024
  controller.se3.ki[2]: 73.4583
  controller.se3.kr[0,1]: 374.859
  controller.se3.kr[2]: 18.9307
  controller.se3.kw[0,1]: 51.6078
  controller.se3.kw[2]: 6.35176

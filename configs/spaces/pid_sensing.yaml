# tune SPACE for the PX4-style cascade on the sensing family (sensing_moderate +
# configs/spreads/sensing.yaml): configs/spaces/pid.yaml's gains and ranges, the rate and
# attitude gains reaching lower (the family's 50 ms motor lag and 20 ms latency), the cost
# and budget of configs/spaces/motor_sta_sensing.yaml. First trial: the model-error retune
# (configs/tuned/pid_model_error.yaml), the baseline that flies sensing_moderate.
controller: pid
parameters:
  controller.pid.position_p[0,1]: {low: 0.3, high: 10.0, log: true}   # [1/s]
  controller.pid.position_p[2]: {low: 0.3, high: 10.0, log: true}
  controller.pid.velocity_p[0,1]: {low: 1.0, high: 60.0, log: true}   # [1/s]
  controller.pid.velocity_p[2]: {low: 1.0, high: 60.0, log: true}
  controller.pid.velocity_i[0,1]: {low: 0.5, high: 300.0, log: true}  # [1/s^2]
  controller.pid.velocity_i[2]: {low: 0.5, high: 300.0, log: true}
  controller.pid.attitude_p[0,1]: {low: 1.0, high: 50.0, log: true}   # [1/s]
  controller.pid.attitude_p[2]: {low: 0.3, high: 10.0, log: true}
  controller.pid.rate_p[0,1]: {low: 4.0, high: 150.0, log: true}      # [1/s]
  controller.pid.rate_p[2]: {low: 1.0, high: 40.0, log: true}
cost:  # the same cost as configs/spaces/motor_sta_sensing.yaml
  max_error_weight: 1.0
  saturation_weight_mm: 2000.0
  slew_weight_mm_per_rad_s2: 0.01
start:  # configs/tuned/pid_model_error.yaml
  controller.pid.position_p[0,1]: 1.3685
  controller.pid.position_p[2]: 2.87587
  controller.pid.velocity_p[0,1]: 8.3178
  controller.pid.velocity_p[2]: 25.6172
  controller.pid.velocity_i[0,1]: 12.4786
  controller.pid.velocity_i[2]: 37.6636
  controller.pid.attitude_p[0,1]: 9.27758
  controller.pid.attitude_p[2]: 4.2192
  controller.pid.rate_p[0,1]: 21.2853
  controller.pid.rate_p[2]: 2.84585

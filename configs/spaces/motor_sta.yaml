# tune SPACE for the paper's law (controller.motor_sta of the vehicle YAML): the block
# control and super-twisting gains, x and y shared ([0,1]), z its own; a factor of 4 each
# way around configs/paper_quad.yaml's values, which are the first trial (the vehicle's own).
controller: motor_sta
parameters:
  controller.motor_sta.k1_translation[0,1]: {low: 1.25, high: 20.0, log: true}   # [1/s]
  controller.motor_sta.k1_translation[2]: {low: 1.0, high: 16.0, log: true}
  controller.motor_sta.k2_translation[0,1]: {low: 0.5, high: 8.0, log: true}
  controller.motor_sta.k2_translation[2]: {low: 3.5, high: 56.0, log: true}
  controller.motor_sta.alpha_translation[0,1]: {low: 0.5, high: 8.0, log: true}
  controller.motor_sta.alpha_translation[2]: {low: 5.0, high: 80.0, log: true}
  controller.motor_sta.k1_rotation[0,1]: {low: 7.5, high: 120.0, log: true}      # [1/s]
  controller.motor_sta.k2_rotation[0,1]: {low: 5.0, high: 80.0, log: true}
  controller.motor_sta.alpha_rotation[0,1]: {low: 5.0, high: 80.0, log: true}

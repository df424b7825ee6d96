# The sensing family's ranges as draws (issue 13), meant for
# configs/scenarios/sensing_moderate.yaml (latency 10 ms, motor lag 35 ms, total 1-sigma
# position 9.1 mm, velocity 1.87 cm/s, attitude 0.23 deg, rates 0.022 rad/s): every error
# sigma x 0.3 .. 2.2 (position 2.7 .. 20 mm, velocity 0.56 .. 4.1 cm/s, attitude
# 0.07 .. 0.52 deg, rates 0.007 .. 0.049 rad/s), latency x 0.5 .. 2 (5 .. 20 ms), motor lag
# x 0.57 .. 1.43 (20 .. 50 ms), each uniform and independent. Run i flies seed 0 + i.
seed: 0
sensor_noise_scale: {distribution: uniform, low: 0.3, high: 2.2}
sensor_latency_scale: {distribution: uniform, low: 0.5, high: 2.0}
motor_time_constant_scale: {distribution: uniform, low: 0.5714, high: 1.4286}

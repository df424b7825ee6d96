# Model error and sensing spread around a scenario (mcopter_offboard/fleet/spread.py): the
# plant's mass, inertia, rotor thrust (b) and drag-torque (c) coefficients and motor lag
# drawn around the nominal vehicle (the controller keeps the nominal one), the scenario's
# sensor latencies and error sigmas scaled, and the start moved. Run i flies seed 0 + i.
seed: 0
mass_scale: {distribution: normal, mean: 1.0, std: 0.05, low: 0.85, high: 1.15}
inertia_scale: {distribution: normal, mean: 1.0, std: 0.1, low: 0.7, high: 1.3}
thrust_coefficient_scale: {distribution: lognormal, median: 1.0, sigma: 0.03, low: 0.9, high: 1.1}
drag_coefficient_scale: {distribution: lognormal, median: 1.0, sigma: 0.1, low: 0.7, high: 1.3}
motor_time_constant_scale: {distribution: uniform, low: 0.8, high: 1.2}
sensor_latency_scale: {distribution: uniform, low: 0.8, high: 1.2}
sensor_noise_scale: {distribution: lognormal, median: 1.0, sigma: 0.2, low: 0.5, high: 2.0}
initial_offset_m: {distribution: normal, mean: 0.0, std: 0.02, low: -0.05, high: 0.05}

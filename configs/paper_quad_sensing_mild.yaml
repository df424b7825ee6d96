# The quadrotor and law of configs/paper_quad.yaml for the mild end of the sensing family
# (sensing_mild: 20 ms motor lag, 5 ms latency; docs/derivation.md, "The law on real
# sensing"): the paper's gains, with the yaw axis of the rotational block designed for a
# lagged rotor pair: yaw k1R 1.5 /s and a boundary layer of 1 rad/s (in-layer rate PI
# k2 / sqrt(phi) = 3 /s, alpha / phi = 2 /s^2; paper_quad.yaml: 4 /s, 9.5 /s, 20 /s^2) and the
# body-z torque from the yaw row alone (sensing.yaw_torque_from_yaw). No predictor, explicit
# steps. The ablation motor_sta_yaw_coupled flies this file with the projection back.
vehicle:
  name: paper_quad
  mass_kg: 4.9
  inertia_kg_m2:
    - [21.6e-3, 0.0, 0.0]
    - [0.0, 21.6e-3, 0.0]
    - [0.0, 0.0, 43.2e-3]
  rotor_inertia_kg_m2: 3.357e-5
  thrust_coefficient: 2.98e-5     # b [N s^2]
  drag_coefficient: 1.14e-7       # c [N m s^2]
  arm_length_m: 0.45              # d [m]
  rotors:
    - {position_m: [0.45, 0.0, 0.0], spin: 1}
    - {position_m: [0.0, -0.45, 0.0], spin: -1}
    - {position_m: [-0.45, 0.0, 0.0], spin: 1}
    - {position_m: [0.0, 0.45, 0.0], spin: -1}
  # The paper gives no speed limit. Hover is w_h = sqrt(m g / (4 b)) = 635.1 rad/s;
  # 900 rad/s gives a thrust-to-weight ratio of 2.01 (1.54 after the +30 % mass event),
  # typical of a camera-carrying multicopter of this size.
  omega_min_rad_s: 0.0
  omega_max_rad_s: 900.0
  motor_time_constant_s: 0.0      # ideal motors, as in the paper
  gravity_m_s2: 9.81

controller:
  rate_hz: 250.0
  # The paper's law (docs/derivation.md, "Gains and closed-loop bandwidth"). Per axis
  # [x, y, z]: rotation gains on the world-frame attitude error (z = yaw), translation gains
  # on ENU. Inside the boundary layers the super-twisting is the linear PI
  # k2 / sqrt(phi) z + alpha / phi int z; the linear ablation uses exactly those gains.
  # Linearised closed loop: position poles -5 and -5.5 +- 5.5j rad/s (x, y), -4, -3.6,
  # -27.7 rad/s (z); attitude pole -30 rad/s on a rate loop with poles -3.3, -59.9 rad/s.
  motor_sta:
    k1_rotation: [30.0, 30.0, 1.5]
    k2_rotation: [20.0, 20.0, 3.0]
    alpha_rotation: [20.0, 20.0, 2.0]
    boundary_layer_rotation: [0.1, 0.1, 1.0]
    k1_translation: [5.0, 5.0, 4.0]
    k2_translation: [2.0, 2.0, 14.0]
    alpha_translation: [2.0, 2.0, 20.0]
    boundary_layer_translation: [0.033, 0.033, 0.2]
    position_filter_rad_s: 2.0
    twisting: super
    linear:
      k_rotation: [63.2, 63.2, 9.49]
      ki_rotation: [200.0, 200.0, 20.0]
      k_translation: [11.0, 11.0, 31.3]
      ki_translation: [60.6, 60.6, 100.0]
    sensing:
      yaw_torque_from_yaw: true
    estimator:
      enabled: true
      order: 1
      gamma1: 1.0
      gamma2: 0.02
      alpha1: 2.0
      alpha2: 0.001
  # Baselines (docs/results.md), gains normalised by mass / inertia and placed on the
  # law's linearised poles above (baseline_gains.LAW_POLES). SE(3): the same translational
  # poles (s^3 + kv s^2 + kx s + ki), attitude s^2 + kw s + kr with the poles -30, -59.9
  # (roll, pitch) and -4, -6.3 rad/s (yaw).
  se3:
    kx: [115.5, 115.5, 224.92]
    kv: [16.0, 16.0, 35.3]
    ki: [302.5, 302.5, 398.88]
    kr: [1797.0, 1797.0, 25.2]
    kw: [89.9, 89.9, 10.3]
  # PX4-style cascade: the law's two fastest translational poles per axis, the integrator
  # pole as near the law's third as the cascade admits (-2.28 x, y; -1.94 z), attitude as SE(3).
  pid:
    position_p: [3.221825, 3.221825, 2.415347]
    velocity_p: [13.278175, 13.278175, 33.244922]
    velocity_i: [42.779961, 42.779961, 80.298029]
    attitude_p: [19.988877, 19.988877, 2.446602]
    rate_p: [89.9, 89.9, 10.3]

# Attitude / rates outputs (fly): the law's attitude bandwidth (30 rad/s) exceeds the
# autopilot's attitude loop (mcopter-sim's PX4 personality: MC_*_P 6.5), so the attitude
# form leads the autopilot's proportional loop and the rates form closes its own 20 1/s
# attitude loop; the simulator's thrust is exact, so no hover-thrust correction.
autopilot:
  attitude_lead: true
  attitude_gain: [20.0, 20.0, 3.0]
  hover_correction: false

# The quadrotor of configs/paper_quad.yaml with the law designed for sampled, delayed,
# noisy state (docs/derivation.md, "The law on real sensing"), for the sensing family's
# moderate member and its ranges (configs/spreads/sensing.yaml): the same vehicle and
# baselines, plus the controller.motor_sta.sensing switches: position and velocity predicted
# between samples from the commanded acceleration (velocity innovation corrected at
# 38.2 rad/s, position at 7.7 rad/s: at 20 / 2 rad/s the nominal-mass prediction after the
# +30 % mass step put the height estimate 21-47 mm above the vehicle; at 80 / 8 rad/s the
# estimate trusted 15-20 ms old samples and the family's slow corner saturated,
# docs/derivation.md); the rotational super-twisting discretised implicitly and lowered
# against the family's 20-50 ms motor lag and 5-20 ms delay: roll and pitch k1R 18.7 /s on a
# 22 ms horizon (near zero a 45 /s rate gain), yaw k1R 1.5 /s, k2 0.3, alpha 0.3 on a 250 ms
# horizon of its own; the body-z torque from the yaw row alone (a lagged rotor pair's yaw
# torque is mostly its reaction torque; the tilt share of the roll/pitch corrections made
# 98 % of the rotor-command total variation). The translational and rotational gains and the
# predictor's corrections are the best of 120 random designs scored on sensing_moderate
# (seeds 0..19) and on the 40 range draws together (docs/derivation.md). The ablations
# motor_sta_no_predictor, motor_sta_explicit, motor_sta_yaw_coupled fly this file with one
# switch off. Everything else as in configs/paper_quad.yaml (comments there).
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
  # Translation: k1T 4.65 /s (x, y), 3.54 /s (z), in-layer PI 7.34 /s, 26.1 /s^2 (x, y),
  # 34.4 /s, 123 /s^2 (z); rotation: attitude pole -18.7 rad/s (roll, pitch), -1.5 rad/s
  # (yaw) on the implicit rate step (near zero a gain 1 / tau: 45 /s roll, pitch; 4 /s yaw).
  # The boundary layer and linear: gains serve the explicit and linear ablations.
  motor_sta:
    k1_rotation: [18.7, 18.7, 1.5]
    k2_rotation: [20.0, 20.0, 0.3]
    alpha_rotation: [20.0, 20.0, 0.3]
    boundary_layer_rotation: [0.1, 0.1, 0.1]
    k1_translation: [4.65, 4.65, 3.54]
    k2_translation: [1.54, 1.54, 15.4]
    alpha_translation: [1.15, 1.15, 24.6]
    boundary_layer_translation: [0.044, 0.044, 0.2]
    position_filter_rad_s: 2.0   # unused while the predictor runs (L_p below)
    twisting: super
    linear:
      k_rotation: [63.2, 63.2, 9.49]
      ki_rotation: [200.0, 200.0, 20.0]
      k_translation: [7.34, 7.34, 34.4]
      ki_translation: [26.1, 26.1, 123.0]
    sensing:
      predictor_velocity_rad_s: 38.2
      predictor_position_rad_s: 7.7
      discretization_rotation: implicit
      horizon_rotation_s: 0.022
      horizon_yaw_s: 0.25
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

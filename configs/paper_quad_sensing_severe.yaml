# The law designed for the severe end of the sensing family (sensing_severe: 50 ms motor
# lag, 20 ms latency, 100 Hz attitude, 10 % of the position samples lost; docs/derivation.md,
# "The law on real sensing"): the switches of configs/paper_quad_sensing.yaml with gains of
# its own: roll and pitch k1R 12 /s on a 35 ms implicit horizon (near zero a 29 /s rate
# gain; the moderate file 18.7 /s on 22 ms), translation k1T 5 /s (x, y), 3 /s (z), k2T
# 1.6 / 7, alphaT 1.5 / 5 (in-layer PI x, y 8.8 /s, 45 /s^2; z 15.7 /s, 25 /s^2: the vertical
# loop lowered against the 50 ms lag), and the predictor's corrections at 120 / 8 rad/s (at
# 30 Hz with 10 % lost and 20 ms late, the prediction from the commanded acceleration drifts
# more between samples, and after the +30 % mass step its nominal mass is wrong). It also
# flies the family's ranges (configs/spreads/sensing.yaml) with no saturation, the slow
# corner included (docs/results.md, "The family's ranges"). Everything else (the yaw design,
# the rotational super-twisting, the estimator) as in configs/paper_quad_sensing.yaml.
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
  # Translation k1T 5 /s (x, y), 3 /s (z); in-layer PI 8.8 /s, 45 /s^2 (x, y), 15.7 /s,
  # 25 /s^2 (z); rotation: attitude pole -12 rad/s (roll, pitch), -1.5 rad/s (yaw) on the
  # implicit rate step (near zero a gain 1 / tau: 29 /s roll, pitch; 4 /s yaw). The boundary
  # layer and linear: gains serve the explicit and linear ablations.
  motor_sta:
    k1_rotation: [12.0, 12.0, 1.5]
    k2_rotation: [20.0, 20.0, 0.3]
    alpha_rotation: [20.0, 20.0, 0.3]
    boundary_layer_rotation: [0.1, 0.1, 0.1]
    k1_translation: [5.0, 5.0, 3.0]
    k2_translation: [1.6, 1.6, 7.0]
    alpha_translation: [1.5, 1.5, 5.0]
    boundary_layer_translation: [0.033, 0.033, 0.2]
    position_filter_rad_s: 2.0   # unused while the predictor runs (L_p below)
    twisting: super
    linear:
      k_rotation: [63.2, 63.2, 9.49]
      ki_rotation: [200.0, 200.0, 20.0]
      k_translation: [8.81, 8.81, 15.7]
      ki_translation: [45.5, 45.5, 25.0]
    sensing:
      predictor_velocity_rad_s: 120.0
      predictor_position_rad_s: 8.0
      discretization_rotation: implicit
      horizon_rotation_s: 0.035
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

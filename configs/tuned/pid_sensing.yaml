# pid retuned for the sensing family: sensing_moderate + configs/spreads/sensing.yaml (noise x 0.3-2.2,
# latency x 0.5-2, motor lag 20-50 ms), draws 100..103, 48 trials x 4 draws, --batch 16 --jobs 1. The start
# (pid_realistic's gains) diverged on 2 of the 4 draws (cost 2504.6 mm); these fly all four (cost 169.1 mm,
# RMSE 71.0/56.4/45.7/46.6 mm). Fly with --controller pid. (se3 on the same budget found no gains
# that fly every draw: its best, 2455.6 mm, still diverged on 2 of 4; not shipped.)
# Tuned by mcopter-offboard tune: study 'pid', best of 48 trials: trial 29, cost 169.142 mm (tune.cost)
# command: mcopter-offboard tune --config configs/paper_quad.yaml --scenario configs/scenarios/sensing_moderate.yaml --space configs/spaces/pid.yaml --spread configs/spreads/sensing.yaml --trials 48 --runs-per-trial 4 --seed 100 --sampler-seed 0 --batch 16 --study pid --out DIR
vehicle:
  name: paper_quad
  mass_kg: 4.9
  inertia_kg_m2:
  - [0.0216, 0.0, 0.0]
  - [0.0, 0.0216, 0.0]
  - [0.0, 0.0, 0.0432]
  rotor_inertia_kg_m2: 3.357e-05
  thrust_coefficient: 2.98e-05
  drag_coefficient: 1.14e-07
  arm_length_m: 0.45
  rotors:
  - position_m: [0.45, 0.0, 0.0]
    spin: 1
  - position_m: [0.0, -0.45, 0.0]
    spin: -1
  - position_m: [-0.45, 0.0, 0.0]
    spin: 1
  - position_m: [0.0, 0.45, 0.0]
    spin: -1
  omega_min_rad_s: 0.0
  omega_max_rad_s: 900.0
  motor_time_constant_s: 0.0
  gravity_m_s2: 9.81
controller:
  rate_hz: 250.0
  motor_sta:
    k1_rotation: [30.0, 30.0, 4.0]
    k2_rotation: [20.0, 20.0, 3.0]
    alpha_rotation: [20.0, 20.0, 2.0]
    boundary_layer_rotation: [0.1, 0.1, 0.1]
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
    estimator: {enabled: true, order: 1, gamma1: 1.0, gamma2: 0.02, alpha1: 2.0, alpha2: 0.001}
  se3:
    kx: [115.5, 115.5, 224.92]
    kv: [16.0, 16.0, 35.3]
    ki: [302.5, 302.5, 398.88]
    kr: [1797.0, 1797.0, 25.2]
    kw: [89.9, 89.9, 10.3]
  pid:
    position_p: [1.3864616822695706, 1.3864616822695706, 0.9934324919142468]
    velocity_p: [12.523731719669065, 12.523731719669065, 3.3876517515073434]
    velocity_i: [15.114654296944636, 15.114654296944636, 19.69282333305076]
    attitude_p: [5.7426781581986015, 5.7426781581986015, 0.5332827036340366]
    rate_p: [37.45178384142532, 37.45178384142532, 8.041357342644904]
autopilot:
  attitude_lead: true
  attitude_gain: [20.0, 20.0, 3.0]
  hover_correction: false

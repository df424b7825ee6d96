# se3 gains tuned for robustness to model error: paper_square_realistic + configs/spreads/model_error.yaml,
# draws 100..103 (48 trials x 4 draws, --jobs 2); fly with --controller se3. The start (se3_realistic's gains)
# failed draw 103 (diverged); these gains fly all four, slower on the nominal scenario.
# Tuned by mcopter-offboard tune: study 'se3', best of 48 trials: trial 18, cost 81.349 mm (tune.cost)
# command: mcopter-offboard tune --config configs/paper_quad.yaml --scenario configs/scenarios/paper_square_realistic.yaml --space configs/spaces/se3.yaml --spread configs/spreads/model_error.yaml --trials 48 --runs-per-trial 4 --seed 100 --sampler-seed 0 --batch 8 --study se3 --out DIR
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
    kx: [38.203141547642225, 38.203141547642225, 40.44584629965804]
    kv: [15.500993964716233, 15.500993964716233, 5.060247447319074]
    ki: [2.780235973152567, 2.780235973152567, 73.45834612834474]
    kr: [374.859258486331, 374.859258486331, 18.93069684616356]
    kw: [51.60778658437866, 51.60778658437866, 6.351755926130866]
  pid:
    position_p: [3.221825, 3.221825, 2.415347]
    velocity_p: [13.278175, 13.278175, 33.244922]
    velocity_i: [42.779961, 42.779961, 80.298029]
    attitude_p: [19.988877, 19.988877, 2.446602]
    rate_p: [89.9, 89.9, 10.3]
autopilot:
  attitude_lead: true
  attitude_gain: [20.0, 20.0, 3.0]
  hover_correction: false

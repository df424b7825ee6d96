# pid retuned for the sensing family with the cost of configs/spaces/motor_sta_sensing.yaml (slew,
# saturation and after-step error weighted; configs/spaces/pid_sensing.yaml), the same budget as the
# law (48 trials x 4 draws of configs/spreads/sensing.yaml, seeds 100..103): cost 240.8 mm against
# 330.8 for its start (configs/tuned/pid_model_error.yaml). Fly with --controller pid.
# Tuned by mcopter-offboard tune: study 'pid_family', best of 48 trials: trial 37, cost 240.812 mm (tune.cost)
# command: mcopter-offboard tune --config configs/paper_quad.yaml --scenario configs/scenarios/sensing_moderate.yaml --space configs/spaces/pid_sensing.yaml --spread configs/spreads/sensing.yaml --trials 48 --runs-per-trial 4 --seed 100 --sampler-seed 0 --batch 16 --study pid_family --out DIR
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
    position_p: [1.131750073882821, 1.131750073882821, 0.6079932762725324]
    velocity_p: [9.865376706181488, 9.865376706181488, 17.590164240296225]
    velocity_i: [6.228249998328166, 6.228249998328166, 28.340753932982125]
    attitude_p: [7.660048329554709, 7.660048329554709, 3.3551841569755365]
    rate_p: [31.086513862299725, 31.086513862299725, 2.5797720456760316]
autopilot:
  attitude_lead: true
  attitude_gain: [20.0, 20.0, 3.0]
  hover_correction: false

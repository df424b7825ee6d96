# What PX4's SIH adds to its quad X beyond the vehicle file (configs/px4_sih_quadx.yaml),
# for `mcopter-sim --firmware --config configs/px4_sih_quadx.yaml --scenario THIS`:
# SIH's linear drag SIH_KDV 1.0 N/(m/s) on each axis (F = -KDV v,
# ../shared/firmware/px4-sih/README.md; src/modules/simulation/simulator_sih/sih.cpp).
# and its angular damping SIH_KDW 0.025 N m/(rad/s) (M = -KDW w, sih.cpp "first order
# angular damper"). On the ground
# at the origin at start, heading north (ENU yaw pi/2: SIH's boot attitude, read at
# t = 0 of fly's logs on the SIH, 1.5710 rad), as SIH boots. The trajectory is not flown
# (fly flies the mission).
name: px4_sih
description: SIH's linear drag and angular damping on the SIH quad X, on the ground at start.
duration_s: 3600.0
physics_rate_hz: 250.0
controller_rate_hz: 125.0
initial:
  position_m: [0.0, 0.0, 0.0]
  yaw_rad: 1.5707963
  on_ground: true
trajectory:
  kind: hover
  position_m: [0.0, 0.0, 1.0]
disturbances:
  drag:
    linear_n_s_m: [1.0, 1.0, 1.0]
    angular_n_m_s_rad: [0.025, 0.025, 0.025]
# SIH lags each motor's force (SIH_T_TAU 0.05 s); mcopter-sim's plant lags the rotor speed,
# whose force lags far longer near zero thrust. So the plant's lag is off here and
# bench/firmware.py gives `--param SIM_MOT_TAU=0.05` (the firmware personality's motor).
motor_time_constant_s: 0.0

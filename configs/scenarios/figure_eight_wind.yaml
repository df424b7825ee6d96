# A figure-eight at 1.5 m in a constant 2 m/s wind from the west (blowing towards +x east),
# with Dryden turbulence and body drag through which the wind acts. World ENU, SI units.
# Drag: k_lin 0.25 N s/m horizontal, 0.35 vertical; k_quad 0.10 N s^2/m^2 horizontal,
# 0.15 vertical (a 4.9 kg quad of 0.9 m span; 2 m/s gives ~0.9 N, 1 deg of lean).
name: figure_eight_wind
description: Figure-eight 2 m x 1 m, 12 s per figure, constant 2 m/s wind + light turbulence.
duration_s: 30.0
physics_rate_hz: 1000.0
controller_rate_hz: 250.0
initial:
  position_m: [0.0, 0.0, 1.5]
trajectory:
  kind: figure_eight
  center_m: [0.0, 0.0, 1.5]
  amplitude_m: [2.0, 1.0]
  period_s: 12.0
  ramp_s: 2.0
disturbances:
  wind_enu_m_s: [2.0, 0.0, 0.0]
  drag:
    linear_n_s_m: [0.25, 0.25, 0.35]
    quadratic_n_s2_m2: [0.10, 0.10, 0.15]
  turbulence:
    intensity_m_s: [0.3, 0.3, 0.15]
    length_scale_m: [20.0, 20.0, 5.0]
    airspeed_m_s: 2.0

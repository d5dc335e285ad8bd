# Integral backstepping gains tuned by quad_drake.tuning (the cost is documented there).
# Load with quad_drake.config.load_validated(BacksteppingGains, path).
# Regenerate: python -m quad_drake.tuning --seed 0 --out <this file>
# date: 2026-12-15 (UTC)
# cost: 1.95075 (start gains: 3.00344, 35.0 % lower)
# breakdown: mission_rms 0.2251, mission_max 0.1853, x_step_iae 0.5958, z_step_iae 0.5427, yaw_step_iae 0.4019
# start breakdown: mission_rms 0.5875, mission_max 0.5209, x_step_iae 0.6716, z_step_iae 0.6847, yaw_step_iae 0.5389
# figures: paper mission max error 0.185 mm, RMS 0.0225 mm, max tilt 5.33 deg, saturated 0.0 %; x step overshoot 4.46 %, IAE 0.596 s, tilt 34.97 deg, saturated 4.9 %; z step overshoot 2.04 %, IAE 0.543 s, tilt 0.00 deg, saturated 3.4 %; yaw step overshoot 0.85 %, IAE 0.402 s, tilt 0.00 deg, saturated 3.8 %
# start figures: paper mission max error 0.521 mm, RMS 0.0587 mm, max tilt 5.33 deg, saturated 0.0 %; x step overshoot 4.35 %, IAE 0.672 s, tilt 34.87 deg, saturated 2.0 %; z step overshoot 7.51 %, IAE 0.685 s, tilt 0.00 deg, saturated 2.4 %; yaw step overshoot 2.93 %, IAE 0.539 s, tilt 0.00 deg, saturated 2.1 %
# search: nelder-mead in log-gain space, seed 0, initial step 0.5, 150 evaluations (max_evaluations 150; budget of 150 evaluations used), wall time 56.5 s
# tuned: c7, c8, lambda4, c9=c11, c10=c12, lambda5=lambda6, c1=c3, c2=c4, c5, c6
# bounds: c7 (0.5, 20.0), c8 (0.5, 20.0), lambda4 (0.05, 20.0), c9=c11 (0.5, 20.0), c10=c12 (0.5, 20.0), lambda5=lambda6 (0.05, 20.0), c1=c3 (5.0, 60.0), c2=c4 (5.0, 60.0), c5 (1.0, 30.0), c6 (1.0, 30.0)
# flights: bundled scenario paper_forest (backend fused); from hover at (0, 0, 2) m, 10 s: x and z steps of 1 m, a yaw step of 45 deg
# weights: {'mission_rms': 1.0, 'mission_max': 1.0, 'step_iae': 1.0, 'overshoot': 10.0, 'tilt': 10.0, 'saturation': 10.0, 'collision': 10.0, 'failure': 100000.0}
# constraints: {'max_overshoot': 0.1, 'max_step_saturated_fraction': 0.05, 'max_mission_saturated_fraction': 0.0}, max tilt 35 deg (tilt_limit_deg)
c1: 56.4449  # tuned (c1=c3)
c2: 28.9617  # tuned (c2=c4)
c3: 56.4449  # tuned (c1=c3)
c4: 28.9617  # tuned (c2=c4)
c5: 8.28229  # tuned (c5)
c6: 10.8802  # tuned (c6)
c7: 13.5209  # tuned (c7)
c8: 4.57305  # tuned (c8)
c9: 4.63517  # tuned (c9=c11)
c10: 3.79191  # tuned (c10=c12)
c11: 4.63517  # tuned (c9=c11)
c12: 3.79191  # tuned (c10=c12)
lambda1: 1.0
lambda2: 1.0
lambda3: 1.0
lambda4: 2.20037  # tuned (lambda4)
lambda5: 4.14607  # tuned (lambda5=lambda6)
lambda6: 4.14607  # tuned (lambda5=lambda6)
paper_faithful: false
attitude_derivatives: flatness
filter_bandwidth: 40.0
filter_damping: 1.0
tilt_limit_deg: 35.0
min_vertical_acceleration: 1.9612
gyro_compensation: true
anti_windup: true
mixer: desaturating
heading: measured

# Integral backstepping gains tuned by quad_drake.tuning (the cost is documented there).
# Load with quad_drake.config.load_validated(BacksteppingGains, path).
# Regenerate: python -m quad_drake.tuning --seed 0 --out <this file>
# date: 2026-12-15 (UTC)
# cost: 2.31377 (start gains: 3.00344, 23.0 % lower)
# breakdown: mission_rms 0.3557, mission_max 0.3586, x_step_iae 0.5159, z_step_iae 0.6129, yaw_step_iae 0.4708
# start breakdown: mission_rms 0.5875, mission_max 0.5209, x_step_iae 0.6716, z_step_iae 0.6847, yaw_step_iae 0.5389
# figures: paper mission max error 0.359 mm, RMS 0.0356 mm, max tilt 5.33 deg, saturated 0.0 %; x step overshoot 0.85 %, IAE 0.516 s, tilt 34.87 deg, saturated 4.9 %; z step overshoot 4.58 %, IAE 0.613 s, tilt 0.00 deg, saturated 2.9 %; yaw step overshoot 1.89 %, IAE 0.471 s, tilt 0.00 deg, saturated 2.5 %; combined1 tilt 35.00 deg, final error 0.11 cm, 0.30 deg; combined2 tilt 34.94 deg, final error 0.05 cm, 0.11 deg; combined3 tilt 35.06 deg, final error 0.03 cm, 0.07 deg
# start figures: paper mission max error 0.521 mm, RMS 0.0587 mm, max tilt 5.33 deg, saturated 0.0 %; x step overshoot 4.35 %, IAE 0.672 s, tilt 34.87 deg, saturated 2.0 %; z step overshoot 7.51 %, IAE 0.685 s, tilt 0.00 deg, saturated 2.4 %; yaw step overshoot 2.93 %, IAE 0.539 s, tilt 0.00 deg, saturated 2.1 %; combined1 tilt 35.00 deg, final error 0.02 cm, 0.30 deg; combined2 tilt 34.98 deg, final error 0.02 cm, 0.45 deg; combined3 tilt 35.04 deg, final error 0.13 cm, 0.20 deg
# search: nelder-mead in log-gain space, seed 0, initial step 0.5, 120 evaluations (max_evaluations 120; budget of 120 evaluations used), wall time 83.9 s
# tuned: c7, c8, lambda4, c9=c11, c10=c12, lambda5=lambda6, c1=c3, c2=c4, c5, c6
# bounds: c7 (0.5, 20.0), c8 (0.5, 20.0), lambda4 (0.05, 20.0), c9=c11 (0.5, 20.0), c10=c12 (0.5, 20.0), lambda5=lambda6 (0.05, 20.0), c1=c3 (5.0, 60.0), c2=c4 (5.0, 60.0), c5 (1.0, 30.0), c6 (1.0, 30.0)
# flights: bundled scenario paper_forest (backend fused); from hover at (0, 0, 2) m, 10 s: x and z steps of 1 m, a yaw step of 45 deg; combined1: 2 m along (1.0, 0.0, 0.0) with a 30 deg yaw step; combined2: 4 m along (1.0, -1.0, -1.0) with a 30 deg yaw step; combined3: 4 m along (1.0, 0.0, 0.0) with a 90 deg yaw step
# weights: {'mission_rms': 1.0, 'mission_max': 1.0, 'step_iae': 1.0, 'overshoot': 10.0, 'tilt': 10.0, 'saturation': 10.0, 'collision': 10.0, 'failure': 100000.0}
# constraints: {'max_overshoot': 0.1, 'max_step_saturated_fraction': 0.05, 'max_mission_saturated_fraction': 0.0, 'combined_tilt_slack_deg': 1.0}, max tilt 35 deg (tilt_limit_deg)
c1: 41.6131  # tuned (c1=c3)
c2: 17.6675  # tuned (c2=c4)
c3: 41.6131  # tuned (c1=c3)
c4: 17.6675  # tuned (c2=c4)
c5: 6.94906  # tuned (c5)
c6: 8.06133  # tuned (c6)
c7: 7.59977  # tuned (c7)
c8: 4.24025  # tuned (c8)
c9: 7.95801  # tuned (c9=c11)
c10: 4.03175  # tuned (c10=c12)
c11: 7.95801  # tuned (c9=c11)
c12: 4.03175  # tuned (c10=c12)
lambda1: 1.0
lambda2: 1.0
lambda3: 1.0
lambda4: 2.29379  # tuned (lambda4)
lambda5: 1.46866  # tuned (lambda5=lambda6)
lambda6: 1.46866  # tuned (lambda5=lambda6)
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

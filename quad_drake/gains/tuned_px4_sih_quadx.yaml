# Integral backstepping gains tuned by quad_drake.tuning (the cost is documented there).
# Load with quad_drake.config.load_validated(BacksteppingGains, path).
# Regenerate: python -m quad_drake.tuning --vehicle px4_sih_quadx --seed 0 --out <this file>
# date: 2026-12-22 (UTC)
# cost: 1.94108 (start gains: 81.4865, 97.6 % lower)
# breakdown: mission_rms 0.2260, mission_max 0.2254, x_step_iae 0.5508, z_step_iae 0.5552, yaw_step_iae 0.3836
# start breakdown: mission_rms 0.2912, mission_max 0.2690, x_step_iae 0.6762, z_step_iae 0.6617, yaw_step_iae 0.5440, combined2_tilt 14.6037, combined3_tilt 64.4407
# figures: paper mission max error 0.225 mm, RMS 0.0226 mm, max tilt 4.74 deg, saturated 0.0 %; x step overshoot 1.06 %, IAE 0.551 s, tilt 34.81 deg, saturated 2.3 %; z step overshoot 7.11 %, IAE 0.555 s, tilt 0.00 deg, saturated 1.8 %; yaw step overshoot 0.38 %, IAE 0.384 s, tilt 0.00 deg, saturated 4.9 %; combined1 tilt 34.97 deg, final error 0.04 cm, 0.10 deg; combined2 tilt 35.02 deg, final error 0.18 cm, 0.06 deg; combined3 tilt 35.30 deg, final error 0.01 cm, 0.16 deg
# start figures: paper mission max error 0.269 mm, RMS 0.0291 mm, max tilt 4.74 deg, saturated 0.0 %; x step overshoot 4.54 %, IAE 0.676 s, tilt 34.88 deg, saturated 1.2 %; z step overshoot 8.79 %, IAE 0.662 s, tilt 0.00 deg, saturated 1.3 %; yaw step overshoot 2.86 %, IAE 0.544 s, tilt 0.00 deg, saturated 2.3 %; combined1 tilt 35.28 deg, final error 0.08 cm, 0.19 deg; combined2 tilt 37.46 deg, final error 0.29 cm, 0.07 deg; combined3 tilt 42.44 deg, final error 0.05 cm, 0.32 deg
# search: nelder-mead in log-gain space, seed 0, initial step 0.5, 120 evaluations (max_evaluations 120; budget of 120 evaluations used), wall time 74.6 s
# tuned: c7, c8, lambda4, c9=c11, c10=c12, lambda5=lambda6, c1=c3, c2=c4, c5, c6
# bounds: c7 (0.5, 20.0), c8 (0.5, 20.0), lambda4 (0.05, 20.0), c9=c11 (0.5, 20.0), c10=c12 (0.5, 20.0), lambda5=lambda6 (0.05, 20.0), c1=c3 (5.0, 60.0), c2=c4 (5.0, 60.0), c5 (1.0, 30.0), c6 (1.0, 30.0)
# flights: bundled scenario paper_forest_px4_sih_quadx (backend fused, airframe px4_sih_quadx); from hover at (0, 0, 2) m, 10 s: x and z steps of 1 m, a yaw step of 45 deg; combined1: 2 m along (1.0, 0.0, 0.0) with a 30 deg yaw step; combined2: 4 m along (1.0, -1.0, -1.0) with a 30 deg yaw step; combined3: 4 m along (1.0, 0.0, 0.0) with a 90 deg yaw step
# weights: {'mission_rms': 1.0, 'mission_max': 1.0, 'step_iae': 1.0, 'overshoot': 10.0, 'tilt': 10.0, 'saturation': 10.0, 'collision': 10.0, 'failure': 100000.0}
# constraints: {'max_overshoot': 0.1, 'max_step_saturated_fraction': 0.05, 'max_mission_saturated_fraction': 0.0, 'combined_tilt_slack_deg': 1.0}, max tilt 35 deg (tilt_limit_deg)
c1: 15.944  # tuned (c1=c3)
c2: 40.1007  # tuned (c2=c4)
c3: 15.944  # tuned (c1=c3)
c4: 40.1007  # tuned (c2=c4)
c5: 12.4125  # tuned (c5)
c6: 8.03972  # tuned (c6)
c7: 7.21969  # tuned (c7)
c8: 4.51493  # tuned (c8)
c9: 7.96466  # tuned (c9=c11)
c10: 3.3463  # tuned (c10=c12)
c11: 7.96466  # tuned (c9=c11)
c12: 3.3463  # tuned (c10=c12)
lambda1: 1.0
lambda2: 1.0
lambda3: 1.0
lambda4: 3.27142  # tuned (lambda4)
lambda5: 3.30175  # tuned (lambda5=lambda6)
lambda6: 3.30175  # tuned (lambda5=lambda6)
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

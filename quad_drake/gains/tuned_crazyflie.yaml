# Integral backstepping gains tuned by quad_drake.tuning (the cost is documented there).
# Load with quad_drake.config.load_validated(BacksteppingGains, path).
# Regenerate: python -m quad_drake.tuning --vehicle crazyflie --seed 0 --out <this file>
# date: 2026-12-22 (UTC)
# cost: 1.34409 (start gains: 4.44154, 69.7 % lower)
# breakdown: mission_rms 0.0972, mission_max 0.0763, x_step_iae 0.4350, x_step_tilt 0.1493, z_step_iae 0.3550, yaw_step_iae 0.2313
# start breakdown: mission_rms 1.6756, mission_max 0.8939, x_step_iae 0.6832, z_step_iae 0.6635, yaw_step_iae 0.5254
# figures: paper mission max error 0.076 mm, RMS 0.0097 mm, max tilt 4.75 deg, saturated 0.0 %; x step overshoot 3.69 %, IAE 0.435 s, tilt 35.01 deg, saturated 0.8 %; z step overshoot 0.97 %, IAE 0.355 s, tilt 0.00 deg, saturated 3.0 %; yaw step overshoot 1.23 %, IAE 0.231 s, tilt 0.00 deg, saturated 0.0 %; combined1 tilt 35.01 deg, final error 0.10 cm, 0.01 deg; combined2 tilt 35.14 deg, final error 0.25 cm, 1.10 deg; combined3 tilt 35.02 deg, final error 0.23 cm, 0.55 deg
# start figures: paper mission max error 0.894 mm, RMS 0.1676 mm, max tilt 4.75 deg, saturated 0.0 %; x step overshoot 5.74 %, IAE 0.683 s, tilt 34.95 deg, saturated 0.0 %; z step overshoot 8.56 %, IAE 0.663 s, tilt 0.00 deg, saturated 1.4 %; yaw step overshoot 4.42 %, IAE 0.525 s, tilt 0.00 deg, saturated 0.0 %; combined1 tilt 35.11 deg, final error 0.16 cm, 0.33 deg; combined2 tilt 35.13 deg, final error 0.09 cm, 0.36 deg; combined3 tilt 35.11 deg, final error 0.32 cm, 0.98 deg
# search: nelder-mead in log-gain space, seed 0, initial step 0.5, 120 evaluations (max_evaluations 120; budget of 120 evaluations used), wall time 151.5 s
# tuned: c7, c8, lambda4, c9=c11, c10=c12, lambda5=lambda6, c1=c3, c2=c4, c5, c6
# bounds: c7 (0.5, 20.0), c8 (0.5, 20.0), lambda4 (0.05, 20.0), c9=c11 (0.5, 20.0), c10=c12 (0.5, 20.0), lambda5=lambda6 (0.05, 20.0), c1=c3 (5.0, 60.0), c2=c4 (5.0, 60.0), c5 (1.0, 30.0), c6 (1.0, 30.0)
# flights: bundled scenario paper_forest_crazyflie (backend fused, airframe crazyflie); from hover at (0, 0, 2) m, 10 s: x and z steps of 1 m, a yaw step of 45 deg; combined1: 2 m along (1.0, 0.0, 0.0) with a 30 deg yaw step; combined2: 4 m along (1.0, -1.0, -1.0) with a 30 deg yaw step; combined3: 4 m along (1.0, 0.0, 0.0) with a 90 deg yaw step
# weights: {'mission_rms': 1.0, 'mission_max': 1.0, 'step_iae': 1.0, 'overshoot': 10.0, 'tilt': 10.0, 'saturation': 10.0, 'collision': 10.0, 'failure': 100000.0}
# constraints: {'max_overshoot': 0.1, 'max_step_saturated_fraction': 0.05, 'max_mission_saturated_fraction': 0.0, 'combined_tilt_slack_deg': 1.0}, max tilt 35 deg (tilt_limit_deg)
c1: 55.915  # tuned (c1=c3)
c2: 55.6642  # tuned (c2=c4)
c3: 55.915  # tuned (c1=c3)
c4: 55.6642  # tuned (c2=c4)
c5: 11.6883  # tuned (c5)
c6: 14.4591  # tuned (c6)
c7: 17.2415  # tuned (c7)
c8: 7.07542  # tuned (c8)
c9: 17.3698  # tuned (c9=c11)
c10: 5.20542  # tuned (c10=c12)
c11: 17.3698  # tuned (c9=c11)
c12: 5.20542  # tuned (c10=c12)
lambda1: 1.0
lambda2: 1.0
lambda3: 1.0
lambda4: 2.79565  # tuned (lambda4)
lambda5: 2.75364  # tuned (lambda5=lambda6)
lambda6: 2.75364  # tuned (lambda5=lambda6)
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

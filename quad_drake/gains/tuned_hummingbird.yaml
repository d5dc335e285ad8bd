# Integral backstepping gains tuned by quad_drake.tuning (the cost is documented there).
# Load with quad_drake.config.load_validated(BacksteppingGains, path).
# Regenerate: python -m quad_drake.tuning --vehicle hummingbird --seed 0 --out <this file>
# date: 2026-12-22 (UTC)
# cost: 1.5788 (start gains: 16.0052, 90.1 % lower)
# breakdown: mission_rms 0.2193, mission_max 0.1826, x_step_iae 0.5613, x_step_tilt 0.0122, z_step_iae 0.2514, yaw_step_iae 0.3520
# start breakdown: mission_rms 1.9793, mission_max 1.5775, x_step_iae 0.6878, z_step_iae 0.6862, z_step_overshoot 10.5654, yaw_step_iae 0.5090
# figures: paper mission max error 0.183 mm, RMS 0.0219 mm, max tilt 4.98 deg, saturated 0.0 %; x step overshoot 1.03 %, IAE 0.561 s, tilt 35.00 deg, saturated 2.4 %; z step overshoot 2.39 %, IAE 0.251 s, tilt 0.00 deg, saturated 0.1 %; yaw step overshoot 1.39 %, IAE 0.352 s, tilt 0.00 deg, saturated 1.2 %; combined1 tilt 35.00 deg, final error 0.14 cm, 0.47 deg; combined2 tilt 35.01 deg, final error 0.16 cm, 0.32 deg; combined3 tilt 35.01 deg, final error 0.25 cm, 0.31 deg
# start figures: paper mission max error 1.577 mm, RMS 0.1979 mm, max tilt 5.00 deg, saturated 0.0 %; x step overshoot 5.77 %, IAE 0.688 s, tilt 34.94 deg, saturated 0.2 %; z step overshoot 11.06 %, IAE 0.686 s, tilt 0.00 deg, saturated 0.0 %; yaw step overshoot 3.81 %, IAE 0.509 s, tilt 0.00 deg, saturated 0.6 %; combined1 tilt 35.01 deg, final error 0.03 cm, 0.30 deg; combined2 tilt 35.09 deg, final error 0.08 cm, 0.28 deg; combined3 tilt 34.98 deg, final error 0.45 cm, 0.63 deg
# search: nelder-mead in log-gain space, seed 0, initial step 0.5, 120 evaluations (max_evaluations 120; budget of 120 evaluations used), wall time 108.8 s
# tuned: c7, c8, lambda4, c9=c11, c10=c12, lambda5=lambda6, c1=c3, c2=c4, c5, c6
# bounds: c7 (0.5, 20.0), c8 (0.5, 20.0), lambda4 (0.05, 20.0), c9=c11 (0.5, 20.0), c10=c12 (0.5, 20.0), lambda5=lambda6 (0.05, 20.0), c1=c3 (5.0, 60.0), c2=c4 (5.0, 60.0), c5 (1.0, 30.0), c6 (1.0, 30.0)
# flights: bundled scenario paper_forest_hummingbird (backend fused, airframe hummingbird); from hover at (0, 0, 2) m, 10 s: x and z steps of 1 m, a yaw step of 45 deg; combined1: 2 m along (1.0, 0.0, 0.0) with a 30 deg yaw step; combined2: 4 m along (1.0, -1.0, -1.0) with a 30 deg yaw step; combined3: 4 m along (1.0, 0.0, 0.0) with a 90 deg yaw step
# weights: {'mission_rms': 1.0, 'mission_max': 1.0, 'step_iae': 1.0, 'overshoot': 10.0, 'tilt': 10.0, 'saturation': 10.0, 'collision': 10.0, 'failure': 100000.0}
# constraints: {'max_overshoot': 0.1, 'max_step_saturated_fraction': 0.05, 'max_mission_saturated_fraction': 0.0, 'combined_tilt_slack_deg': 1.0}, max tilt 35 deg (tilt_limit_deg)
c1: 54.5205  # tuned (c1=c3)
c2: 60.0  # tuned (c2=c4)
c3: 54.5205  # tuned (c1=c3)
c4: 60.0  # tuned (c2=c4)
c5: 10.1687  # tuned (c5)
c6: 7.70545  # tuned (c6)
c7: 19.8333  # tuned (c7)
c8: 5.46343  # tuned (c8)
c9: 10.3573  # tuned (c9=c11)
c10: 3.16086  # tuned (c10=c12)
c11: 10.3573  # tuned (c9=c11)
c12: 3.16086  # tuned (c10=c12)
lambda1: 1.0
lambda2: 1.0
lambda3: 1.0
lambda4: 1.80506  # tuned (lambda4)
lambda5: 3.96798  # tuned (lambda5=lambda6)
lambda6: 3.96798  # tuned (lambda5=lambda6)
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

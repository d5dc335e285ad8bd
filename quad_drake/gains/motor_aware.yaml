# Integral backstepping with the rotor-speed loop (docs/equations.md §14) for OS4's
# 0.1196 s motor lag: the mixer's speeds are the desired ones and the motors are
# commanded through the lag's inverse, so the position and yaw gains are the ideal-rotor
# defaults (K_P = 23 1/s^2, not the lag-limited 1.55 of paper_forest_motor_lag.yaml).
# Chosen by flying, with the lag (fused backend, RK3, accuracy 1e-4):
# - the attitude gains c1..c4: 25 (the defaults) tracks the paper mission to 0.15 cm
#   but a 1 m step drives the commands to the rotor limits (0 and 260 rad/s) for good
#   and the vehicle tumbles; 15 holds 1 m steps with tilts up to 38.0-38.7 deg (limit
#   35 + 3 deg); 14 holds them within 36.9 deg, and 12 within 36.1 deg but tracks the
#   mission to 0.42-0.50 cm;
# - k_w = rotor_speed_gain: 40 1/s; with c = 14, 25 and 40 both hold the steps, 40
#   tracks better (0.31 cm against 0.34 cm at c = 15).
rotor_speed_loop: true
rotor_speed_gain: 40.0  # k_w [1/s]
c1: 14.0  # roll angle error gain [1/s]
c2: 14.0  # roll rate error gain [1/s]
c3: 14.0  # pitch angle error gain [1/s]
c4: 14.0  # pitch rate error gain [1/s]
# Drag-aware (equations.md §16): the external acceleration (drag, wind, mass error) from
# the accelerometer, low-passed at 20 rad/s, comes off the reference acceleration. On the
# paper mission in a 1 N mean wind with 0.3 m/s gusts: max error after the wind's onset
# 4.26 cm without it, 0.80 cm with it (0.67 cm at 50 rad/s); RMS 2.61 -> 0.52 cm.
disturbance_observer_bandwidth: 20.0  # rad/s

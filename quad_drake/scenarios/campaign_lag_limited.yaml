# The realistic campaign as it was before the motor-aware controller and the estimator
# (campaign_random_forests.yaml is today's): the small random-forest mission of
# random_forest.yaml, flown with OS4's motor lag and the lag-limited gains retuned for it
# (K_P = 1.55 1/s^2), in Dryden gusts, with a 5 % mass error and Gaussian noise on the true
# state the controller reads. Kept because it flies on the batched fast path (the sensors,
# the EKF and the observer do not yet): the batched tests and the campaign benchmark use it.
# Each run draws its own forest, gust and noise seeds from the campaign seed. Units: m, s,
# rad unless named.
scenario: random_forest
copy:
  # The rotors' 0.1196 s lag and the gain set retuned for it, from their one source.
  - {field: motor, scenario: paper_forest_motor_lag}
  - {field: controller, scenario: paper_forest_motor_lag}
runs: 100  # default of --runs
seed: 0  # default of --seed
variations:
  - field: forest.tree_count  # trunks in the 16 x 12 m map
    uniform: {low: 15, high: 30}
  - field: wind.gusts.intensity  # m/s, Dryden sigma_u, sigma_v, sigma_w (no mean wind)
    uniform: {low: [0.5, 0.5, 0.25], high: [1.0, 1.0, 0.5]}
  - field: model_error.mass  # the plant's mass / the controller's model of it
    uniform: {low: 0.95, high: 1.05}
  # A 100 Hz state estimate: 2 mm, 0.1 deg, 1 cm/s, 0.5 deg/s (1 sigma per axis).
  - {field: sensor_noise.period, value: 0.01}  # s
  - {field: sensor_noise.position_std, value: 0.002}  # m
  - {field: sensor_noise.attitude_std, value: 0.001745}  # rad
  - {field: sensor_noise.velocity_std, value: 0.01}  # m/s
  - {field: sensor_noise.rate_std, value: 0.008727}  # rad/s
  # The lag-limited position loop (K_P = 1.55 1/s^2) trails the reference by
  # up to 0.3-0.4 m when the drag of its own speed, which it does not model,
  # and the gusts push it: the 0.2 m margin of random_forest.yaml let it come
  # within 0.07 m of a trunk (40 runs), 0.3 m keeps at least 0.23 m.
  - {field: planner.safety_margin, value: 0.3}  # m beyond the 0.382 m vehicle radius
  # Its slowest hover poles (-0.54 1/s) need about 6 s to settle after arrival;
  # 2 s left final errors up to 18 cm.
  - {field: hold_time, value: 6.0}  # s
success:
  # Hover accuracy in these gusts with the lag-limited gains (20 runs of seed 0:
  # at most 4.8 cm); a collision or an aborted run always fails.
  max_final_error_m: 0.10  # m, |p - goal| at the end of the hold

# A Monte Carlo campaign (quad-drake campaign; quad_drake/campaign/config.py): the small
# random-forest mission of random_forest.yaml under real conditions. OS4's motor lag, Dryden
# gusts, a mass error, and a controller that knows its state only from the sensors the
# vehicle carries: the motor-aware controller (docs/equations.md §14, §16) flying on the
# error-state EKF (§15) fed by the IMU and the mocap (§13). Each run draws its own forest,
# gusts and sensor noise from the campaign seed. Units: m, s, rad unless named.
scenario: random_forest
copy:
  # The rotors' 0.1196 s lag and the motor-aware gains, from their one source.
  - {field: motor, scenario: paper_forest_motor_aware}
  - {field: controller, scenario: paper_forest_motor_aware}
runs: 200  # default of --runs
seed: 0  # default of --seed
# The sensors, the estimator and the observer are carried by the fused and modular
# backends only: each run flies alone, on the fused one.
backend: fused
variations:
  - field: forest.tree_count  # trunks in the 16 x 12 m map
    uniform: {low: 15, high: 30}
  - field: wind.gusts.intensity  # m/s, Dryden sigma_u, sigma_v, sigma_w (no mean wind)
    uniform: {low: [0.5, 0.5, 0.25], high: [1.0, 1.0, 0.5]}
  - field: model_error.mass  # the plant's mass / the controller's model of it
    uniform: {low: 0.95, high: 1.05}
  # The IMU (200 Hz, Kalibr's example ADIS16448 noise and bias walk) and the mocap (100 Hz,
  # 1 mm and 5 mrad of noise, 10 ms latency): their defaults (quad_drake/sensors/config.py).
  - {field: imu.enabled, value: true}
  - {field: mocap.enabled, value: true}
  - {field: estimator.enabled, value: true}  # the controller flies on the EKF's estimate
success:
  # Hover accuracy at the end of the 2 s hold; a collision or an aborted run always fails.
  max_final_error_m: 0.02  # m, |p - goal|

# A Monte Carlo campaign (quad-drake campaign; quad_drake/campaign/config.py) of online
# obstacle avoidance: the forests of campaign_random_forests.yaml (15-30 trunks in the
# 16 x 12 m map), each flown by random_forest_online.yaml's lidar and receding-horizon
# planner with no map given, under ideal conditions (the planner is judged, not the
# controller). Each run draws its own forest from the campaign seed. Units: m, s.
scenario: random_forest_online
runs: 200  # default of --runs
seed: 0  # default of --seed
# Each online mission has its own planner: every run flies alone, on the fused loop.
backend: fused
variations:
  - field: forest.tree_count  # trunks in the 16 x 12 m map
    uniform: {low: 15, high: 30}
success:
  # At the goal after the hold (a run that never arrived is farther); a collision or an
  # aborted run always fails.
  max_final_error_m: 0.05  # m, |p - goal|

# The random-forest mission of random_forest.yaml without its map: the vehicle knows only
# its start and goal, senses the trunks with a lidar (sensor:) and replans every 0.1 s on
# the map it builds in flight (planner.kind online, docs/equations.md §17). The known-map
# plan of the same forest is still computed, for the metrics' flight-time ratio only.
world:
  bounds:
    min: [0.0, 0.0, 0.0]  # m; the ground is z = 0
    max: [16.0, 12.0, 6.0]  # m
  # trees and boxes are generated from forest: below
forest:
  kind: random  # generate the obstacles from seed
  seed: 0  # np.random.default_rng seed
  tree_count: 15  # trunks in the 192 m^2 map (0.08 per m^2)
  radius: [0.2, 0.4]  # m, trunk radius range
  height: [8.0, 12.0]  # m, all taller than the 6 m map
  min_spacing: 1.0  # m between trunk surfaces
  box_count: 0  # rocks; box_size_min/max give their size range when > 0
  endpoint_clearance: 1.0  # m kept free round start and goal beyond the 0.582 m inflation
start: [2.5, 2.5, 1.0]  # m
goal: [13.5, 9.5, 1.5]  # m, 13.05 m from the start
yaw: 0.0  # rad
planner:
  kind: online  # the map is built in flight from the lidar's scans
  resolution: 0.25  # m; 65 x 49 x 25 cells (the known-map plan the flight is compared with)
  connectivity: 26  # diagonal moves: fewer condensed waypoints, so fewer rest-to-rest stops
  safety_margin: 0.2  # m, beyond the vehicle radius (0.382 m)
trajectory:
  average_speed: 2.0  # m/s, first guess for every segment
  max_acceleration: 1.0  # m/s^2
  speed_reduction: 0.8  # the paper's 80 % rule
hold_time: 2.0  # s of hover at the goal
sensor:  # a 360 x 90 deg lidar (quad_drake/sensors/config.py: RangeSensorConfig)
  max_range: 10.0  # m
  rate: 10.0  # Hz
  range_std: 0.01  # m
  dropout: 0.01
online:  # the receding-horizon planner (quad_drake/planning/online_config.py)
  rate: 10.0  # Hz, replans per second
  map_resolution: 0.1  # m; 161 x 121 x 61 cells
  timeout: 60.0  # s: a flight that has not arrived by then has failed

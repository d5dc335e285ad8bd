# A small seeded random forest for campaigns: 15 trunks scattered over a
# 16 x 12 m map, flown from near one corner to near the opposite one at low
# altitude. Every seed gives its own forest (quad-drake fly --seed N); the
# trunks are taller than the 6 m map, so the vehicle goes round them. Start
# and goal are always free; a forest without a path is a NoPathError. The
# numbers over seeds 0-49 are in README.md beside this file. Units: m, s, rad.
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
  resolution: 0.25  # m; 65 x 49 x 25 cells
  connectivity: 26  # diagonal moves: fewer condensed waypoints, so fewer rest-to-rest stops
  safety_margin: 0.2  # m, beyond the vehicle radius (0.382 m)
trajectory:
  average_speed: 2.0  # m/s, first guess for every segment
  max_acceleration: 1.0  # m/s^2
  speed_reduction: 0.8  # the paper's 80 % rule
hold_time: 2.0  # s of hover at the goal

# The paper forest (paper_forest.yaml, the same world, start, goal, planner and
# trajectory: a test checks that they match) flown with OS4's motor lag by the
# motor-aware controller: integral backstepping with the rotor-speed loop
# (docs/equations.md §14), which commands the motors through the lag's inverse, so it
# keeps the ideal-rotor position gains. Units: m, s, rad.
world:
  bounds:
    min: [-2.0, -2.0, 0.0]  # m; the ground is z = 0
    max: [28.0, 21.0, 12.0]  # m
  trees:  # vertical trunks from z = 0 up to height; all taller than the 12 m map
    # Tree line (windbreak) from the top edge of the map to the lower right:
    # 19 trunks 1.1 m apart, gaps between trunks <= 0.42 m (< 2 x 0.382 m vehicle
    # radius), so it is a wall even with safety_margin 0. The only way past it
    # is round its lower-right end at x > 26 m, beyond the goal's x = 25 m.
    - {x: 10.85, y: 21.58, radius: 0.33, height: 15}  # trees[0]
    - {x: 11.6, y: 20.94, radius: 0.41, height: 15}  # trees[1]
    - {x: 12.46, y: 20.25, radius: 0.34, height: 15}  # trees[2]
    - {x: 13.21, y: 19.56, radius: 0.31, height: 15}  # trees[3]
    - {x: 14.06, y: 18.87, radius: 0.41, height: 15}  # trees[4]
    - {x: 14.85, y: 18.16, radius: 0.34, height: 15}  # trees[5]
    - {x: 15.66, y: 17.49, radius: 0.3, height: 15}  # trees[6]
    - {x: 16.44, y: 16.84, radius: 0.32, height: 15}  # trees[7]
    - {x: 17.26, y: 16.2, radius: 0.35, height: 15}  # trees[8]
    - {x: 18.06, y: 15.49, radius: 0.31, height: 15}  # trees[9]
    - {x: 18.91, y: 14.85, radius: 0.37, height: 15}  # trees[10]
    - {x: 19.69, y: 14.13, radius: 0.42, height: 15}  # trees[11]
    - {x: 20.49, y: 13.5, radius: 0.37, height: 15}  # trees[12]
    - {x: 21.39, y: 12.82, radius: 0.36, height: 15}  # trees[13]
    - {x: 22.12, y: 12.06, radius: 0.42, height: 15}  # trees[14]
    - {x: 23.02, y: 11.4, radius: 0.39, height: 15}  # trees[15]
    - {x: 23.78, y: 10.71, radius: 0.37, height: 15}  # trees[16]
    - {x: 24.61, y: 10.11, radius: 0.41, height: 15}  # trees[17]
    - {x: 25.38, y: 9.37, radius: 0.38, height: 15}  # trees[18]
    # Scattered trees (positions drawn once, then frozen; at least 3.5 m
    # from each other and 2.5 m from start and goal).
    - {x: 0.8, y: 17.6, radius: 0.51, height: 16.1}  # trees[19]
    - {x: 24.1, y: 0.3, radius: 0.36, height: 17.5}  # trees[20]
    - {x: 20.7, y: 8.4, radius: 0.3, height: 16.9}  # trees[21]
    - {x: 6.1, y: 17.1, radius: 0.32, height: 14.1}  # trees[22]
    - {x: 6.7, y: 8.7, radius: 0.4, height: 14.5}  # trees[23]
    - {x: 15.6, y: 3.5, radius: 0.41, height: 17.4}  # trees[24]
    - {x: 10.1, y: 10.3, radius: 0.35, height: 13}  # trees[25]
    - {x: 21.6, y: 17.8, radius: 0.42, height: 17.1}  # trees[26]
    - {x: 26.6, y: 4.7, radius: 0.54, height: 17}  # trees[27]
    - {x: 4.8, y: 0.8, radius: 0.48, height: 15.3}  # trees[28]
    - {x: 21.9, y: 3.3, radius: 0.54, height: 14.5}  # trees[29]
    - {x: 10.2, y: 3, radius: 0.38, height: 14.4}  # trees[30]
    - {x: 2.3, y: 11.4, radius: 0.34, height: 14.3}  # trees[31]
    - {x: 0.2, y: 3.7, radius: 0.44, height: 15.2}  # trees[32]
    - {x: -0.7, y: 7.3, radius: 0.36, height: 15.5}  # trees[33]
    - {x: 11.1, y: 15.2, radius: 0.36, height: 15.8}  # trees[34]
  boxes:
    # A 6 m rock outcrop under the direct route past the tree line: the path
    # climbs over it (top at 6 m + inflation).
    - {center: [17.0, 5.5, 3.0], size: [4.0, 2.5, 6.0]}  # boxes[0]
start: [0.0, 0.0, 0.0]  # m, on the ground
goal: [25.0, 18.0, 10.0]  # m
yaw: 0.0  # rad, the pilot-given constant yaw reference
planner:
  resolution: 0.2  # m; 151 x 116 x 61 cells, raw path of 280 points
  connectivity: 6  # face neighbours: the Manhattan-like staircase of the paper (56 m)
  safety_margin: 0.2  # m, beyond the vehicle radius (0.382 m): inflation 0.582 m
trajectory:
  average_speed: 3.0  # m/s, first guess for every segment
  max_acceleration: 1.0  # m/s^2
  speed_reduction: 0.8  # the paper's 80 % rule
# OS4's dominant motor pole, -8.36 rad/s (equations.md §5.1): 0.1196 s from commanded
# to actual rotor speed. The controller models it (the vehicle's motor_time_constant)
# and reads the motors' speeds. Closed-loop hover poles: those of the same gains on
# ideal rotors plus four at -k_w = -40 1/s (the rotor-speed errors).
motor:
  time_constant: 0.1196  # s
controller: motor_aware  # quad_drake/gains/motor_aware.yaml

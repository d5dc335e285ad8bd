"""Small scenario files the tests write out: a 6 x 4 x 3 m map (ONE_TRUNK and WALL flown from
(1, 2, 1) to (5, 2, 1); HOP, an empty map, from (1, 1, 1) to (3.5, 2.5, 1.6)).

A test appends its own keys to one of these texts.
"""

#: One trunk (radius 0.3 m, axis at (3, 1)) beside the straight line.
ONE_TRUNK = """
world:
  bounds: {min: [0, 0, 0], max: [6, 4, 3]}
  trees: [{x: 3, y: 1, radius: 0.3, height: 3}]
start: [1, 2, 1]
goal: [5, 2, 1]
"""

#: A wall of boxes across the map: the planner proves there is no path.
WALL = """
world:
  bounds: {min: [0, 0, 0], max: [6, 4, 3]}
  boxes: [{center: [3, 2, 1.5], size: [0.4, 4, 3]}]
start: [1, 2, 1]
goal: [5, 2, 1]
"""


#: A short hop across the empty map with a yaw: a flight of a few seconds.
HOP = """
world: {bounds: {min: [0, 0, 0], max: [6, 4, 3]}}
start: [1, 1, 1]
goal: [3.5, 2.5, 1.6]
yaw: 0.3
hold_time: 0.5
planner: {resolution: 0.25}
trajectory: {average_speed: 1.0}
"""

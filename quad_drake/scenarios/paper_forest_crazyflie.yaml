# The paper's forest (paper_forest.yaml) scaled to the crazyflie airframe: every length
# times s = 0.171466 (its vehicle radius 0.0655 m over OS4's 0.382 m), speeds and
# times times sqrt(s) = 0.414084, accelerations as OS4's (Froude scaling,
# quad_drake.airframes.missions).
# Generated: python -m quad_drake.airframes.missions --write (do not edit by hand).
world:
  bounds:
    min: [-0.342932, -0.342932, 0.0]  # m
    max: [4.80105, 3.60079, 2.05759]  # m
  trees:
    - {x: 1.86041, y: 3.70024, radius: 0.0565838, height: 2.57199}  # trees[0]
    - {x: 1.98901, y: 3.5905, radius: 0.070301, height: 2.57199}  # trees[1]
    - {x: 2.13647, y: 3.47219, radius: 0.0582984, height: 2.57199}  # trees[2]
    - {x: 2.26507, y: 3.35387, radius: 0.0531545, height: 2.57199}  # trees[3]
    - {x: 2.41081, y: 3.23556, radius: 0.070301, height: 2.57199}  # trees[4]
    - {x: 2.54627, y: 3.11382, radius: 0.0582984, height: 2.57199}  # trees[5]
    - {x: 2.68516, y: 2.99894, radius: 0.0514398, height: 2.57199}  # trees[6]
    - {x: 2.8189, y: 2.88749, radius: 0.0548691, height: 2.57199}  # trees[7]
    - {x: 2.9595, y: 2.77775, radius: 0.0600131, height: 2.57199}  # trees[8]
    - {x: 3.09668, y: 2.65601, radius: 0.0531545, height: 2.57199}  # trees[9]
    - {x: 3.24242, y: 2.54627, radius: 0.0634424, height: 2.57199}  # trees[10]
    - {x: 3.37616, y: 2.42281, radius: 0.0720157, height: 2.57199}  # trees[11]
    - {x: 3.51334, y: 2.31479, radius: 0.0634424, height: 2.57199}  # trees[12]
    - {x: 3.66766, y: 2.19819, radius: 0.0617277, height: 2.57199}  # trees[13]
    - {x: 3.79283, y: 2.06788, radius: 0.0720157, height: 2.57199}  # trees[14]
    - {x: 3.94715, y: 1.95471, radius: 0.0668717, height: 2.57199}  # trees[15]
    - {x: 4.07746, y: 1.8364, radius: 0.0634424, height: 2.57199}  # trees[16]
    - {x: 4.21978, y: 1.73352, radius: 0.070301, height: 2.57199}  # trees[17]
    - {x: 4.35181, y: 1.60664, radius: 0.0651571, height: 2.57199}  # trees[18]
    - {x: 0.137173, y: 3.0178, radius: 0.0874476, height: 2.7606}  # trees[19]
    - {x: 4.13233, y: 0.0514398, radius: 0.0617277, height: 3.00065}  # trees[20]
    - {x: 3.54935, y: 1.44031, radius: 0.0514398, height: 2.89777}  # trees[21]
    - {x: 1.04594, y: 2.93207, radius: 0.0548691, height: 2.41767}  # trees[22]
    - {x: 1.14882, y: 1.49175, radius: 0.0685864, height: 2.48626}  # trees[23]
    - {x: 2.67487, y: 0.600131, radius: 0.070301, height: 2.98351}  # trees[24]
    - {x: 1.73181, y: 1.7661, radius: 0.0600131, height: 2.22906}  # trees[25]
    - {x: 3.70366, y: 3.05209, radius: 0.0720157, height: 2.93207}  # trees[26]
    - {x: 4.56099, y: 0.80589, radius: 0.0925916, height: 2.91492}  # trees[27]
    - {x: 0.823037, y: 0.137173, radius: 0.0823037, height: 2.62343}  # trees[28]
    - {x: 3.7551, y: 0.565838, radius: 0.0925916, height: 2.48626}  # trees[29]
    - {x: 1.74895, y: 0.514398, radius: 0.0651571, height: 2.46911}  # trees[30]
    - {x: 0.394372, y: 1.95471, radius: 0.0582984, height: 2.45196}  # trees[31]
    - {x: 0.0342932, y: 0.634424, radius: 0.075445, height: 2.60628}  # trees[32]
    - {x: -0.120026, y: 1.2517, radius: 0.0617277, height: 2.65772}  # trees[33]
    - {x: 1.90327, y: 2.60628, radius: 0.0617277, height: 2.70916}  # trees[34]
  boxes:
    - {center: [2.91492, 0.943063, 0.514398], size: [0.685864, 0.428665, 1.0288]}  # boxes[0]
start: [0.0, 0.0, 0.0]  # m
goal: [4.28665, 3.08639, 1.71466]  # m
yaw: 0.0  # rad
planner:
  resolution: 0.0342932  # m (the same grid as OS4's)
  connectivity: 6
  safety_margin: 0.0342932  # m, beyond the vehicle radius
trajectory:
  average_speed: 1.24225  # m/s
  max_acceleration: 1.0  # m/s^2, as OS4's
  speed_reduction: 0.8
hold_time: 2.07042  # s
simulator:
  integration_scheme: runge_kutta3
  accuracy: 1.71466e-05  # OS4's times s
  max_step_size: 0.05  # s
vehicle: crazyflie  # quad_drake/airframes/crazyflie.yaml
controller: tuned_crazyflie  # quad-drake tune --vehicle crazyflie

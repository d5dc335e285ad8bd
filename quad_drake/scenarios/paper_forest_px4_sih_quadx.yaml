# The paper's forest (paper_forest.yaml) scaled to the px4_sih_quadx airframe: every length
# times s = 0.961823 (its vehicle radius 0.367416 m over OS4's 0.382 m), speeds and
# times times sqrt(s) = 0.980726, accelerations as OS4's (Froude scaling,
# quad_drake.airframes.missions).
# Generated: python -m quad_drake.airframes.missions --write (do not edit by hand).
world:
  bounds:
    min: [-1.92365, -1.92365, 0.0]  # m
    max: [26.931, 20.1983, 11.5419]  # m
  trees:
    - {x: 10.4358, y: 20.7561, radius: 0.317402, height: 14.4273}  # trees[0]
    - {x: 11.1571, y: 20.1406, radius: 0.394347, height: 14.4273}  # trees[1]
    - {x: 11.9843, y: 19.4769, radius: 0.32702, height: 14.4273}  # trees[2]
    - {x: 12.7057, y: 18.8133, radius: 0.298165, height: 14.4273}  # trees[3]
    - {x: 13.5232, y: 18.1496, radius: 0.394347, height: 14.4273}  # trees[4]
    - {x: 14.2831, y: 17.4667, radius: 0.32702, height: 14.4273}  # trees[5]
    - {x: 15.0621, y: 16.8223, radius: 0.288547, height: 14.4273}  # trees[6]
    - {x: 15.8124, y: 16.1971, radius: 0.307783, height: 14.4273}  # trees[7]
    - {x: 16.6011, y: 15.5815, radius: 0.336638, height: 14.4273}  # trees[8]
    - {x: 17.3705, y: 14.8986, radius: 0.298165, height: 14.4273}  # trees[9]
    - {x: 18.1881, y: 14.2831, radius: 0.355874, height: 14.4273}  # trees[10]
    - {x: 18.9383, y: 13.5906, radius: 0.403966, height: 14.4273}  # trees[11]
    - {x: 19.7077, y: 12.9846, radius: 0.355874, height: 14.4273}  # trees[12]
    - {x: 20.5734, y: 12.3306, radius: 0.346256, height: 14.4273}  # trees[13]
    - {x: 21.2755, y: 11.5996, radius: 0.403966, height: 14.4273}  # trees[14]
    - {x: 22.1412, y: 10.9648, radius: 0.375111, height: 14.4273}  # trees[15]
    - {x: 22.8721, y: 10.3011, radius: 0.355874, height: 14.4273}  # trees[16]
    - {x: 23.6705, y: 9.72403, radius: 0.394347, height: 14.4273}  # trees[17]
    - {x: 24.4111, y: 9.01228, radius: 0.365493, height: 14.4273}  # trees[18]
    - {x: 0.769458, y: 16.9281, radius: 0.49053, height: 15.4853}  # trees[19]
    - {x: 23.1799, y: 0.288547, radius: 0.346256, height: 16.8319}  # trees[20]
    - {x: 19.9097, y: 8.07931, radius: 0.288547, height: 16.2548}  # trees[21]
    - {x: 5.86712, y: 16.4472, radius: 0.307783, height: 13.5617}  # trees[22]
    - {x: 6.44421, y: 8.36786, radius: 0.384729, height: 13.9464}  # trees[23]
    - {x: 15.0044, y: 3.36638, radius: 0.394347, height: 16.7357}  # trees[24]
    - {x: 9.71441, y: 9.90677, radius: 0.336638, height: 12.5037}  # trees[25]
    - {x: 20.7754, y: 17.1204, radius: 0.403966, height: 16.4472}  # trees[26]
    - {x: 25.5845, y: 4.52057, radius: 0.519384, height: 16.351}  # trees[27]
    - {x: 4.61675, y: 0.769458, radius: 0.461675, height: 14.7159}  # trees[28]
    - {x: 21.0639, y: 3.17402, radius: 0.519384, height: 13.9464}  # trees[29]
    - {x: 9.81059, y: 2.88547, radius: 0.365493, height: 13.8502}  # trees[30]
    - {x: 2.21219, y: 10.9648, radius: 0.32702, height: 13.7541}  # trees[31]
    - {x: 0.192365, y: 3.55874, radius: 0.423202, height: 14.6197}  # trees[32]
    - {x: -0.673276, y: 7.02131, radius: 0.346256, height: 14.9083}  # trees[33]
    - {x: 10.6762, y: 14.6197, radius: 0.346256, height: 15.1968}  # trees[34]
  boxes:
    - {center: [16.351, 5.29003, 2.88547], size: [3.84729, 2.40456, 5.77094]}  # boxes[0]
start: [0.0, 0.0, 0.0]  # m
goal: [24.0456, 17.3128, 9.61823]  # m
yaw: 0.0  # rad
planner:
  resolution: 0.192365  # m (the same grid as OS4's)
  connectivity: 6
  safety_margin: 0.192365  # m, beyond the vehicle radius
trajectory:
  average_speed: 2.94218  # m/s
  max_acceleration: 1.0  # m/s^2, as OS4's
  speed_reduction: 0.8
hold_time: 4.90363  # s
simulator:
  integration_scheme: runge_kutta3
  accuracy: 9.61823e-05  # OS4's times s
  max_step_size: 0.05  # s
vehicle: px4_sih_quadx  # quad_drake/airframes/px4_sih_quadx.yaml
controller: tuned_px4_sih_quadx  # quad-drake tune --vehicle px4_sih_quadx

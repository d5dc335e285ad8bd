# The paper's forest (paper_forest.yaml) scaled to the hummingbird airframe: every length
# times s = 0.706806 (its vehicle radius 0.27 m over OS4's 0.382 m), speeds and
# times times sqrt(s) = 0.840718, accelerations as OS4's (Froude scaling,
# quad_drake.airframes.missions).
# Generated: python -m quad_drake.airframes.missions --write (do not edit by hand).
world:
  bounds:
    min: [-1.41361, -1.41361, 0.0]  # m
    max: [19.7906, 14.8429, 8.48168]  # m
  trees:
    - {x: 7.66885, y: 15.2529, radius: 0.233246, height: 10.6021}  # trees[0]
    - {x: 8.19895, y: 14.8005, radius: 0.289791, height: 10.6021}  # trees[1]
    - {x: 8.80681, y: 14.3128, radius: 0.240314, height: 10.6021}  # trees[2]
    - {x: 9.33691, y: 13.8251, radius: 0.21911, height: 10.6021}  # trees[3]
    - {x: 9.9377, y: 13.3374, radius: 0.289791, height: 10.6021}  # trees[4]
    - {x: 10.4961, y: 12.8356, radius: 0.240314, height: 10.6021}  # trees[5]
    - {x: 11.0686, y: 12.362, radius: 0.212042, height: 10.6021}  # trees[6]
    - {x: 11.6199, y: 11.9026, radius: 0.226178, height: 10.6021}  # trees[7]
    - {x: 12.1995, y: 11.4503, radius: 0.247382, height: 10.6021}  # trees[8]
    - {x: 12.7649, y: 10.9484, radius: 0.21911, height: 10.6021}  # trees[9]
    - {x: 13.3657, y: 10.4961, radius: 0.261518, height: 10.6021}  # trees[10]
    - {x: 13.917, y: 9.98717, radius: 0.296859, height: 10.6021}  # trees[11]
    - {x: 14.4825, y: 9.54188, radius: 0.261518, height: 10.6021}  # trees[12]
    - {x: 15.1186, y: 9.06126, radius: 0.25445, height: 10.6021}  # trees[13]
    - {x: 15.6346, y: 8.52408, radius: 0.296859, height: 10.6021}  # trees[14]
    - {x: 16.2707, y: 8.05759, radius: 0.275654, height: 10.6021}  # trees[15]
    - {x: 16.8079, y: 7.5699, radius: 0.261518, height: 10.6021}  # trees[16]
    - {x: 17.3945, y: 7.14581, radius: 0.289791, height: 10.6021}  # trees[17]
    - {x: 17.9387, y: 6.62277, radius: 0.268586, height: 10.6021}  # trees[18]
    - {x: 0.565445, y: 12.4398, radius: 0.360471, height: 11.3796}  # trees[19]
    - {x: 17.034, y: 0.212042, radius: 0.25445, height: 12.3691}  # trees[20]
    - {x: 14.6309, y: 5.93717, radius: 0.212042, height: 11.945}  # trees[21]
    - {x: 4.31152, y: 12.0864, radius: 0.226178, height: 9.96597}  # trees[22]
    - {x: 4.7356, y: 6.14921, radius: 0.282723, height: 10.2487}  # trees[23]
    - {x: 11.0262, y: 2.47382, radius: 0.289791, height: 12.2984}  # trees[24]
    - {x: 7.13874, y: 7.2801, radius: 0.247382, height: 9.18848}  # trees[25]
    - {x: 15.267, y: 12.5812, radius: 0.296859, height: 12.0864}  # trees[26]
    - {x: 18.801, y: 3.32199, radius: 0.381675, height: 12.0157}  # trees[27]
    - {x: 3.39267, y: 0.565445, radius: 0.339267, height: 10.8141}  # trees[28]
    - {x: 15.4791, y: 2.33246, radius: 0.381675, height: 10.2487}  # trees[29]
    - {x: 7.20942, y: 2.12042, radius: 0.268586, height: 10.178}  # trees[30]
    - {x: 1.62565, y: 8.05759, radius: 0.240314, height: 10.1073}  # trees[31]
    - {x: 0.141361, y: 2.61518, radius: 0.310995, height: 10.7435}  # trees[32]
    - {x: -0.494764, y: 5.15969, radius: 0.25445, height: 10.9555}  # trees[33]
    - {x: 7.84555, y: 10.7435, radius: 0.25445, height: 11.1675}  # trees[34]
  boxes:
    - {center: [12.0157, 3.88743, 2.12042], size: [2.82723, 1.76702, 4.24084]}  # boxes[0]
start: [0.0, 0.0, 0.0]  # m
goal: [17.6702, 12.7225, 7.06806]  # m
yaw: 0.0  # rad
planner:
  resolution: 0.141361  # m (the same grid as OS4's)
  connectivity: 6
  safety_margin: 0.141361  # m, beyond the vehicle radius
trajectory:
  average_speed: 2.52215  # m/s
  max_acceleration: 1.0  # m/s^2, as OS4's
  speed_reduction: 0.8
hold_time: 4.20359  # s
simulator:
  integration_scheme: runge_kutta3
  accuracy: 7.06806e-05  # OS4's times s
  max_step_size: 0.05  # s
vehicle: hummingbird  # quad_drake/airframes/hummingbird.yaml
controller: tuned_hummingbird  # quad-drake tune --vehicle hummingbird

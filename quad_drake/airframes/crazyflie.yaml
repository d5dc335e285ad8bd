# Bitcraze Crazyflie 2.x (27 g class, brushed motors, 45 mm propellers): an X frame.
# QuadrotorParams fields, SI units. Main source: RotorPy 3.0.0's identified parameters,
# rotorpy/vehicles/crazyflie_params.py ("RotorPy" below), which cite Forster 2015,
# "System Identification of the Crazyflie 2.0 Nano Quadrocopter" (ETH Zurich), and
# Eschmann et al. 2024, "Data-Driven System Identification of Quadrotors Subject to Motor
# Delays" (arXiv 2404.07837).
mass: 0.03  # kg; RotorPy 'mass'
arm_length: 0.043  # m; RotorPy d, the hub distance ('rotor_pos' = d (+-0.7071, +-0.7071, 0))
# kg m^2; the diagonal of Forster 2015's identified inertia as in CrazyS
# (gsilano/CrazyS rotors_description/urdf/crazyflie2.xacro: ixx = iyy = 1.657171e-5,
# izz = 2.9261652e-5). Not RotorPy's 1.43e-5, 1.43e-5, 2.89e-5: with Izz > Ixx + Iyy
# (2.89e-5 > 2.86e-5) that set breaks the triangle inequality of a rigid body.
Ixx: 1.657171e-5  # kg m^2; Forster 2015 via CrazyS crazyflie2.xacro ixx
Iyy: 1.657171e-5  # kg m^2; CrazyS crazyflie2.xacro iyy (= ixx there)
Izz: 2.9261652e-5  # kg m^2; Forster 2015 via CrazyS crazyflie2.xacro izz
# kg m^2; RotorPy has no rotor inertia. Crazyflow 0.4's first_principles/params.toml
# [cf2x_L250] prop_inertia = 34.52e-9 (its own note: "TODO seems off"). Cross-check: CrazyS
# models each rotor as a 0.5 g cuboid 22.5 x 7 x 3 mm, Jzz = m (x^2 + y^2) / 12 = 2.3e-8,
# the same order.
Jr: 3.452e-8
Kf: 2.3e-8  # N s^2; RotorPy 'k_eta' (14.5 g of thrust at 2500 rad/s)
Km: 7.8e-10  # N m s^2; RotorPy 'k_m' (its note: "mostly made up")
min_rotor_speed: 0.0  # rad/s; RotorPy 'rotor_speed_min'
max_rotor_speed: 2500.0  # rad/s; RotorPy 'rotor_speed_max'
gravity: 9.81  # m/s^2; RotorPy's Multirotor (rotorpy/vehicles/multirotor.py, self.g)
propeller_radius: 0.0225  # m; CrazyS crazyflie2.xacro radius_rotor (45 mm propellers)
# deg from +x_B towards +y_B, in Bitcraze's motor order: M1 front-right, M2 rear-right,
# M3 rear-left, M4 front-left (clockwise seen from above). Bitcraze crazyflie-firmware
# src/modules/src/power_distribution_quadrotor.c (powerDistributionForceTorque: M1, M2 take
# -roll, M2, M3 +pitch) and Crazyflow 0.4's drones/cf2x_L250.xml (motor0..3 sites).
# RotorPy numbers the same rotors from front-left: r1 FL, r2 FR, r3 RR, r4 RL.
rotor_angles: [-45.0, -135.0, 135.0, 45.0]
# +1 clockwise seen from above: M1 and M3 counterclockwise, M2 and M4 clockwise (the
# firmware's yaw signs -, +, -, +; CrazyS crazyflie2.xacro: front-right ccw, back-right cw;
# RotorPy 'rotor_directions' [1, -1, 1, -1] for FL, FR, RR, RL: the same spins).
rotor_spins: [-1, 1, -1, 1]
motor_time_constant: 0.072  # s; RotorPy 'tau_m' (Eschmann et al. 2024)
aero:
  drag_x: 0.0  # kg/m; RotorPy 'c_Dx'
  drag_y: 0.0  # kg/m; RotorPy 'c_Dy'
  drag_z: 0.0  # kg/m; RotorPy 'c_Dz'
  rotor_drag_inplane: 10.2506e-7  # kg/rad; RotorPy 'k_d'
  rotor_drag_axial: 7.553e-7  # kg/rad; RotorPy 'k_z'
  translational_lift: 0.0  # kg/m; RotorPy 'k_h'
  flapping: 0.0  # kg m/rad; RotorPy 'k_flap'

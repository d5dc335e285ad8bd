# AscTec Hummingbird (500 g class, 8-inch propellers) as RotorPy 3.0.0 identifies it:
# rotorpy/vehicles/hummingbird_params.py ("RotorPy" below; it cites Neeley's UNM thesis,
# digitalrepository.unm.edu ece_etds 1189, and IEEE 7991501). QuadrotorParams fields, SI.
# RotorPy flies it as an X (below); the real airframe is a "+" (front, left, back, right
# in ethz-asl rotors_simulator rotors_description/urdf/hummingbird.xacro, front and back
# clockwise): `vehicle: {airframe: hummingbird, rotor_angles: [0, 90, 180, -90],
# rotor_spins: [1, -1, 1, -1]}` flies that layout with the same numbers.
mass: 0.5  # kg; RotorPy 'mass'
arm_length: 0.17  # m; RotorPy d ('rotor_pos' = d (+-0.7071, +-0.7071, 0)), rotors_simulator 0.17
Ixx: 3.65e-3  # kg m^2; RotorPy 'Ixx'
Iyy: 3.68e-3  # kg m^2; RotorPy 'Iyy'
Izz: 7.03e-3  # kg m^2; RotorPy 'Izz'
# kg m^2; estimate (RotorPy has none): the 9 g rotor of rotors_simulator's hummingbird.xacro
# (mass_rotor) as a uniform bar of the propeller's diameter 2 R = 0.2 m (RotorPy
# 'rotor_radius' 0.10) and 15 mm chord: Jr = m ((2R)^2 + c^2) / 12 = 0.009 (0.04 + 2.25e-4)
# / 12 = 3.02e-5, an upper bound (a blade's mass sits near the hub). rotors_simulator's own
# cuboid takes the radius as the length: 7.7e-6.
Jr: 3.02e-5
Kf: 5.57e-6  # N s^2; RotorPy 'k_eta'
Km: 1.36e-7  # N m s^2; RotorPy 'k_m'
min_rotor_speed: 0.0  # rad/s; RotorPy 'rotor_speed_min'
max_rotor_speed: 1500.0  # rad/s; RotorPy 'rotor_speed_max'
gravity: 9.81  # m/s^2; RotorPy's Multirotor (rotorpy/vehicles/multirotor.py, self.g)
propeller_radius: 0.10  # m; RotorPy 'rotor_radius'
# deg from +x_B towards +y_B, RotorPy's order and positions: r1 (+d, +d) front-left,
# r2 (+d, -d) front-right, r3 (-d, -d) rear-right, r4 (-d, +d) rear-left.
rotor_angles: [45.0, -45.0, -135.0, 135.0]
# +1 clockwise seen from above = RotorPy 'rotor_directions' [1, -1, 1, -1] (its yaw moment
# is rotor_dir k_m w^2 along +z_B, z up: +1 reacts as a clockwise rotor does).
rotor_spins: [1, -1, 1, -1]
motor_time_constant: 0.005  # s; RotorPy 'tau_m'
aero:
  drag_x: 0.5e-2  # kg/m; RotorPy 'c_Dx'
  drag_y: 0.5e-2  # kg/m; RotorPy 'c_Dy'
  drag_z: 1.0e-2  # kg/m; RotorPy 'c_Dz'
  rotor_drag_inplane: 1.19e-4  # kg/rad; RotorPy 'k_d' (its note: 10x below the 1e-3 it found too large)
  rotor_drag_axial: 2.32e-4  # kg/rad; RotorPy 'k_z'
  translational_lift: 3.39e-3  # kg/m; RotorPy 'k_h'
  flapping: 0.0  # kg m/rad; RotorPy 'k_flap'

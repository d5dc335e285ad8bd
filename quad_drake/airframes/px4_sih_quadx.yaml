# PX4's simulation-in-hardware quad-X (1 kg, 500 mm class) as RotorPy 3.0.0 parameterizes it:
# rotorpy/vehicles/px4_sihsim_quadx_params.py ("RotorPy" below, "10040_sihsim_quadx preset
# aligned with PX4 SIH parameters"), whose SIH_* values are PX4's defaults
# (PX4-Autopilot src/modules/simulation/simulator_sih/sih_params.c). QuadrotorParams fields, SI.
mass: 1.0  # kg; RotorPy 'mass' = SIH_MASS
# m; RotorPy 'rotor_pos' = d (+-1, +-1, 0) with d = 0.17 m: the hub distance d sqrt(2). PX4's
# SIH itself has lever arms SIH_L_ROLL = SIH_L_PITCH = 0.2 m (hubs at 0.283 m); RotorPy's
# numbers are kept so that both simulators fly the same vehicle.
arm_length: 0.2404163056034262
Ixx: 0.025  # kg m^2; RotorPy 'Ixx' = SIH_IXX
Iyy: 0.025  # kg m^2; RotorPy 'Iyy' = SIH_IYY
Izz: 0.030  # kg m^2; RotorPy 'Izz' = SIH_IZZ
# kg m^2; 0: PX4's SIH has no rotor inertia (sih.cpp generate_force_and_torques: thrust,
# SIH_Q_MAX torque and the SIH_KDW damper only) and RotorPy none, so 0 is the model both fly.
Jr: 0.0
Kf: 5.0e-6  # N s^2; RotorPy 'k_eta' = SIH_T_MAX / w_max^2 = 5 N / (1000 rad/s)^2
Km: 1.0e-7  # N m s^2; RotorPy 'k_m' = SIH_Q_MAX / w_max^2 = 0.1 N m / (1000 rad/s)^2
min_rotor_speed: 0.0  # rad/s; RotorPy 'rotor_speed_min' (zero throttle)
max_rotor_speed: 1000.0  # rad/s; RotorPy 'rotor_speed_max' (full throttle)
gravity: 9.81  # m/s^2; RotorPy's Multirotor (rotorpy/vehicles/multirotor.py, self.g)
# m; assumption (neither source gives one): a 10-inch propeller, the 1045 of the Holybro X500
# (Crazyflow 0.4 drones/hb_x500.xml); adjacent hubs are 0.34 m apart, so the discs clear.
propeller_radius: 0.127
# deg from +x_B towards +y_B, PX4's quad-X motor order (src/lib/mixer/MultirotorMixer/
# geometries/quad_x.toml; the airframe reference's "Quadrotor x"): 1 front-right, 2 rear-left,
# 3 front-left, 4 rear-right; RotorPy's 'rotor_pos' r1..r4 are the same.
rotor_angles: [-45.0, 135.0, 45.0, -135.0]
# +1 clockwise seen from above: 1 and 2 counterclockwise, 3 and 4 clockwise (quad_x.toml
# "CCW", "CCW", default "CW"; RotorPy 'rotor_directions' [-1, -1, 1, 1], "+ CW, - CCW").
rotor_spins: [-1, -1, 1, 1]
motor_time_constant: 0.05  # s; RotorPy 'tau_m' = SIH_T_TAU
aero:
  drag_x: 1.0e-2  # kg/m; RotorPy 'c_Dx' (PX4's SIH has a linear SIH_KDV drag instead)
  drag_y: 1.0e-2  # kg/m; RotorPy 'c_Dy'
  drag_z: 1.0e-2  # kg/m; RotorPy 'c_Dz'
  rotor_drag_inplane: 0.0  # kg/rad; RotorPy 'k_d'
  rotor_drag_axial: 0.0  # kg/rad; RotorPy 'k_z'
  translational_lift: 0.0  # kg/m; RotorPy 'k_h'
  flapping: 0.0  # kg m/rad; RotorPy 'k_flap'

# OS4 (EPFL ASL, Bouabdallah and Becker 2005-07): the "+" quadrotor of the paper and the
# QuadrotorParams defaults (docs/equations.md §5.1). QuadrotorParams fields, SI units.
# Sources: the OS4 simulator's glob.m (packaged in github cnpcshangbo/OS4_FOC), the
# "OS4 Quadrotor simulator.pdf" manual V1.1 (2006) and systema.mdl.
mass: 0.53  # kg; glob.m "Total mass"
arm_length: 0.232  # m; glob.m "Arm length"
Ixx: 6.228e-3  # kg m^2; glob.m "Inertia components"
Iyy: 6.228e-3  # kg m^2; glob.m
Izz: 1.121e-2  # kg m^2; glob.m
Jr: 6.01e-5  # kg m^2; glob.m "Rotor inertia": propeller 6e-5 + motor 4e-7 / gear ratio 4
Kf: 3.13e-5  # N s^2; glob.m "thrust factor in hover"
Km: 7.5e-7  # N m s^2; glob.m "drag factor in hover"
min_rotor_speed: 0.0  # rad/s; assumption: rotors do not reverse, no idle speed published
max_rotor_speed: 260.0  # rad/s; simulator manual V1.1: maximum propeller speed
gravity: 9.806  # m/s^2; glob.m
# m; assumption: no propeller size is published; 0.15 m is the largest that fits the
# 0.232 m "+" without adjacent discs overlapping (rotor spacing sqrt(2) l = 0.328 m).
propeller_radius: 0.15
# deg from +x_B towards +y_B: "+" frame, 1 front, 2 right, 3 rear, 4 left
# (Bouabdallah 2007, Fig. 1; equations.md §1.1).
rotor_angles: [0.0, -90.0, 180.0, 90.0]
# +1 clockwise seen from above: rotors 1 and 3 clockwise, 2 and 4 counterclockwise
# (equations.md §1.1; the yaw row of OS4's U2bin.m).
rotor_spins: [1, -1, 1, -1]
# s; the dominant pole of the motor + driver model, -8.36 rad/s (systema.mdl, block
# "MOTOR DYNAMICS"): 1/8.36 s (equations.md §5.1, §8.5).
motor_time_constant: 0.1196
aero:  # none identified for OS4 (equations.md §5.1): the paper's model has no aerodynamics
  drag_x: 0.0  # kg/m; none (the paper's model)
  drag_y: 0.0  # kg/m; none
  drag_z: 0.0  # kg/m; none
  rotor_drag_inplane: 0.0  # kg/rad; none
  rotor_drag_axial: 0.0  # kg/rad; none
  translational_lift: 0.0  # kg/m; none
  flapping: 0.0  # kg m/rad; none

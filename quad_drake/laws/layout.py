"""The parameter vectors the laws read: the vehicle's and the backstepping gains'.

Laws take parameters as flat sequences of floats (and switches as ints) so
that the same source runs on Python scalars and compiled with numba; this
module names the indices and builds the vectors from the dataclasses.
"""

from __future__ import annotations

import dataclasses
import math

__all__ = ["vehicle_vector", "gain_vector", "backstepping_switches"]

# Vehicle: physical constants, the rotor-speed limits, derived accelerations.
V_MASS, V_GRAVITY, V_ARM, V_IXX, V_IYY, V_IZZ, V_JR, V_KF, V_KM = range(9)
V_LO, V_HI = 9, 10  # min_rotor_speed^2, max_rotor_speed^2 [(rad/s)^2]
V_A_MAX, V_A_MIN = 11, 12  # max and min thrust / mass [m/s^2]
# Rotor geometry, in the airframe's own rotor order: hub positions x_i, y_i [m] in the
# body frame and spins (+1 clockwise seen from above, -1 counterclockwise).
V_ROTOR_X, V_ROTOR_Y, V_SPIN = 13, 17, 21
# The aerodynamic coefficients, in AeroCoefficients' field order (quad_drake.params).
V_AERO = 25
A_DRAG_X, A_DRAG_Y, A_DRAG_Z, A_ROTOR_DRAG_INPLANE, A_ROTOR_DRAG_AXIAL, A_LIFT, A_FLAP = range(7)
# The mixing matrix M (equations.md §1.3) on unit arms, per rotor: U2 = Kf sum ROLL_i w_i^2
# with ROLL_i = y_i / l, U3 = Kf sum PITCH_i w_i^2 with PITCH_i = -x_i / l (dimensionless).
V_ROLL_ARM, V_PITCH_ARM = 32, 36
# The desaturating mixer's frame (§3.1): the body frame turned about z_B by rotor 1's azimuth
# alpha, in which the rotors lie on the axes (a "+"): cos alpha, sin alpha, and each rotor's
# ROLL and PITCH coefficients in that frame (exactly -1, 0 or 1).
V_MIX_COS, V_MIX_SIN = 40, 41
V_MIX_ROLL, V_MIX_PITCH = 42, 46
# 1 when any aerodynamic coefficient is nonzero: the plant evaluates laws.aero (§11).
V_AERO_ON = 50
# The rotors' identified first-order lag [s] (QuadrotorParams.motor_time_constant): the
# rotor-speed loop's model of its motors (laws.rotor_loop).
V_MOTOR_TAU = 51
N_VEHICLE = 52

# Backstepping gains: per channel (x, y, z, roll, pitch, yaw) the products of
# equations.md §2.1 (*): c_a, lambda, 1 - c_a^2 + lambda, c_a + c_b, c_a lambda.
G_CHANNELS = 0
G_PER_CHANNEL = 5
G_WN, G_ZETA, G_MIN_VERTICAL, G_TAN_TILT = 30, 31, 32, 33
G_ROTOR_GAIN = 34  # the rotor-speed loop's error gain k_w [1/s]
N_GAINS = 35
AXES = ("x", "y", "z", "roll", "pitch", "yaw")

# Backstepping switches (ints).
S_PAPER_FAITHFUL, S_DERIVATIVES, S_HEADING_MEASURED, S_MIXER_CLIP = 0, 1, 2, 3
S_GYRO, S_ANTI_WINDUP, S_ROTOR_LOOP = 4, 5, 6
N_SWITCHES = 7
DERIVATIVES_ZERO, DERIVATIVES_FILTER, DERIVATIVES_FLATNESS = 0, 1, 2
DERIVATIVE_MODES = {
    "zero": DERIVATIVES_ZERO,
    "filter": DERIVATIVES_FILTER,
    "flatness": DERIVATIVES_FLATNESS,
}


def vehicle_vector(p) -> tuple:
    """The vehicle vector of QuadrotorParams ``p`` (a tuple of N_VEHICLE floats)."""
    v = [0.0] * N_VEHICLE
    v[V_MASS], v[V_GRAVITY], v[V_ARM] = p.mass, p.gravity, p.arm_length
    v[V_IXX], v[V_IYY], v[V_IZZ], v[V_JR] = p.Ixx, p.Iyy, p.Izz, p.Jr
    v[V_KF], v[V_KM] = p.Kf, p.Km
    v[V_LO], v[V_HI] = p.min_rotor_speed**2, p.max_rotor_speed**2
    v[V_A_MAX] = p.max_thrust() / p.mass
    v[V_A_MIN] = 4.0 * p.Kf * p.min_rotor_speed**2 / p.mass
    for i, (angle, spin) in enumerate(zip(p.rotor_angles, p.rotor_spins)):
        v[V_ROTOR_X + i], v[V_ROTOR_Y + i] = _on_axis(p.arm_length, angle)
        v[V_SPIN + i] = spin
    v[V_AERO : V_AERO + 7] = [getattr(p.aero, f.name) for f in dataclasses.fields(p.aero)]
    v[V_AERO_ON] = float(any(c != 0 for c in v[V_AERO : V_AERO + 7]))
    v[V_MOTOR_TAU] = p.motor_time_constant
    alpha = p.rotor_angles[0]
    v[V_MIX_COS], v[V_MIX_SIN] = _on_axis(1.0, alpha)
    for i, angle in enumerate(p.rotor_angles):
        x, y = _on_axis(1.0, angle)
        v[V_ROLL_ARM + i], v[V_PITCH_ARM + i] = y, -x
        # A symmetric quad's rotors are 90 deg apart (QuadrotorParams.validate), so each
        # lies on an axis of the mixer's frame: the quarter turns round exactly.
        x, y = _on_axis(1.0, 90.0 * round((angle - alpha) / 90.0))
        v[V_MIX_ROLL + i], v[V_MIX_PITCH + i] = y, -x
    return tuple(float(x) for x in v)


def _on_axis(radius: float, angle_deg: float) -> tuple:
    """(x, y) [m] of a hub at ``radius`` and azimuth ``angle_deg`` [deg].

    Whole quarter turns are exact, so multiples of 90 deg land exactly on the
    axes (cos 90 deg would otherwise be 6e-17, not 0) and the diagonals of an
    X frame have |x| = |y| = radius sqrt(1/2) exactly (cos 45 deg and sin 45
    deg differ in the last bit).
    """
    quarter = math.floor(angle_deg / 90.0)
    rest = angle_deg - 90.0 * quarter  # in [0, 90)
    if rest == 45.0:
        c = s = math.sqrt(0.5)
    else:
        c, s = math.cos(math.radians(rest)), math.sin(math.radians(rest))
        c, s = (0.0, 1.0) if rest >= 90.0 else (1.0, 0.0) if rest == 0.0 else (c, s)
    for _ in range(int(quarter) % 4):
        c, s = -s, c  # a quarter turn counterclockwise, exact
    return radius * c + 0.0, radius * s + 0.0


def gain_vector(g) -> tuple:
    """The gain vector of BacksteppingGains ``g`` (a tuple of N_GAINS floats)."""
    v = [0.0] * N_GAINS
    for i, axis in enumerate(AXES):
        c_a, c_b, lam = g.channel(axis)
        v[G_CHANNELS + G_PER_CHANNEL * i : G_CHANNELS + G_PER_CHANNEL * (i + 1)] = (
            c_a,
            lam,
            1 - c_a * c_a + lam,
            c_a + c_b,
            c_a * lam,
        )
    v[G_WN], v[G_ZETA] = g.filter_bandwidth, g.filter_damping
    v[G_MIN_VERTICAL] = g.min_vertical_acceleration
    v[G_TAN_TILT] = math.tan(g.tilt_limit)
    v[G_ROTOR_GAIN] = g.rotor_speed_gain
    return tuple(float(x) for x in v)


def backstepping_switches(g, params) -> tuple:
    """The switches of BacksteppingGains ``g`` for the controller's vehicle ``params``."""
    s = [0] * N_SWITCHES
    s[S_PAPER_FAITHFUL] = int(g.paper_faithful)
    s[S_DERIVATIVES] = DERIVATIVE_MODES[g.effective_attitude_derivatives]
    s[S_HEADING_MEASURED] = int(g.effective_heading == "measured")
    s[S_MIXER_CLIP] = int(g.effective_mixer == "clip")
    s[S_GYRO] = int(g.gyro_compensation and params.Jr != 0)
    s[S_ANTI_WINDUP] = int(g.anti_windup)
    s[S_ROTOR_LOOP] = int(g.rotor_speed_loop)
    return tuple(s)

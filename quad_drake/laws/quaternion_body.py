"""The rigid body in quaternion coordinates: the plant without a singularity (equations.md §10).

The same Newton-Euler body as §1.4 (thrust along b3, the rotors' gyroscopic
torque, the disturbance's world force and body torque), with the attitude
as a unit quaternion and the body rates as state, so that no attitude is
special.
"""

from quad_drake.laws.aero import loads
from quad_drake.laws.binding import law
from quad_drake.laws.layout import V_ARM, V_GRAVITY, V_IXX, V_IYY, V_IZZ, V_JR, V_MASS
from quad_drake.laws.rigid_body import rotor_speed_sum, thrust_and_torques
from quad_drake.laws.rotation import quaternion_rate, rotation_from_quaternion
from quad_drake.scalar_math import DRAKE_MATH as sm  # noqa: F401 (rebound by bind)

__all__ = ["quaternion_body_derivatives", "NORM_GAIN"]

#: The quaternion norm's stabilization gain [1/s] (rotation.quaternion_rate): slow next
#: to the attitude dynamics (tens of rad/s), fast next to the integrator's drift.
NORM_GAIN = 1.0


@law
def quaternion_body_derivatives(x, w0, w1, w2, w3, dist, air, v):
    """Time derivative of the quaternion state, as a 13-tuple.

    x: [x, y, z, qw, qx, qy, qz, xdot, ydot, zdot, p, q, r] (m, -, m/s, body
    rates rad/s; world frame z up, q body to world); w0..w3: rotor speeds
    [rad/s]; dist: world force [N] then body torque [N m]; air: the wind's
    velocity [m/s] (world), which the aerodynamics (§11, when the vehicle has
    coefficients) see; v: the vehicle vector (quad_drake.laws.layout).
    """
    U1, U2, U3, U4 = thrust_and_torques(w0 * w0, w1 * w1, w2 * w2, w3 * w3, v)
    omega_r = rotor_speed_sum(w0, w1, w2, w3, v)
    m, g, l = v[V_MASS], v[V_GRAVITY], v[V_ARM]
    Ix, Iy, Iz, Jr = v[V_IXX], v[V_IYY], v[V_IZZ], v[V_JR]
    R = rotation_from_quaternion(x[3], x[4], x[5], x[6])
    p, q, r = x[10], x[11], x[12]
    dqw, dqx, dqy, dqz = quaternion_rate(x[3], x[4], x[5], x[6], p, q, r, NORM_GAIN)
    b3 = R[2]
    f = loads(R, (x[7], x[8], x[9]), air, (p, q, r), w0, w1, w2, w3, dist, v)
    # J Omega_dot = tau - Omega x J Omega + Jr Omega_r (q, -p, 0).
    dp = ((Iy - Iz) * q * r + Jr * omega_r * q + l * U2 + f[3]) / Ix
    dq = ((Iz - Ix) * p * r - Jr * omega_r * p + l * U3 + f[4]) / Iy
    dr = ((Ix - Iy) * p * q + U4 + f[5]) / Iz
    return (
        x[7],
        x[8],
        x[9],
        dqw,
        dqx,
        dqy,
        dqz,
        (b3[0] * U1 + f[0]) / m,
        (b3[1] * U1 + f[1]) / m,
        (b3[2] * U1 + f[2]) / m - g,
        dp,
        dq,
        dr,
    )

"""Attitude representations and the one conversion at the plant boundary (docs/equations.md §10).

Rotations are body-to-world, z up, given as the 3-tuple of their columns
(b1, b2, b3). Quaternions are (w, x, y, z), Drake's order, scalar first;
a quaternion that drifted off the unit sphere still gives a rotation
(the homogeneous form divides by |q|^2).

The controllers read the plant through one of two views, both computed
here from any plant state:

- the Euler view, the 12-state [p, (roll, pitch, yaw), v, Euler rates]
  (m, rad, m/s, rad/s; ZYX) that the backstepping and LQR laws, the sensor
  and the logs read; its rates grow as 1/cos(pitch) (the singularity);
- the kinematics view, 18 numbers [p (3), v (3), R's columns (9), Omega
  (3)] (m, m/s, -, rad/s body rates), which the geometric law reads and
  which has no singularity.
"""

from quad_drake.laws.binding import law
from quad_drake.scalar_math import DRAKE_MATH as sm  # noqa: F401 (rebound by bind)

__all__ = [
    "inverse_euler_rate_map",
    "rotation_from_euler",
    "euler_from_rotation",
    "rotation_from_quaternion",
    "quaternion_from_euler",
    "quaternion_rate",
    "euler_rates",
    "euler_view",
    "kinematics_from_euler",
    "kinematics_from_quaternion",
    "specific_force",
    "N_KINEMATICS",
    "N_QUATERNION_STATE",
]

#: Sizes: the kinematics view, and the quaternion plant's state [p, q, v, Omega].
N_KINEMATICS = 18
N_QUATERNION_STATE = 13


@law
def inverse_euler_rate_map(cf, sf, ct, st, a, b, c):
    """W(eta)^-1 (a, b, c) from cos/sin of roll (cf, sf) and pitch (ct, st) (Eq. 8 inverted)."""
    return (a - st * c, cf * b + sf * ct * c, -sf * b + cf * ct * c)


@law
def rotation_from_euler(roll, pitch, yaw):
    """R = R_z(yaw) R_y(pitch) R_x(roll) (docs/equations.md §1.2) as its three columns."""
    cf, sf = sm.cos(roll), sm.sin(roll)
    ct, st = sm.cos(pitch), sm.sin(pitch)
    cp, sp = sm.cos(yaw), sm.sin(yaw)
    return (
        (ct * cp, ct * sp, -st),
        (sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct),
        (cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct),
    )


@law
def euler_from_rotation(R):
    """(roll, pitch, yaw) [rad] of a rotation given by its columns (ZYX, |pitch| <= pi/2).

    pitch = atan2(-R_20, |(R_21, R_22)|) rather than asin(-R_20): as accurate
    near +-90 deg as anywhere (asin loses half the digits there).
    """
    pitch = sm.atan2(-R[0][2], sm.sqrt(R[1][2] * R[1][2] + R[2][2] * R[2][2]))
    return sm.atan2(R[1][2], R[2][2]), pitch, sm.atan2(R[0][1], R[0][0])


@law
def rotation_from_quaternion(w, x, y, z):
    """R(q) for q = (w, x, y, z), any nonzero norm (homogeneous form / |q|^2), as columns."""
    n = w * w + x * x + y * y + z * z
    return (
        ((w * w + x * x - y * y - z * z) / n, 2 * (x * y + w * z) / n, 2 * (x * z - w * y) / n),
        (2 * (x * y - w * z) / n, (w * w - x * x + y * y - z * z) / n, 2 * (y * z + w * x) / n),
        (2 * (x * z + w * y) / n, 2 * (y * z - w * x) / n, (w * w - x * x - y * y + z * z) / n),
    )


@law
def quaternion_from_euler(roll, pitch, yaw):
    """The unit quaternion (w, x, y, z) of R_z(yaw) R_y(pitch) R_x(roll)."""
    cf, sf = sm.cos(0.5 * roll), sm.sin(0.5 * roll)
    ct, st = sm.cos(0.5 * pitch), sm.sin(0.5 * pitch)
    cp, sp = sm.cos(0.5 * yaw), sm.sin(0.5 * yaw)
    return (
        cf * ct * cp + sf * st * sp,
        sf * ct * cp - cf * st * sp,
        cf * st * cp + sf * ct * sp,
        cf * ct * sp - sf * st * cp,
    )


@law
def quaternion_rate(w, x, y, z, p, q, r, k):
    """q_dot = q (x) (0, Omega)/2 - k (|q|^2 - 1) q [1/s] for body rates Omega = (p, q, r).

    The second term (gain k [1/s]) pulls a drifted norm back to 1 without
    changing the rotation (it is along q): |q|^2 - 1 decays at rate 2 k
    whatever the integrator's error, while on the unit sphere it is zero.
    """
    s = k * (w * w + x * x + y * y + z * z - 1.0)
    return (
        0.5 * (-x * p - y * q - z * r) - s * w,
        0.5 * (w * p + y * r - z * q) - s * x,
        0.5 * (w * q + z * p - x * r) - s * y,
        0.5 * (w * r + x * q - y * p) - s * z,
    )


@law
def euler_rates(roll, pitch, p, q, r):
    """(roll, pitch, yaw) rates [rad/s] = W(eta) Omega (Eq. 8); singular at cos(pitch) = 0."""
    cf, sf = sm.cos(roll), sm.sin(roll)
    ct, st = sm.cos(pitch), sm.sin(pitch)
    return (p + (sf * q + cf * r) * st / ct, cf * q - sf * r, (sf * q + cf * r) / ct)


@law
def euler_view(x):
    """The Euler 12-state of the quaternion state x = [p, q (w, x, y, z), v, Omega] (13)."""
    roll, pitch, yaw = euler_from_rotation(rotation_from_quaternion(x[3], x[4], x[5], x[6]))
    droll, dpitch, dyaw = euler_rates(roll, pitch, x[10], x[11], x[12])
    return (x[0], x[1], x[2], roll, pitch, yaw, x[7], x[8], x[9], droll, dpitch, dyaw)


@law
def kinematics_from_euler(x):
    """The kinematics view (18) of the Euler 12-state x: Omega = W(eta)^-1 eta_dot."""
    R = rotation_from_euler(x[3], x[4], x[5])
    p, q, r = inverse_euler_rate_map(
        sm.cos(x[3]), sm.sin(x[3]), sm.cos(x[4]), sm.sin(x[4]), x[9], x[10], x[11]
    )
    return (
        x[0],
        x[1],
        x[2],
        x[6],
        x[7],
        x[8],
        R[0][0],
        R[0][1],
        R[0][2],
        R[1][0],
        R[1][1],
        R[1][2],
        R[2][0],
        R[2][1],
        R[2][2],
        p,
        q,
        r,
    )


@law
def kinematics_from_quaternion(x):
    """The kinematics view (18) of the quaternion state x = [p, q, v, Omega] (13)."""
    R = rotation_from_quaternion(x[3], x[4], x[5], x[6])
    return (
        x[0],
        x[1],
        x[2],
        x[7],
        x[8],
        x[9],
        R[0][0],
        R[0][1],
        R[0][2],
        R[1][0],
        R[1][1],
        R[1][2],
        R[2][0],
        R[2][1],
        R[2][2],
        x[10],
        x[11],
        x[12],
    )


@law
def specific_force(k, ax, ay, az, g):
    """R^T (a + g e_z) [m/s^2], body frame: what an accelerometer at the centre of mass
    measures, from the kinematics view k (its R) and the acceleration a [m/s^2] (world)."""
    az = az + g
    return (
        k[6] * ax + k[7] * ay + k[8] * az,
        k[9] * ax + k[10] * ay + k[11] * az,
        k[12] * ax + k[13] * ay + k[14] * az,
    )

"""The quadrotor rigid body (docs/equations.md §1): Eq. 10 mixing, Eq. 8 rate maps, §1.4/§1.5."""

from quad_drake.laws.aero import loads
from quad_drake.laws.binding import law
from quad_drake.laws.layout import (
    V_ARM,
    V_GRAVITY,
    V_IXX,
    V_IYY,
    V_IZZ,
    V_JR,
    V_KF,
    V_KM,
    V_MASS,
    V_PITCH_ARM,
    V_ROLL_ARM,
    V_SPIN,
)
from quad_drake.laws.rotation import inverse_euler_rate_map
from quad_drake.scalar_math import DRAKE_MATH as sm  # noqa: F401 (rebound by bind)

__all__ = [
    "inverse_euler_rate_map",
    "euler_rate_coupling",
    "thrust_and_torques",
    "rotor_speed_sum",
    "rigid_body_derivatives",
]


@law
def euler_rate_coupling(cf, sf, ct, st, dphi, dtheta, dpsi):
    """d/dt(W^-1) eta_dot [rad/s^2]: Omega_dot = W^-1 eta_ddot + this."""
    return (
        -ct * dtheta * dpsi,
        -sf * dphi * dtheta + (cf * ct * dphi - sf * st * dtheta) * dpsi,
        -cf * dphi * dtheta - (sf * ct * dphi + cf * st * dtheta) * dpsi,
    )


@law
def thrust_and_torques(s0, s1, s2, s3, v):
    """Eq. 10 on squared rotor speeds [(rad/s)^2]: U1 [N], U2 [N], U3 [N], U4 [N m].

    For any rotor layout (equations.md §1.3), with hubs (x_i, y_i) and spins
    spin_i (+1 clockwise seen from above): U1 = Kf sum s_i, U2 = tau_x / l =
    Kf sum (y_i / l) s_i, U3 = tau_y / l = -Kf sum (x_i / l) s_i, U4 = tau_z =
    Km sum spin_i s_i. On OS4's "+" the unit-arm factors are exactly 0 or
    +-1, so the sums are Eq. 10's to the bit.
    """
    b, d = v[V_KF], v[V_KM]
    r, p, n = V_ROLL_ARM, V_PITCH_ARM, V_SPIN
    return (
        b * s0 + b * s1 + b * s2 + b * s3,
        b * v[r] * s0 + b * v[r + 1] * s1 + b * v[r + 2] * s2 + b * v[r + 3] * s3,
        b * v[p] * s0 + b * v[p + 1] * s1 + b * v[p + 2] * s2 + b * v[p + 3] * s3,
        d * v[n] * s0 + d * v[n + 1] * s1 + d * v[n + 2] * s2 + d * v[n + 3] * s3,
    )


@law
def rotor_speed_sum(w0, w1, w2, w3, v):
    """Eq. 6: Omega_r = sum_i spin_i w_i [rad/s] (OS4: w1 - w2 + w3 - w4).

    spin_i = +1 for a rotor turning clockwise seen from above (spin vector
    -z_B), so the rotors' angular momentum is h_r = -Jr Omega_r e_z (§1.4).
    """
    return v[V_SPIN] * w0 + v[V_SPIN + 1] * w1 + v[V_SPIN + 2] * w2 + v[V_SPIN + 3] * w3


@law
def rigid_body_derivatives(x, w0, w1, w2, w3, dist, air, v, paper):
    """Time derivative of the 12-state (§1.4; §1.5 when ``paper``), as a 12-tuple.

    x: [x, y, z, roll, pitch, yaw, xdot, ydot, zdot, rolldot, pitchdot, yawdot]
    (m, rad, m/s, rad/s; ZYX Euler angles, z up); w0..w3: rotor speeds
    [rad/s]; dist: world force [N] then body torque [N m]; air: the wind's
    velocity [m/s] (world), which the aerodynamics (§11, when the vehicle has
    coefficients) see; v: the vehicle vector (quad_drake.laws.layout).
    """
    U1, U2, U3, U4 = thrust_and_torques(w0 * w0, w1 * w1, w2 * w2, w3 * w3, v)
    omega_r = rotor_speed_sum(w0, w1, w2, w3, v)
    phi, theta, psi = x[3], x[4], x[5]
    dphi, dtheta, dpsi = x[9], x[10], x[11]
    m, g, l = v[V_MASS], v[V_GRAVITY], v[V_ARM]
    Ix, Iy, Iz, Jr = v[V_IXX], v[V_IYY], v[V_IZZ], v[V_JR]
    cf, sf = sm.cos(phi), sm.sin(phi)
    ct, st = sm.cos(theta), sm.sin(theta)
    cp, sp = sm.cos(psi), sm.sin(psi)
    # R's columns (§1.2), for the aerodynamics; the small-angle model takes eta_dot for Omega.
    R = (
        (ct * cp, ct * sp, -st),
        (sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct),
        (cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct),
    )
    p, q, r = dphi, dtheta, dpsi
    if not paper:
        p, q, r = inverse_euler_rate_map(cf, sf, ct, st, dphi, dtheta, dpsi)
    f = loads(R, (x[6], x[7], x[8]), air, (p, q, r), w0, w1, w2, w3, dist, v)
    # Eq. 4: the thrust acts along the body z axis, R e_z.
    ax = R[2][0] * U1 / m + f[0] / m
    ay = R[2][1] * U1 / m + f[1] / m
    az = R[2][2] * U1 / m - g + f[2] / m
    if paper:
        ddphi = (Iy - Iz) / Ix * dtheta * dpsi + Jr / Ix * dtheta * omega_r + (l * U2 + f[3]) / Ix
        ddtheta = (Iz - Ix) / Iy * dphi * dpsi - Jr / Iy * dphi * omega_r + (l * U3 + f[4]) / Iy
        ddpsi = (Ix - Iy) / Iz * dphi * dtheta + (U4 + f[5]) / Iz
    else:
        # J Omega_dot = tau - Omega x J Omega + Jr Omega_r (q, -p, 0).
        dp = ((Iy - Iz) * q * r + Jr * omega_r * q + l * U2 + f[3]) / Ix
        dq = ((Iz - Ix) * p * r - Jr * omega_r * p + l * U3 + f[4]) / Iy
        dr = ((Ix - Iy) * p * q + U4 + f[5]) / Iz
        # eta_ddot = W (Omega_dot - d/dt(W^-1) eta_dot).
        c0, c1, c2 = euler_rate_coupling(cf, sf, ct, st, dphi, dtheta, dpsi)
        h0, h1, h2 = dp - c0, dq - c1, dr - c2
        tt = sm.tan(theta)
        ddphi = h0 + sf * tt * h1 + cf * tt * h2
        ddtheta = cf * h1 - sf * h2
        ddpsi = (sf * h1 + cf * h2) / ct
    return (x[6], x[7], x[8], dphi, dtheta, dpsi, ax, ay, az, ddphi, ddtheta, ddpsi)

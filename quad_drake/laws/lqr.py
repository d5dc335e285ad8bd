"""The LQR (LQI) peer controller's law on the hover linearization (docs/equations.md §9.2).

    w = w_ff - K [dx; xi],    dx = x - x_ref

with x_ref the attitude, rates and thrust that produce the reference
acceleration, position/velocity/integral errors turned into the heading
frame, and the request met through Eq. 10 and the desaturating mixer. The
gain K is designed in quad_drake.controller.lqr.
"""

from quad_drake.laws.attitude import wrap_angle
from quad_drake.laws.binding import law
from quad_drake.laws.layout import V_ARM, V_GRAVITY, V_IXX, V_IYY, V_MASS
from quad_drake.laws.mixer import ROTOR_FREEZE_SCALE, freeze, mix, squared_speeds
from quad_drake.laws.rigid_body import thrust_and_torques
from quad_drake.scalar_math import DRAKE_MATH as sm  # noqa: F401 (rebound by bind)

__all__ = ["reference_attitude", "lqr_request", "lqr_controller"]


@law
def reference_attitude(ref, yaw_ref, js, use_js, v):
    """Attitude, rates and thrust for the reference acceleration (no limits).

    ref: [p (m), v (m/s), a (m/s^2)] (9); yaw_ref [rad]; js: jerk [m/s^3]
    and snap [m/s^4] (6), read only when ``use_js``. Returns (phi, theta,
    phi_dot, theta_dot, phi_ddot, theta_ddot, U1): the roll and pitch [rad]
    for which the thrust U1 = m |a + g e_z| [N] along body z gives a at yaw
    yaw_ref (equations.md §3 without its limits), their exact first
    derivatives from the jerk [rad/s], and small-angle second derivatives
    from the snap [rad/s^2] (rates and accelerations zero without use_js).
    """
    ax, ay, az = ref[6], ref[7], ref[8]
    c, s = sm.cos(yaw_ref), sm.sin(yaw_ref)
    g = v[V_GRAVITY]
    fz = g + az
    n2 = ax * ax + ay * ay + fz * fz
    n = sm.sqrt(n2)
    h = ax * s - ay * c  # n sin(phi)
    k = ax * c + ay * s  # n cos(phi) sin(theta)
    u = sm.min(sm.max(h / n, -1.0), 1.0)
    phi = sm.asin(u)
    theta = sm.atan2(k, fz)
    U1 = v[V_MASS] * n
    if not use_js:
        return phi, theta, 0.0, 0.0, 0.0, 0.0, U1
    jx, jy, jz, sx, sy = js[0], js[1], js[2], js[3], js[4]
    n_dot = (ax * jx + ay * jy + fz * jz) / n
    u_dot = ((jx * s - jy * c) * n - h * n_dot) / n2
    phi_dot = u_dot / sm.sqrt(sm.max(1.0 - u * u, 1e-12))
    k_dot = jx * c + jy * s
    theta_dot = (k_dot * fz - k * jz) / (k * k + fz * fz)
    return phi, theta, phi_dot, theta_dot, (sx * s - sy * c) / g, (sx * c + sy * s) / g, U1


@law
def _feedback(K, row, dz):
    """sum_j K[row, j] dz[j] over K's columns (12, or 15 with the integrals)."""
    total = 0.0
    for j in range(K.shape[1]):
        total = total + K[row, j] * dz[j]
    return total


@law
def lqr_request(x, ref, yaw_ref, js, xi, K, v, use_js):
    """Requested rotor speeds (w0..w3) [rad/s] and the reference (roll, pitch) [rad].

    x: the plant's 12-state; ref (9); yaw_ref [rad]; js (6), read when
    ``use_js``; xi: the position-error integrals [m s] (3, world frame);
    K: the gain, a (4, 12) or (4, 15) float array (xi is read only with 15
    columns). Position, velocity and integral errors are turned by
    R_z(-psi) (psi measured): the hover dynamics at any heading are those at
    yaw 0 in that frame.
    """
    phi_r, theta_r, dphi_r, dtheta_r, ddphi_r, ddtheta_r, U1 = reference_attitude(
        ref, yaw_ref, js, use_js, v
    )
    psi = x[5]
    c, s = sm.cos(psi), sm.sin(psi)
    ex, ey, ez = x[0] - ref[0], x[1] - ref[1], x[2] - ref[2]
    evx, evy, evz = x[6] - ref[3], x[7] - ref[4], x[8] - ref[5]
    dz = (
        c * ex + s * ey,
        -s * ex + c * ey,
        ez,
        x[3] - phi_r,
        x[4] - theta_r,
        wrap_angle(psi - yaw_ref),
        c * evx + s * evy,
        -s * evx + c * evy,
        evz,
        x[9] - dphi_r,
        x[10] - dtheta_r,
        x[11],
        c * xi[0] + s * xi[1],
        -s * xi[0] + c * xi[1],
        xi[2],
    )
    l = v[V_ARM]
    q0, q1, q2, q3 = squared_speeds(U1, v[V_IXX] * ddphi_r / l, v[V_IYY] * ddtheta_r / l, 0.0, v)
    return (
        sm.sqrt(sm.max(q0, 0.0)) - _feedback(K, 0, dz),
        sm.sqrt(sm.max(q1, 0.0)) - _feedback(K, 1, dz),
        sm.sqrt(sm.max(q2, 0.0)) - _feedback(K, 2, dz),
        sm.sqrt(sm.max(q3, 0.0)) - _feedback(K, 3, dz),
        phi_r,
        theta_r,
    )


@law
def lqr_controller(x, ref, yaw_ref, js, xi, K, v, use_js):
    """Everything the LQR controller outputs, and its integrals' derivatives (15-tuple).

    Arguments as lqr_request. Returns (w0..w3 [rad/s] from the desaturating
    mixer, U1 [N], U2 [N], U3 [N], U4 [N m] of the request (Eq. 10 on the
    requested speeds squared with their sign, so that a negative request
    stays one for less thrust), roll_ref, pitch_ref, yaw_ref [rad], the
    mixer's clipping [(rad/s)^2], xi_dot (3) [m]): xi_dot = p - p_ref,
    stopped while the mixer clips (conditional integration).
    """
    r0, r1, r2, r3, phi_r, theta_r = lqr_request(x, ref, yaw_ref, js, xi, K, v, use_js)
    U1, U2, U3, U4 = thrust_and_torques(
        r0 * sm.abs(r0), r1 * sm.abs(r1), r2 * sm.abs(r2), r3 * sm.abs(r3), v
    )
    w0, w1, w2, w3, clipping = mix(U1, U2, U3, U4, v, False)
    enabled = freeze(clipping, ROTOR_FREEZE_SCALE)
    return (
        w0,
        w1,
        w2,
        w3,
        U1,
        U2,
        U3,
        U4,
        phi_r,
        theta_r,
        yaw_ref,
        clipping,
        (x[0] - ref[0]) * enabled,
        (x[1] - ref[1]) * enabled,
        (x[2] - ref[2]) * enabled,
    )

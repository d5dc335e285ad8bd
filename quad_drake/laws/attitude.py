"""The rotational integral backstepping law (docs/equations.md §2.2)."""

from quad_drake.laws.binding import law
from quad_drake.laws.layout import V_ARM, V_HI, V_IXX, V_IYY, V_IZZ, V_JR
from quad_drake.laws.mixer import mix
from quad_drake.laws.position import channel_command
from quad_drake.laws.rigid_body import euler_rate_coupling, inverse_euler_rate_map, rotor_speed_sum
from quad_drake.scalar_math import DRAKE_MATH as sm  # noqa: F401 (rebound by bind)

__all__ = ["wrap_angle", "attitude_errors", "attitude_torques"]

# Fixed-point passes for the rotor speed sum Omega_r inside the gyroscopic
# compensation (it depends on the torques being computed). From Omega_r = 0,
# two passes leave ~1e-13 rad/s near hover and up to ~1e-3 rad/s at
# 0.6 rad / 2 rad/s states: a residual torque ~1e-7 N m.
GYRO_PASSES = 2
# The passes read each rotor's speed as at least this fraction of max_rotor_speed. A
# rotor driven to 0 rad/s has w = sqrt(w^2) with an unbounded slope there, which makes the
# passes' map from torque to Omega_r non-Lipschitz and the loop stiff (the Crazyflie's
# 1 m step stalled RK3 with both rotors of a pair at 0 rad/s); the floor bounds the slope
# at 1/(2 floor) and errs by at most 4 floor in Omega_r (a torque of Jr 4 floor |Omega|).
GYRO_SPEED_FLOOR = 0.01


@law
def _compensated_speed_sum(w0, w1, w2, w3, v):
    """Omega_r [rad/s] for the gyroscopic compensation: rotor_speed_sum with each speed
    at least GYRO_SPEED_FLOOR max_rotor_speed."""
    floor = GYRO_SPEED_FLOOR * sm.sqrt(v[V_HI])
    return rotor_speed_sum(
        sm.max(w0, floor), sm.max(w1, floor), sm.max(w2, floor), sm.max(w3, floor), v
    )


@law
def wrap_angle(angle):
    """angle wrapped to (-pi, pi] [rad]."""
    return sm.atan2(sm.sin(angle), sm.cos(angle))


@law
def attitude_errors(x, ref):
    """(e1, e3, e5): desired minus measured roll, pitch and wrapped yaw [rad]."""
    return ref[0] - x[3], ref[1] - x[4], wrap_angle(ref[2] - x[5])


@law
def _exact_base(x, nu0, nu1, nu2, v):
    """J (W^-1 nu + d/dt(W^-1) eta_dot) + Omega x J Omega [N m], and (p, q) [rad/s].

    The exact inversion of the plant's Euler-angle dynamics.
    """
    cf, sf, ct, st = sm.cos(x[3]), sm.sin(x[3]), sm.cos(x[4]), sm.sin(x[4])
    Ix, Iy, Iz = v[V_IXX], v[V_IYY], v[V_IZZ]
    p, q, r = inverse_euler_rate_map(cf, sf, ct, st, x[9], x[10], x[11])
    w0, w1, w2 = inverse_euler_rate_map(cf, sf, ct, st, nu0, nu1, nu2)
    c0, c1, c2 = euler_rate_coupling(cf, sf, ct, st, x[9], x[10], x[11])
    dp, dq, dr = w0 + c0, w1 + c1, w2 + c2
    return (
        Ix * dp - (Iy - Iz) * q * r,
        Iy * dq - (Iz - Ix) * p * r,
        Iz * dr - (Ix - Iy) * p * q,
        p,
        q,
    )


@law
def _exact_torques(base, omega_r, v, gyro):
    """(U2 [N], U3 [N], U4 [N m]) from _exact_base, less the rotors' gyroscopic torque."""
    tx, ty, tz, p, q = base
    l, Jr = v[V_ARM], v[V_JR]
    if gyro:
        return (tx - Jr * omega_r * q) / l, (ty + Jr * omega_r * p) / l, tz
    return tx / l, ty / l, tz


@law
def _small_angle_torques(x, nu0, nu1, nu2, omega_r, v, gyro):
    """Eq. 12 (corrected): cancels the small-angle model of §1.5 with Omega ~ eta_dot."""
    dphi, dtheta, dpsi = x[9], x[10], x[11]
    Ix, Iy, Iz, Jr, l = v[V_IXX], v[V_IYY], v[V_IZZ], v[V_JR], v[V_ARM]
    a1, a3, a5 = (Iy - Iz) / Ix, (Iz - Ix) / Iy, (Ix - Iy) / Iz
    gx = Jr / Ix * dtheta * omega_r if gyro else 0.0
    gy = -Jr / Iy * dphi * omega_r if gyro else 0.0
    return (
        Ix / l * (nu0 - a1 * dtheta * dpsi - gx),
        Iy / l * (nu1 - a3 * dphi * dpsi - gy),
        Iz * (nu2 - a5 * dphi * dtheta),
    )


@law
def attitude_torques(x, ref, derivatives, chi, U1, v, g, small_angle, gyro, clip):
    """Torques (U2 [N], U3 [N], U4 [N m]) of the attitude loop and the errors (e1, e3, e5).

    x: plant 12-state; ref: desired (roll, pitch, yaw) [rad]; derivatives:
    their rates [rad/s] then accelerations [rad/s^2] (6); chi: integrals of
    the errors [rad s]; U1: thrust [N], for Omega_r in the gyroscopic
    compensation (found by GYRO_PASSES passes through the mixer); v, g: the
    vehicle and gain vectors; small_angle: Eq. 12 instead of the exact law;
    clip: the mixer mode of the passes.
    """
    e0, e1, e2 = attitude_errors(x, ref)
    nu0 = channel_command(e0, derivatives[0], derivatives[3], chi[0], x[9], g, 3)
    nu1 = channel_command(e1, derivatives[1], derivatives[4], chi[1], x[10], g, 4)
    nu2 = channel_command(e2, derivatives[2], derivatives[5], chi[2], x[11], g, 5)
    omega_r = 0.0
    if small_angle:
        U2, U3, U4 = _small_angle_torques(x, nu0, nu1, nu2, omega_r, v, gyro)
        for _ in range(GYRO_PASSES if gyro else 0):
            w0, w1, w2, w3, _c = mix(U1, U2, U3, U4, v, clip)
            omega_r = _compensated_speed_sum(w0, w1, w2, w3, v)
            U2, U3, U4 = _small_angle_torques(x, nu0, nu1, nu2, omega_r, v, gyro)
        return U2, U3, U4, e0, e1, e2
    base = _exact_base(x, nu0, nu1, nu2, v)
    U2, U3, U4 = _exact_torques(base, omega_r, v, gyro)
    for _ in range(GYRO_PASSES if gyro else 0):
        w0, w1, w2, w3, _c = mix(U1, U2, U3, U4, v, clip)
        U2, U3, U4 = _exact_torques(base, _compensated_speed_sum(w0, w1, w2, w3, v), v, gyro)
    return U2, U3, U4, e0, e1, e2

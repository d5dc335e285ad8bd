"""Desired roll/pitch rates and accelerations (docs/equations.md §2.4): flatness and filter."""

from quad_drake.laws.binding import law
from quad_drake.laws.layout import G_MIN_VERTICAL, G_TAN_TILT, G_WN, G_ZETA, V_A_MAX, V_GRAVITY
from quad_drake.scalar_math import DRAKE_MATH as sm  # noqa: F401 (rebound by bind)

__all__ = [
    "reference_within_limits",
    "flatness_attitude_derivatives",
    "flatness_feedforward",
    "filter_accelerations",
]

_GATE_SCALE = 1e-9


@law
def _atan2_derivatives(y, dy, ddy, x, dx, ddx):
    """First and second time derivatives of atan2(y, x)."""
    r2 = x * x + y * y
    d1 = (x * dy - y * dx) / r2
    d2 = (x * ddy - y * ddx) / r2 - d1 * 2 * (x * dx + y * dy) / r2
    return d1, d2


@law
def _gate(margin):
    """1 where margin >= 1e-9, 0 where margin <= 0: a steep ramp, for any scalar type.

    Inside the ramp an AutoDiff gradient is ~1e9; linearization points
    (hover) are far from it, where the gate is a constant.
    """
    return sm.min(1.0, sm.max(0.0, margin / _GATE_SCALE))


@law
def reference_within_limits(ax, ay, az, v, g):
    """1 if the reference acceleration alone passes the solver's limits unchanged, else 0.

    The limits of §3: g + a_z >= min_vertical_acceleration, tilt <= tilt_limit,
    |a + g e_z| <= a_max; where one acts, the solver's angles are no longer
    the unlimited ones the flatness formulas differentiate.
    """
    fx, fy, fz = ax, ay, az + v[V_GRAVITY]
    h2 = fx * fx + fy * fy
    tan_tilt, a_max = g[G_TAN_TILT], v[V_A_MAX]
    return (
        _gate(fz - g[G_MIN_VERTICAL])
        * _gate(fz * fz * tan_tilt * tan_tilt - h2)
        * _gate(a_max * a_max - h2 - fz * fz)
    )


@law
def flatness_attitude_derivatives(ax, ay, az, js, yaw, gravity):
    """(roll_dot, pitch_dot, roll_ddot, pitch_ddot) of §3's unlimited angles along a reference.

    roll = atan2(w, rho), pitch = atan2(u, g + a_z) with u = f_x cos(yaw)
    + f_y sin(yaw), w = f_x sin(yaw) - f_y cos(yaw), rho = sqrt(u^2 + f_z^2),
    f = a_d + g e_z, differentiated with the jerk js[0:3] [m/s^3] and snap
    js[3:6] [m/s^4] at constant yaw.
    """
    cy, sy = sm.cos(yaw), sm.sin(yaw)
    fx, fy, fz = ax, ay, az + gravity
    u, du, ddu = fx * cy + fy * sy, js[0] * cy + js[1] * sy, js[3] * cy + js[4] * sy
    w, dw, ddw = fx * sy - fy * cy, js[0] * sy - js[1] * cy, js[3] * sy - js[4] * cy
    pitch_dot, pitch_ddot = _atan2_derivatives(u, du, ddu, fz, js[2], js[5])
    rho = sm.sqrt(u * u + fz * fz)
    drho = (u * du + fz * js[2]) / rho
    ddrho = (du * du + u * ddu + js[2] * js[2] + fz * js[5] - drho * drho) / rho
    roll_dot, roll_ddot = _atan2_derivatives(w, dw, ddw, rho, drho, ddrho)
    return roll_dot, pitch_dot, roll_ddot, pitch_ddot


@law
def flatness_feedforward(ref, js, yaw, v, g):
    """attitude_reference_derivatives of the flatness feed-forward (6), zero outside the limits.

    Where the gate is 0 the formulas may divide by zero (g + a_z = 0), so
    they are evaluated at a safe acceleration instead of masking a NaN.
    """
    gate = reference_within_limits(ref[6], ref[7], ref[8], v, g)
    safe_z = sm.max(ref[8], g[G_MIN_VERTICAL] - v[V_GRAVITY])
    droll, dpitch, ddroll, ddpitch = flatness_attitude_derivatives(
        ref[6], ref[7], safe_z, js, yaw, v[V_GRAVITY]
    )
    zero = 0.0 * gate
    return gate * droll, gate * dpitch, zero, gate * ddroll, gate * ddpitch, zero


@law
def filter_accelerations(roll_d, pitch_d, f, g):
    """Command filter: f'' = wn^2 (cmd - f) - 2 zeta wn f' [rad/s^2] for the roll and pitch
    of f = [roll_f, pitch_f, roll_f', pitch_f']."""
    wn, zeta = g[G_WN], g[G_ZETA]
    return (
        wn * wn * (roll_d - f[0]) - 2 * zeta * wn * f[2],
        wn * wn * (pitch_d - f[1]) - 2 * zeta * wn * f[3],
    )

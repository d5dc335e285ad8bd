"""The integral backstepping controller as one law: position loop, solver, feed-forward,
attitude loop and mixer in the modular diagram's order (docs/equations.md §2-§3)."""

from quad_drake.laws.attitude import attitude_torques
from quad_drake.laws.attitude_derivatives import filter_accelerations, flatness_feedforward
from quad_drake.laws.attitude_reference import SHORTFALL_FREEZE_SCALE, solve
from quad_drake.laws.binding import law
from quad_drake.laws.layout import (
    DERIVATIVES_FILTER,
    DERIVATIVES_FLATNESS,
    S_ANTI_WINDUP,
    S_DERIVATIVES,
    S_GYRO,
    S_HEADING_MEASURED,
    S_MIXER_CLIP,
    S_PAPER_FAITHFUL,
)
from quad_drake.laws.mixer import ROTOR_FREEZE_SCALE, freeze, mix
from quad_drake.laws.position import position_command
from quad_drake.scalar_math import DRAKE_MATH as sm  # noqa: F401 (rebound by bind)

__all__ = ["backstepping", "backstepping_states"]


@law
def backstepping_states(s):
    """The controller's states: the 6 integrals, and the command filter's 4 in filter mode."""
    return 10 if s[S_DERIVATIVES] == DERIVATIVES_FILTER else 6


@law
def backstepping(x, xm, ref, js, yaw_ref, cv, g, s, base, xdot, out):
    """The integral backstepping controller's states' derivatives into xdot[base:] (its
    states, backstepping_states of them, are x[base:]), its logged outputs (U1..U4, the
    attitude reference) into out[4:11]; returns the desired rotor speeds [rad/s] and where
    the controller's states end.

    xm: the Euler 12-state the controller sees; ref (9): desired position [m], velocity
    [m/s], acceleration [m/s^2]; js: jerk [m/s^3] then snap [m/s^4] (at least 6); yaw_ref
    [rad]; cv, g, s: the vehicle, gain and switch vectors (laws.layout).
    """
    small_angle = s[S_PAPER_FAITHFUL] != 0
    mode = s[S_DERIVATIVES]
    Ux, Uy, Uz, ex, ey, ez = position_command(xm, ref, x[base : base + 3], g, not small_angle)
    heading = xm[5] if s[S_HEADING_MEASURED] != 0 else yaw_ref
    U1, roll_d, pitch_d, shortfall = solve((Ux, Uy, Uz), heading, cv, g)
    d0, d1, d2, d3, d4, d5 = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    # The command filter's 4 states follow the 6 integrals.
    filter_at = base + 6
    end = filter_at
    if mode == DERIVATIVES_FILTER:
        f = x[filter_at : filter_at + 4]
        acc0, acc1 = filter_accelerations(roll_d, pitch_d, f, g)
        xdot[filter_at], xdot[filter_at + 1] = f[2], f[3]
        xdot[filter_at + 2], xdot[filter_at + 3] = acc0, acc1
        roll_d, pitch_d = f[0], f[1]
        d0, d1, d3, d4 = f[2], f[3], acc0, acc1
        end = filter_at + 4
    elif mode == DERIVATIVES_FLATNESS:
        d0, d1, d2, d3, d4, d5 = flatness_feedforward(ref, js, heading, cv, g)
    clip = s[S_MIXER_CLIP] != 0
    U2, U3, U4, e0, e1, e2 = attitude_torques(
        xm,
        (roll_d, pitch_d, yaw_ref),
        (d0, d1, d2, d3, d4, d5),
        x[base + 3 : base + 6],
        U1,
        cv,
        g,
        small_angle,
        s[S_GYRO] != 0,
        clip,
    )
    w0, w1, w2, w3, clipping = mix(U1, U2, U3, U4, cv, clip)
    enabled_attitude, enabled_position = 1.0, 1.0
    if s[S_ANTI_WINDUP] != 0:
        enabled_attitude = freeze(clipping, ROTOR_FREEZE_SCALE)
        enabled_position = enabled_attitude
        if not small_angle:
            enabled_position = enabled_position * freeze(shortfall, SHORTFALL_FREEZE_SCALE)
    xdot[base], xdot[base + 1], xdot[base + 2] = (
        ex * enabled_position,
        ey * enabled_position,
        ez * enabled_position,
    )
    xdot[base + 3], xdot[base + 4], xdot[base + 5] = (
        e0 * enabled_attitude,
        e1 * enabled_attitude,
        e2 * enabled_attitude,
    )
    out[4], out[5], out[6], out[7] = U1, U2, U3, U4
    out[8], out[9], out[10] = roll_d, pitch_d, yaw_ref
    return w0, w1, w2, w3, end

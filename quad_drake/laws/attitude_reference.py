"""The under-actuation solver: thrust and desired roll/pitch from accelerations (§3)."""

from quad_drake.laws.binding import law
from quad_drake.laws.layout import G_MIN_VERTICAL, G_TAN_TILT, V_A_MAX, V_A_MIN, V_GRAVITY, V_MASS
from quad_drake.scalar_math import DRAKE_MATH as sm  # noqa: F401 (rebound by bind)

__all__ = ["limited_specific_thrust", "attitude_from_limited", "acceleration_shortfall", "solve"]

# Squared norms below this [(m/s^2)^2] count as zero when scaling a horizontal
# demand: no 0/0, and no sqrt(0) for AutoDiff at hover.
_TINY = 1e-18
# Acceleration shortfall [m/s^2] at which the position integrals are fully frozen.
SHORTFALL_FREEZE_SCALE = 1e-3


@law
def _scale_to(hx, hy, limit):
    """(hx, hy) shrunk to norm <= limit (limit >= 0), smooth where no limit acts."""
    h2 = hx * hx + hy * hy
    s = sm.sqrt(sm.min(1.0, limit * limit / sm.max(h2, _TINY)))
    return hx * s, hy * s


@law
def limited_specific_thrust(Ux, Uy, Uz, v, g):
    """(hx, hy, az): the commanded specific thrust [m/s^2] within the limits of §3.

    In order: g + Uz >= min_vertical_acceleration (and <= a_max); the
    horizontal part scaled to the tilt limit; then to what is left of a_max
    after the vertical part.
    """
    a_max = v[V_A_MAX]
    az = sm.min(sm.max(v[V_GRAVITY] + Uz, g[G_MIN_VERTICAL]), a_max)
    hx, hy = _scale_to(Ux, Uy, az * g[G_TAN_TILT])
    hx, hy = _scale_to(hx, hy, sm.sqrt(sm.max(a_max * a_max - az * az, 0.0)))
    return hx, hy, az


@law
def attitude_from_limited(hx, hy, az, yaw_d, v):
    """Solve R(roll_d, pitch_d, yaw_d) e_z U1/m = (hx, hy, az): (U1 [N], roll_d, pitch_d [rad]).

    az >= min_vertical_acceleration > 0, so the direction is always defined;
    the minimum-thrust clamp changes only the magnitude, never the angles.
    """
    a_norm = sm.sqrt(hx * hx + hy * hy + az * az)
    U1 = v[V_MASS] * sm.max(a_norm, v[V_A_MIN])
    cy, sy = sm.cos(yaw_d), sm.sin(yaw_d)
    roll_d = sm.asin(sm.min(sm.max((hx * sy - hy * cy) / a_norm, -1.0), 1.0))
    pitch_d = sm.atan2(hx * cy + hy * sy, az)
    return U1, roll_d, pitch_d


@law
def acceleration_shortfall(Ux, Uy, Uz, hx, hy, az, v):
    """|requested - realised| specific thrust [m/s^2] (1-norm); zero when no limit acts."""
    return sm.abs(Ux - hx) + sm.abs(Uy - hy) + sm.abs(v[V_GRAVITY] + Uz - az)


@law
def solve(command, heading, v, g):
    """The solver's outputs from one limiting: (U1 [N], roll_d, pitch_d [rad], shortfall
    [m/s^2])."""
    hx, hy, az = limited_specific_thrust(command[0], command[1], command[2], v, g)
    U1, roll, pitch = attitude_from_limited(hx, hy, az, heading, v)
    return (
        U1,
        roll,
        pitch,
        acceleration_shortfall(command[0], command[1], command[2], hx, hy, az, v),
    )

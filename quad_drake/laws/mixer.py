"""The rotor mixer: Eq. 10 inverted within the rotor limits (docs/equations.md §1.3, §3.1).

"clip" (the paper) clips each rotor's squared speed on its own; "desaturating"
gives up channels in order of importance for staying upright, as PX4's
roll-pitch airmode does: roll and pitch first (scaled together), then the
collective thrust moves as little as possible, then yaw gets what is left.
Both hold for any symmetric quad (QuadrotorParams.validate): "+" and X frames,
in any rotor order.
"""

from quad_drake.laws.binding import law
from quad_drake.laws.layout import (
    V_HI,
    V_KF,
    V_KM,
    V_LO,
    V_MIX_COS,
    V_MIX_PITCH,
    V_MIX_ROLL,
    V_MIX_SIN,
    V_PITCH_ARM,
    V_ROLL_ARM,
    V_SPIN,
)
from quad_drake.scalar_math import DRAKE_MATH as sm  # noqa: F401 (rebound by bind)

__all__ = ["squared_speeds", "mix", "freeze"]

# Clipping [(rad/s)^2] at which the integrals are fully frozen: tiny next to
# omega_max^2, so the freeze acts as a switch, written with min() so it stays
# one expression for every scalar type.
ROTOR_FREEZE_SCALE = 1.0


@law
def _rotor_square(i, c, R, P, Y, v):
    """c + roll_i R + pitch_i P + spin_i Y: rotor i's squared speed [(rad/s)^2] in the body
    frame (the unit-arm factors V_ROLL_ARM, V_PITCH_ARM)."""
    return c + v[V_ROLL_ARM + i] * R + v[V_PITCH_ARM + i] * P + v[V_SPIN + i] * Y


@law
def _mixed_square(i, c, R, P, Y, v):
    """c + spin_i Y + roll'_i R + pitch'_i P: rotor i's squared speed [(rad/s)^2] in the
    mixer's frame (V_MIX_ROLL, V_MIX_PITCH; the sums in the order of Eq. 10's "+")."""
    return c + v[V_SPIN + i] * Y + v[V_MIX_ROLL + i] * R + v[V_MIX_PITCH + i] * P


@law
def squared_speeds(U1, U2, U3, U4, v):
    """Eq. 10 inverted: squared rotor speeds [(rad/s)^2] for U1..U4 [N, N, N, N m].

    A symmetric quad's mixing matrix has orthogonal rows (equations.md §1.3),
    so w_i^2 = U1/(4 Kf) + (y_i U2 - x_i U3)/(2 Kf l) + spin_i U4/(4 Km).
    """
    b, d = v[V_KF], v[V_KM]
    t, r, y = 1 / (4 * b), 1 / (2 * b), 1 / (4 * d)
    c, R, P, Y = t * U1, r * U2, r * U3, y * U4
    return (
        _rotor_square(0, c, R, P, Y, v),
        _rotor_square(1, c, R, P, Y, v),
        _rotor_square(2, c, R, P, Y, v),
        _rotor_square(3, c, R, P, Y, v),
    )


@law
def _clamp(x, lo, hi):
    return sm.min(sm.max(x, lo), hi)


@law
def mix(U1, U2, U3, U4, v, clip):
    """Rotor speeds [rad/s] and the clipping sum_i |w_i^2 asked - given| [(rad/s)^2].

    The desaturation works in the mixer's frame (the body frame turned about
    z_B by rotor 1's azimuth alpha), where the rotors lie on the axes: rotor
    1 and its opposite on x', the other pair on y'. There, in squared speeds,
    the request is c + roll'_i R + pitch'_i P + spin_i Y with c = U1/(4 Kf),
    (R, P) = the torques (U2, U3) turned by -alpha over 2 Kf, Y = U4/(4 Km).
    Pair x' sits at a = c + s Y within [lo + |P|, hi - |P|], pair y' at
    b = c - s Y within [lo + |R|, hi - |R|] (s: rotor 1's spin): P and R are
    scaled together until both intervals exist (the torque keeps its
    direction), the thrust is clamped to what they allow, the yaw to what is
    left. min/max only, so it holds for every scalar type; the clipping is
    exactly zero when the request was within the limits. On OS4's "+" alpha is
    0 and s = 1, and every product below is exact.
    """
    lo, hi = v[V_LO], v[V_HI]
    if clip:
        q0, q1, q2, q3 = squared_speeds(U1, U2, U3, U4, v)
        g0, g1 = _clamp(q0, lo, hi), _clamp(q1, lo, hi)
        g2, g3 = _clamp(q2, lo, hi), _clamp(q3, lo, hi)
        clipping = sm.abs(q0 - g0) + sm.abs(q1 - g1) + sm.abs(q2 - g2) + sm.abs(q3 - g3)
        return sm.sqrt(g0), sm.sqrt(g1), sm.sqrt(g2), sm.sqrt(g3), clipping
    b, d, s = v[V_KF], v[V_KM], v[V_SPIN]
    ca, sa = v[V_MIX_COS], v[V_MIX_SIN]
    V2, V3 = ca * U2 + sa * U3, -sa * U2 + ca * U3  # (tau_x, tau_y) / l in the mixer's frame
    c0, R0, P0, Y0 = U1 / (4 * b), V2 / (2 * b), V3 / (2 * b), s * (U4 / (4 * d))
    half_range = 0.5 * (hi - lo)
    scale = half_range / sm.max(half_range, sm.max(sm.abs(P0), sm.abs(R0)))
    P, R = scale * P0, scale * R0
    aP, aR = sm.abs(P), sm.abs(R)
    c = _clamp(c0, lo + 0.5 * (aP + aR), hi - 0.5 * (aP + aR))
    Y = _clamp(Y0, sm.max(lo + aP - c, c - hi + aR), sm.min(hi - aP - c, c - lo - aR))
    dc, dY, dP, dR = c - c0, Y - Y0, P - P0, R - R0
    clipping = (
        sm.abs(dc + dY - dP) + sm.abs(dc - dY - dR) + sm.abs(dc + dY + dP) + sm.abs(dc - dY + dR)
    )
    Y = s * Y  # back to the sign of U4: rotor i gets spin_i Y
    # The clamp only removes rounding here.
    return (
        sm.sqrt(_clamp(_mixed_square(0, c, R, P, Y, v), lo, hi)),
        sm.sqrt(_clamp(_mixed_square(1, c, R, P, Y, v), lo, hi)),
        sm.sqrt(_clamp(_mixed_square(2, c, R, P, Y, v), lo, hi)),
        sm.sqrt(_clamp(_mixed_square(3, c, R, P, Y, v), lo, hi)),
        clipping,
    )


@law
def freeze(amount, scale):
    """1 while a limit removes nothing (amount = 0), 0 once it removes ``scale`` or more."""
    return 1.0 - sm.min(amount / scale, 1.0)

"""The rotor mixer: Eq. 10 inverted within the rotor limits (docs/equations.md §1.3, §3.1).

"clip" (the paper) clips each rotor's squared speed on its own; "desaturating"
gives up channels in order of importance for staying upright, as PX4's
roll-pitch airmode does: roll and pitch first (scaled together), then the
collective thrust moves as little as possible, then yaw gets what is left.
"""

from quad_drake.laws.binding import law
from quad_drake.laws.layout import V_HI, V_KF, V_KM, V_LO
from quad_drake.scalar_math import DRAKE_MATH as sm  # noqa: F401 (rebound by bind)

__all__ = ["squared_speeds", "mix", "freeze"]

# Clipping [(rad/s)^2] at which the integrals are fully frozen: tiny next to
# omega_max^2, so the freeze acts as a switch, written with min() so it stays
# one expression for every scalar type.
ROTOR_FREEZE_SCALE = 1.0


@law
def squared_speeds(U1, U2, U3, U4, v):
    """Eq. 10 inverted: squared rotor speeds [(rad/s)^2] for U1..U4 [N, N, N, N m]."""
    b, d = v[V_KF], v[V_KM]
    t, r, y = 1 / (4 * b), 1 / (2 * b), 1 / (4 * d)
    return (t * U1 + -r * U3 + y * U4, t * U1 + -r * U2 + -y * U4,
            t * U1 + r * U3 + y * U4, t * U1 + r * U2 + -y * U4)


@law
def _clamp(x, lo, hi):
    return sm.min(sm.max(x, lo), hi)


@law
def mix(U1, U2, U3, U4, v, clip):
    """Rotor speeds [rad/s] and the clipping sum_i |w_i^2 asked - given| [(rad/s)^2].

    In squared speeds the request is c + (-P, -R, P, R) + (Y, -Y, Y, -Y) with
    c = U1/(4 Kf), R = U2/(2 Kf), P = U3/(2 Kf), Y = U4/(4 Km). Pair (1, 3)
    sits at a = c + Y within [lo + |P|, hi - |P|], pair (2, 4) at b = c - Y
    within [lo + |R|, hi - |R|]: P and R are scaled together until both
    intervals exist, the thrust is clamped to what they allow, the yaw to what
    is left. min/max only, so it holds for every scalar type; the clipping is
    exactly zero when the request was within the limits.
    """
    lo, hi = v[V_LO], v[V_HI]
    if clip:
        q0, q1, q2, q3 = squared_speeds(U1, U2, U3, U4, v)
        g0, g1 = _clamp(q0, lo, hi), _clamp(q1, lo, hi)
        g2, g3 = _clamp(q2, lo, hi), _clamp(q3, lo, hi)
        clipping = sm.abs(q0 - g0) + sm.abs(q1 - g1) + sm.abs(q2 - g2) + sm.abs(q3 - g3)
        return sm.sqrt(g0), sm.sqrt(g1), sm.sqrt(g2), sm.sqrt(g3), clipping
    b, d = v[V_KF], v[V_KM]
    c0, R0, P0, Y0 = U1 / (4 * b), U2 / (2 * b), U3 / (2 * b), U4 / (4 * d)
    half_range = 0.5 * (hi - lo)
    scale = half_range / sm.max(half_range, sm.max(sm.abs(P0), sm.abs(R0)))
    P, R = scale * P0, scale * R0
    aP, aR = sm.abs(P), sm.abs(R)
    c = _clamp(c0, lo + 0.5 * (aP + aR), hi - 0.5 * (aP + aR))
    Y = _clamp(Y0, sm.max(lo + aP - c, c - hi + aR), sm.min(hi - aP - c, c - lo - aR))
    dc, dY, dP, dR = c - c0, Y - Y0, P - P0, R - R0
    clipping = (sm.abs(dc + dY - dP) + sm.abs(dc - dY - dR) + sm.abs(dc + dY + dP)
                + sm.abs(dc - dY + dR))
    # The clamp only removes rounding here.
    return (sm.sqrt(_clamp(c + Y - P, lo, hi)), sm.sqrt(_clamp(c - Y - R, lo, hi)),
            sm.sqrt(_clamp(c + Y + P, lo, hi)), sm.sqrt(_clamp(c - Y + R, lo, hi)), clipping)


@law
def freeze(amount, scale):
    """1 while a limit removes nothing (amount = 0), 0 once it removes ``scale`` or more."""
    return 1.0 - sm.min(amount / scale, 1.0)

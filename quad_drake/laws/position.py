"""The translational integral backstepping law (docs/equations.md §2.1 (*), §2.3)."""

from quad_drake.laws.binding import law
from quad_drake.laws.layout import G_CHANNELS, G_PER_CHANNEL
from quad_drake.scalar_math import DRAKE_MATH as sm  # noqa: F401 (rebound by bind)

__all__ = ["channel_command", "position_command"]


@law
def channel_command(e_a, rate_d, accel_d, chi, rate, g, channel):
    """§2.1 (*) on one channel: U = a_d + (1 - c_a^2 + lambda) e_a + (c_a + c_b) e_b
    - c_a lambda chi, with e_b = c_a e_a + rate_d + lambda chi - rate.

    g: the gain vector (quad_drake.laws.layout), channel: 0..5 for x, y, z,
    roll, pitch, yaw.
    """
    k = G_CHANNELS + G_PER_CHANNEL * channel
    e_b = g[k] * e_a + rate_d + g[k + 1] * chi - rate
    return accel_d + g[k + 2] * e_a + g[k + 3] * e_b - g[k + 4] * chi


@law
def position_command(x, ref, chi, g, feedforward):
    """Commanded accelerations (Ux, Uy, Uz) [m/s^2] and the errors e_a [m] (the integral rates).

    x: plant 12-state; ref: [p_d (m), v_d (m/s), a_d (m/s^2)] for x, y, z;
    chi: integrals of the position errors [m s]; the a_d feed-forward is
    dropped unless ``feedforward``.
    """
    e0, e1, e2 = ref[0] - x[0], ref[1] - x[1], ref[2] - x[2]
    a0, a1, a2 = (ref[6], ref[7], ref[8]) if feedforward else (0.0, 0.0, 0.0)
    return (
        channel_command(e0, ref[3], a0, chi[0], x[6], g, 0),
        channel_command(e1, ref[4], a1, chi[1], x[7], g, 1),
        channel_command(e2, ref[5], a2, chi[2], x[8], g, 2),
        e0,
        e1,
        e2,
    )

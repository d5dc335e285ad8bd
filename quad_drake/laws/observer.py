"""The external-acceleration observer of the drag-aware controller (docs/equations.md §16)."""

from quad_drake.laws.binding import law
from quad_drake.laws.layout import V_KF, V_MASS
from quad_drake.laws.rotation import rotation_from_euler
from quad_drake.scalar_math import DRAKE_MATH as sm  # noqa: F401 (rebound by bind)

__all__ = ["external_acceleration", "observer_rates"]


@law
def external_acceleration(f, x, w0, w1, w2, w3, v):
    """R f - (Kf sum w_i^2 / m) R e_z [m/s^2] (world): what is not the rotors' thrust in
    the measured acceleration.

    f: the specific force an accelerometer measures, R^T (a + g e_z) [m/s^2] (body); x:
    the Euler 12-state the controller sees (its R); w0..w3: the rotors' measured speeds
    [rad/s]; v: the controller's vehicle vector (its mass and Kf). The result is the
    drag, the wind, any push, and what the controller's model has wrong about mass and
    thrust, as one acceleration.
    """
    R = rotation_from_euler(x[3], x[4], x[5])
    thrust = v[V_KF] * (w0 * w0 + w1 * w1 + w2 * w2 + w3 * w3) / v[V_MASS]
    a, b, c = R
    return (
        a[0] * f[0] + b[0] * f[1] + c[0] * (f[2] - thrust),
        a[1] * f[0] + b[1] * f[1] + c[1] * (f[2] - thrust),
        a[2] * f[0] + b[2] * f[1] + c[2] * (f[2] - thrust),
    )


@law
def observer_rates(raw, estimate, bandwidth):
    """d/dt of the estimate: bandwidth (raw - estimate) [m/s^3], a first-order low-pass of
    bandwidth [rad/s] on each axis."""
    return (
        bandwidth * (raw[0] - estimate[0]),
        bandwidth * (raw[1] - estimate[1]),
        bandwidth * (raw[2] - estimate[2]),
    )

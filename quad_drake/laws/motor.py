"""Motor dynamics: a first-order lag from commanded to actual rotor speed."""

from quad_drake.laws.binding import law
from quad_drake.scalar_math import DRAKE_MATH as sm  # noqa: F401 (rebound by bind)

__all__ = ["motor_lag"]


@law
def motor_lag(commanded, actual, time_constant):
    """omega_dot = (omega_cmd - omega) / time_constant [rad/s^2], per rotor (scalars or arrays)."""
    return (commanded - actual) / time_constant

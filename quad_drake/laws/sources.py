"""Two sources of the loop: a sensor's measurement (bias and held noise) and a push's pulse."""

from quad_drake.laws.binding import law
from quad_drake.scalar_math import DRAKE_MATH as sm  # noqa: F401 (rebound by bind)

__all__ = ["measured", "pulse"]


@law
def measured(true, bias, noise):
    """A measured state entry: true + bias + noise (the state's units; scalars or arrays)."""
    return true + bias + noise


@law
def pulse(force, on):
    """A push's force while it is on (on: 1) and zero otherwise [N]; scalars or arrays."""
    return force * on

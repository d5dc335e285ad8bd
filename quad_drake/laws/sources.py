"""Sources of the loop: a sensor's measurement (bias and held noise), a push's pulse, and an
inertial sensor's sample (bias random walk, white noise, saturation)."""

from quad_drake.laws.binding import law
from quad_drake.scalar_math import DRAKE_MATH as sm  # noqa: F401 (rebound by bind)

__all__ = ["measured", "pulse", "inertial_measurement", "random_walk_step"]


@law
def measured(true, bias, noise):
    """A measured state entry: true + bias + noise (the state's units; scalars or arrays)."""
    return true + bias + noise


@law
def pulse(force, on):
    """A push's force while it is on (on: 1) and zero otherwise [N]; scalars or arrays."""
    return force * on


@law
def inertial_measurement(true, bias, white, noise_density, rate, limit):
    """One axis of an IMU sample (docs/equations.md §13): sat(true + bias + n), with n the
    white noise of density ``noise_density`` [unit/sqrt(Hz)] sampled at ``rate`` [Hz]
    (std noise_density sqrt(rate)) from the standard normal ``white``; sat clamps to
    +-``limit`` [unit]."""
    value = true + bias + noise_density * sm.sqrt(rate) * white
    return sm.min(sm.max(value, -limit), limit)


@law
def random_walk_step(bias, white, random_walk, rate):
    """The bias one sample later: bias + random_walk / sqrt(rate) w, a random walk of
    ``random_walk`` [unit/sqrt(s)] sampled at ``rate`` [Hz] (w: standard normal)."""
    return bias + random_walk / sm.sqrt(rate) * white

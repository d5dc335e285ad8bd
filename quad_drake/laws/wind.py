"""The wind's drag on the vehicle, and the gust history played back (docs/equations.md §5)."""

from quad_drake.laws.binding import law
from quad_drake.scalar_math import DRAKE_MATH as sm  # noqa: F401 (rebound by bind)

__all__ = ["drag_force", "sampled_value"]


@law
def drag_force(k, air_x, air_y, air_z, vx, vy, vz):
    """F = k |v_air - v| (v_air - v) [N]: quadratic drag of the relative wind (world frame)."""
    rx, ry, rz = air_x - vx, air_y - vy, air_z - vz
    speed = sm.sqrt(rx * rx + ry * ry + rz * rz)
    return k * speed * rx, k * speed * ry, k * speed * rz


@law
def sampled_value(samples, row, period, count, t):
    """samples[row] (one value every ``period`` s from t = 0, ``count`` of them) at time t,
    linear between samples and held past the last."""
    position = t / period
    k = int(position)
    if k >= count - 1:
        return samples[row, count - 1]
    if k < 0:
        return samples[row, 0]
    fraction = position - k
    return samples[row, k] + fraction * (samples[row, k + 1] - samples[row, k])

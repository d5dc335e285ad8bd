"""Named disturbance and model-error cases for the paper mission.

Each case changes one block of a scenario in place: the disturbance
table of docs/results.md (examples/disturbance_cases.py) and the robustness columns of the
pipeline comparison (examples/compare_pipelines.py) fly the same cases.
"""

from __future__ import annotations

import math
from collections.abc import Callable

__all__ = ["wind_1n", "push", "model_error", "sensor_noise", "DISTURBANCE_CASES"]


def wind_1n(direction) -> Callable:
    """1 N of drag on the hovering vehicle along ``direction`` (a unit vector), plus light gusts."""

    def apply(s):
        speed = math.sqrt(1.0 / s.wind.drag_coefficient)
        s.wind.mean_velocity = [speed * d for d in direction]
        s.wind.gusts.intensity = [0.3, 0.3, 0.15]
        s.wind.gusts.seed = 1

    return apply


def push(s) -> None:
    """0.2 N s along x at t = 10 s."""
    s.push.impulse, s.push.time = [0.2, 0.0, 0.0], 10.0


def model_error(s) -> None:
    """The plant heavier, with larger inertias and weaker thrust than the controller's model."""
    for key, factor in (
        ("mass", 1.15),
        ("Ixx", 1.3),
        ("Iyy", 1.3),
        ("Izz", 1.3),
        ("Kf", 0.95),
        ("Km", 1.05),
        ("Jr", 1.2),
    ):
        setattr(s.model_error, key, factor)


def sensor_noise(s) -> None:
    """White noise on what the controller sees, at 100 Hz (seeded)."""
    s.sensor_noise.position_std, s.sensor_noise.attitude_std = 0.002, 0.001745
    s.sensor_noise.velocity_std, s.sensor_noise.rate_std = 0.01, 0.008727
    s.sensor_noise.period, s.sensor_noise.seed = 0.01, 1


#: name -> (bundled scenario to start from, or None for the given one; the change).
DISTURBANCE_CASES = {
    "none": (None, lambda s: None),
    "1 N wind from +x, gusts 0.3/0.3/0.15 m/s": (None, wind_1n((1.0, 0.0, 0.0))),
    "1 N wind from -y, gusts 0.3/0.3/0.15 m/s": (None, wind_1n((0.0, -1.0, 0.0))),
    "push 0.2 N s along x at 10 s": (None, push),
    "mass x1.15, inertias x1.3, Kf x0.95, Km x1.05, Jr x1.2": (None, model_error),
    "sensor noise 2 mm, 0.1 deg, 1 cm/s, 0.5 deg/s at 100 Hz": (None, sensor_noise),
    "motor lag 0.1196 s (retuned gains)": ("paper_forest_motor_lag", lambda s: None),
}

"""The action levels and how a normalised action in [-1, 1] maps to physical commands.

Every environment's action space is ``Box(-1, 1, (4,), float64)``; ``ActionScaling`` maps
it affinely onto the command of the chosen level, ``u = offset + scale * a``:

``"thrust_rates"``
    u = (T [N], p [rad/s], q [rad/s], r [rad/s]): the collective thrust over
    [0, T_max] with T_max = 4 Kf max_rotor_speed^2 (a[0] = -1: no thrust, +1: T_max), and
    the body-rate commands (roll, pitch, yaw rates about the body axes) over
    [-max_body_rates, +max_body_rates]. A body-rate loop (``BodyRateController``) and the
    project's desaturating rotor mixer turn them into rotor speeds.
``"rotor_speeds"``
    u = (omega_1..omega_4) [rad/s] in the airframe's rotor order, each over
    [min_rotor_speed, max_rotor_speed]; fed to the plant as they are (through the
    scenario's motor lag when it has one).

The scaling uses the controller-side vehicle (the scenario's ``vehicle``), as a flight
controller would; the plant may fly a different one (``model_error``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from quad_drake.params import QuadrotorParams

__all__ = [
    "ACTION_LEVELS",
    "ActionScaling",
    "action_scaling",
    "DEFAULT_MAX_BODY_RATES",
    "check_max_body_rates",
]

#: The selectable command levels (QuadrotorNavigationEnv's ``action_level``).
ACTION_LEVELS = ("thrust_rates", "rotor_speeds")
#: Default largest body-rate commands (roll, pitch, yaw) [rad/s] of the "thrust_rates" level.
DEFAULT_MAX_BODY_RATES = (3.0, 3.0, 1.5)


@dataclass(frozen=True)
class ActionScaling:
    """u = offset + scale * a: the physical command u of the normalised action a in [-1, 1].

    names and units: each command's name and unit; low = offset - scale and high = offset +
    scale are the commands of a = -1 and a = +1.
    """

    level: str
    offset: tuple[float, ...]
    scale: tuple[float, ...]
    names: tuple[str, ...]
    units: tuple[str, ...]

    @property
    def low(self) -> np.ndarray:
        """The command of a = -1 (each entry in its unit)."""
        return np.subtract(self.offset, self.scale)

    @property
    def high(self) -> np.ndarray:
        """The command of a = +1 (each entry in its unit)."""
        return np.add(self.offset, self.scale)

    def to_command(self, action) -> np.ndarray:
        """The physical command of the normalised ``action`` (4,) (no clipping)."""
        return np.add(self.offset, np.multiply(self.scale, np.asarray(action, float)))

    def to_action(self, command) -> np.ndarray:
        """The normalised action of the physical ``command`` (4,) (may leave [-1, 1])."""
        return (np.asarray(command, float) - self.offset) / np.asarray(self.scale)

    def describe(self) -> str:
        """One line per command: its name, unit and range."""
        return "\n".join(
            f"a[{i}] -> {name} = {o:.6g} + {s:.6g} a [{unit}], over [{o - s:.6g}, {o + s:.6g}]"
            for i, (name, unit, o, s) in enumerate(
                zip(self.names, self.units, self.offset, self.scale)
            )
        )


def check_max_body_rates(max_body_rates, *, owner: str = "QuadrotorNavigationEnv") -> tuple:
    """``max_body_rates`` as 3 floats [rad/s], or ValueError naming the argument."""
    try:
        if any(isinstance(v, bool | str) for v in max_body_rates):
            raise TypeError("not a number")
        values = tuple(float(v) for v in max_body_rates)
    except (TypeError, ValueError):
        raise ValueError(
            f"{owner}.max_body_rates = {max_body_rates!r}: must be 3 numbers "
            f"(roll, pitch, yaw rates [rad/s])"
        ) from None
    if len(values) != 3 or not all(math.isfinite(v) and v > 0 for v in values):
        raise ValueError(
            f"{owner}.max_body_rates = {max_body_rates!r}: must be 3 finite numbers > 0 "
            f"(roll, pitch, yaw rates [rad/s])"
        )
    return values


def action_scaling(
    level: str, params: QuadrotorParams, max_body_rates=DEFAULT_MAX_BODY_RATES
) -> ActionScaling:
    """The scaling of ``level`` (ACTION_LEVELS) for the vehicle ``params``."""
    if level == "thrust_rates":
        rates = check_max_body_rates(max_body_rates)
        half = 0.5 * params.max_thrust()
        return ActionScaling(
            level=level,
            offset=(half, 0.0, 0.0, 0.0),
            scale=(half, *rates),
            names=("collective_thrust", "roll_rate_p", "pitch_rate_q", "yaw_rate_r"),
            units=("N", "rad/s", "rad/s", "rad/s"),
        )
    if level == "rotor_speeds":
        lo, hi = params.min_rotor_speed, params.max_rotor_speed
        middle, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        return ActionScaling(
            level=level,
            offset=(middle,) * 4,
            scale=(half,) * 4,
            names=("omega1", "omega2", "omega3", "omega4"),
            units=("rad/s",) * 4,
        )
    raise ValueError(
        f"QuadrotorNavigationEnv.action_level = {level!r}: valid levels are "
        f"{', '.join(ACTION_LEVELS)}"
    )

"""Gains and switches of the integral backstepping controller.

No `from __future__ import annotations`: yaml_load_typed needs real field types.
"""

import math
import os
from dataclasses import dataclass, fields
from pathlib import Path

from quad_drake.config import ConfigError, check_nonnegative, check_positive, load_validated

__all__ = [
    "BacksteppingGains",
    "bundled_gains_path",
    "bundled_gains_names",
    "ATTITUDE_DERIVATIVE_MODES",
    "HEADING_SOURCES",
    "MIXER_MODES",
]

#: Sources of the desired roll/pitch rates and accelerations (equations.md §2.4).
ATTITUDE_DERIVATIVE_MODES = ("zero", "filter", "flatness")
#: The yaw at which the attitude-reference solver turns the commanded
#: acceleration into roll and pitch: the vehicle's measured heading, or the
#: yaw reference (the paper's Eq. 17).
HEADING_SOURCES = ("measured", "reference")
#: How the rotor mixer meets the rotor limits (quad_drake.controller.mixer).
MIXER_MODES = ("desaturating", "clip")


@dataclass
class BacksteppingGains:
    """Integral backstepping gains (equations.md §2) and controller switches.

    Each channel y in (roll, pitch, yaw, z, x, y) has a pair (c_a, c_b) [1/s]
    and an integral gain lambda [1/s^2]; the error dynamics have the
    characteristic polynomial s^3 + (c_a+c_b) s^2 + (c_a c_b+1+lambda) s + lambda c_b.
    Defaults: G_rec of equations.md §6 for the attitude and yaw loops; the
    position loop is stiffer than G_rec (see the comments on c7..c12 and
    lambda4..6).
    """

    c1: float = 25.0  # roll angle error gain [1/s]
    c2: float = 25.0  # roll rate error gain [1/s]
    c3: float = 25.0  # pitch angle error gain [1/s]
    c4: float = 25.0  # pitch rate error gain [1/s]
    c5: float = 6.0  # yaw angle error gain [1/s]
    c6: float = 6.0  # yaw rate error gain [1/s]
    # Position gains: G_rec's c = 3 gives a 12 % overshoot on a 1 m step (the
    # zero at -K_I/K_P of the PID-equivalent loop); c = 5, c' = 4 (K_P = 22,
    # K_D = 9, K_I = 4) measured 5.8 % (x) / 7.8 % (z) and tracks better.
    c7: float = 5.0  # z position error gain [1/s]
    c8: float = 4.0  # z velocity error gain [1/s]
    c9: float = 5.0  # x position error gain [1/s]
    c10: float = 4.0  # x velocity error gain [1/s]
    c11: float = 5.0  # y position error gain [1/s]
    c12: float = 4.0  # y velocity error gain [1/s]
    lambda1: float = 1.0  # roll integral gain [1/s^2]
    lambda2: float = 1.0  # pitch integral gain [1/s^2]
    lambda3: float = 1.0  # yaw integral gain [1/s^2]
    # Position integral gains: lambda = 2 (K_I = 8) rather than G_rec's 1. The
    # integral mode's time constant halves (5.07 s -> 2.43 s at hover), so a
    # constant 1 N wind on the paper mission leaves 0.07-0.4 cm after the 5 s
    # hold instead of 0.66-1.44 cm, for 4.3 % (x) / 7.5 % (z) overshoot on a
    # 1 m step instead of 3.2 / 4.5 %.
    lambda4: float = 2.0  # z integral gain [1/s^2]
    lambda5: float = 2.0  # x integral gain [1/s^2]
    lambda6: float = 2.0  # y integral gain [1/s^2]
    # Drop what the paper drops (§2.4): the reference-acceleration feed-forward,
    # the desired-angle rates/accelerations and the yaw feed-forward terms; the
    # attitude law then uses the small-angle model of Eq. 12.
    paper_faithful: bool = False
    # Desired roll/pitch rates and accelerations: "zero" (the paper), "filter"
    # (second-order command filter on the solver output) or "flatness" (from the
    # reference jerk and snap, §2.4 b). Ignored (zero) when paper_faithful.
    attitude_derivatives: str = "flatness"
    filter_bandwidth: float = 40.0  # command filter natural frequency [rad/s]
    filter_damping: float = 1.0  # command filter damping ratio [-]
    tilt_limit_deg: float = 35.0  # max commanded tilt of the thrust vector [deg]
    # Lower bound on g + Uz, the commanded vertical specific thrust [m/s^2]
    # (0.2 g); keeps the desired angles defined when a fall is commanded.
    min_vertical_acceleration: float = 1.9612
    gyro_compensation: bool = True  # cancel the rotor gyroscopic torque (§2.2)
    anti_windup: bool = True  # freeze the integrals while a limit acts (§3.2)
    # Rotor limits: "desaturating" gives up yaw, then thrust, before roll and
    # pitch; "clip" clips each rotor on its own (the paper). "clip" when paper_faithful.
    mixer: str = "desaturating"
    # Yaw used to solve for roll_d, pitch_d: "measured" (the heading the vehicle
    # has, so the thrust points where the position loop asks even while it
    # turns) or "reference" (Eq. 17). "reference" when paper_faithful.
    heading: str = "measured"
    # Rotor-speed loop (equations.md §14): the motors' first-order lag is part of the
    # design. The mixer's speeds become the desired ones w_d, and the motors are commanded
    # w_cmd = w + tau (w_d' + k_w (w_d - w)) from their measured speeds w, with tau the
    # vehicle's motor_time_constant and w_d' the derivative of the whole law along the
    # model's flow (the flatness feed-forward one derivative higher: the reference's
    # crackle). Needs a simulation with a motor lag (the measured speeds are its state).
    rotor_speed_loop: bool = False
    # k_w [1/s]: the rotor-speed error's decay rate. 25/s keeps the command within the
    # 0-260 rad/s range of OS4's rotors for the 1 m steps of the envelope (w - w_d jumps
    # where the reference's snap does) yet settles 8 times faster than the motor itself.
    rotor_speed_gain: float = 25.0
    # Drag-aware control (equations.md §16): bandwidth [rad/s] of the observer that
    # estimates the acceleration which is not the rotors' thrust (drag, wind, pushes,
    # mass error) from the accelerometer, the attitude and the rotor speeds, and takes
    # it out of the reference acceleration the feed-forward asks for. 0: off.
    disturbance_observer_bandwidth: float = 0.0

    def validate(self) -> "BacksteppingGains":
        """Raises ConfigError (a ValueError) naming the first bad gain."""
        name = "BacksteppingGains"
        for i in range(1, 13):
            check_positive(name, f"c{i}", getattr(self, f"c{i}"))
        for i in range(1, 7):
            # lambda = 0 is allowed: it switches the integral action off.
            check_nonnegative(name, f"lambda{i}", getattr(self, f"lambda{i}"))
        if self.attitude_derivatives not in ATTITUDE_DERIVATIVE_MODES:
            raise ConfigError(
                f"{name}.attitude_derivatives = {self.attitude_derivatives!r}: "
                f"valid values are {', '.join(ATTITUDE_DERIVATIVE_MODES)}"
            )
        for key, valid in (("mixer", MIXER_MODES), ("heading", HEADING_SOURCES)):
            if getattr(self, key) not in valid:
                raise ConfigError(
                    f"{name}.{key} = {getattr(self, key)!r}: valid values are {', '.join(valid)}"
                )
        check_positive(name, "filter_bandwidth", self.filter_bandwidth)
        check_positive(name, "filter_damping", self.filter_damping)
        check_positive(name, "tilt_limit_deg", self.tilt_limit_deg)
        if self.tilt_limit_deg >= 90:
            raise ConfigError(f"{name}.tilt_limit_deg = {self.tilt_limit_deg!r}: must be < 90")
        check_positive(name, "min_vertical_acceleration", self.min_vertical_acceleration)
        check_positive(name, "rotor_speed_gain", self.rotor_speed_gain)
        check_nonnegative(
            name, "disturbance_observer_bandwidth", self.disturbance_observer_bandwidth
        )
        if self.disturbance_observer_bandwidth > 0 and self.paper_faithful:
            raise ConfigError(
                f"{name}.disturbance_observer_bandwidth = "
                f"{self.disturbance_observer_bandwidth!r} with paper_faithful: "
                "the paper's law drops the acceleration feed-forward the "
                "observer acts through"
            )
        if self.rotor_speed_loop and self.effective_attitude_derivatives == "filter":
            raise ConfigError(
                f"{name}.rotor_speed_loop = true with attitude_derivatives = "
                "'filter': the rotor-speed loop differentiates the law along "
                "the reference, which needs 'flatness' (or 'zero')"
            )
        for f in fields(self):
            if f.type is bool and not isinstance(getattr(self, f.name), bool):
                raise ConfigError(
                    f"{name}.{f.name} = {getattr(self, f.name)!r}: must be true or false"
                )
        return self

    @property
    def effective_attitude_derivatives(self) -> str:
        """The mode actually used ("zero" whenever paper_faithful)."""
        return "zero" if self.paper_faithful else self.attitude_derivatives

    @property
    def effective_mixer(self) -> str:
        """The mixer mode actually used ("clip" whenever paper_faithful)."""
        return "clip" if self.paper_faithful else self.mixer

    @property
    def effective_heading(self) -> str:
        """The solver's yaw source actually used ("reference" whenever paper_faithful)."""
        return "reference" if self.paper_faithful else self.heading

    @property
    def tilt_limit(self) -> float:
        """Tilt limit [rad]."""
        return math.radians(self.tilt_limit_deg)

    def channel(self, axis: str) -> tuple[float, float, float]:
        """(c_a, c_b, lambda) of "roll", "pitch", "yaw", "z", "x" or "y"."""
        index = {"roll": 1, "pitch": 2, "yaw": 3, "z": 4, "x": 5, "y": 6}[axis]
        return (
            getattr(self, f"c{2 * index - 1}"),
            getattr(self, f"c{2 * index}"),
            getattr(self, f"lambda{index}"),
        )

    @classmethod
    def from_yaml(cls, filename: str | os.PathLike) -> "BacksteppingGains":
        """Loads and validates gains from a YAML file (missing fields keep defaults)."""
        return load_validated(cls, filename)

    #: A scenario may name a shipped gain set: ``controller: tuned_crazyflie``, or
    #: ``controller: {gains: tuned_crazyflie, tilt_limit_deg: 30}`` to change some of it.
    YAML_PRESET_KEY = "gains"

    @classmethod
    def yaml_preset(cls, name: str) -> "BacksteppingGains":
        """The config loader's hook for ``YAML_PRESET_KEY``: the shipped gain set ``name``."""
        try:
            path = bundled_gains_path(name)
        except FileNotFoundError as e:
            raise ConfigError(str(e)) from None
        return load_validated(cls, path)


_GAINS_DIR = Path(__file__).resolve().parent.parent / "gains"


def bundled_gains_names() -> list[str]:
    """Names of the gain sets shipped in quad_drake/gains (without .yaml)."""
    return sorted(p.stem for p in _GAINS_DIR.glob("*.yaml"))


def bundled_gains_path(name: str) -> Path:
    """Path of a shipped gain set, e.g. ``bundled_gains_path("tuned")``."""
    path = _GAINS_DIR / f"{name}.yaml"
    if not path.is_file():
        raise FileNotFoundError(
            f"no bundled gains {name!r} (have: {', '.join(bundled_gains_names()) or 'none'})"
        )
    return path

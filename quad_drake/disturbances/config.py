"""The scenario's disturbance and model-error blocks: yaml-loadable dataclasses.

No `from __future__ import annotations` here: Drake's yaml_load_typed reads the
dataclass field types at run time and needs real types, not strings.

Every block defaults to "off" (``is_active`` False); an inactive block adds
nothing to the diagram, so a scenario without these keys flies exactly as
before.
"""

import dataclasses
import math
from dataclasses import dataclass, field

from quad_drake.config import (
    ConfigError,
    check_finite,
    check_integer,
    check_nonnegative,
    check_positive,
)
from quad_drake.params import QuadrotorParams

__all__ = [
    "GustConfig",
    "WindConfig",
    "PushConfig",
    "SensorNoiseConfig",
    "ModelErrorConfig",
    "MotorConfig",
    "Disturbances",
    "DEFAULT_DRAG_COEFFICIENT",
    "MIN_GUST_AIRSPEED",
]

#: k = rho C_d A / 2 [N s^2/m^2] of OS4 (assumption: the simulator files give
#: no drag data). rho = 1.225 kg/m^3, C_d A = 0.073 m^2: a bluff body of about
#: the frame's frontal area (0.6 m span, arms, battery and motors) at C_d ~ 1.
#: It gives 1 N of drag at 4.71 m/s of relative wind.
DEFAULT_DRAG_COEFFICIENT = 0.045

#: Floor on the Dryden filters' airspeed V [m/s]: the filters are singular at V = 0.
MIN_GUST_AIRSPEED = 1.0


def _check_vector(owner: str, name: str, value, *, nonnegative: bool = False) -> None:
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 3:
        raise ConfigError(f"{owner}.{name} = {value!r}: must have 3 entries")
    for i, x in enumerate(value):
        (check_nonnegative if nonnegative else check_finite)(owner, f"{name}[{i}]", x)


@dataclass
class GustConfig:
    """Dryden turbulence (MIL-HDBK-1797 forms) added to the mean wind.

    Components: u along the horizontal mean wind (world x when the mean wind
    has no horizontal part), v horizontal and 90 deg to the left of u, w
    vertical (world z). The length scales follow MIL-HDBK-1797's convention,
    in which L_v and L_w are half those of MIL-F-8785C; the defaults are its
    low-altitude scales at h = 10 m (the paper's goal altitude):
    L_u = h / (0.177 + 0.000823 h)^1.2 (h in ft), L_v = L_u / 2, L_w = h / 2.
    """

    intensity: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # m/s, sigma_u, v, w
    length_scale: list[float] = field(
        default_factory=lambda: [67.37, 33.68, 5.0]
    )  # m, L_u, L_v, L_w (MIL-HDBK-1797)
    # m/s, V of the filters (the speed at which the frozen turbulence field
    # passes the vehicle); 0: max(|wind.mean_velocity|, 1 m/s), right for a
    # vehicle near hover, which is carried through the field by the mean wind.
    airspeed: float = 0.0
    sample_period: float = 0.05  # s, step of the exact discretisation; linear in between
    seed: int = 0  # numpy default_rng seed of the white noise

    @property
    def is_active(self) -> bool:
        return any(s != 0 for s in self.intensity)

    def validate(self, *, name: str = "wind.gusts") -> "GustConfig":
        _check_vector(name, "intensity", self.intensity, nonnegative=True)
        _check_vector(name, "length_scale", self.length_scale)
        for i, x in enumerate(self.length_scale):
            check_positive(name, f"length_scale[{i}]", x)
        check_nonnegative(name, "airspeed", self.airspeed)
        check_positive(name, "sample_period", self.sample_period)
        check_integer(name, "seed", self.seed)
        return self


@dataclass
class WindConfig:
    """Wind: a constant mean velocity plus Dryden gusts, acting through quadratic drag.

    The force on the vehicle is F = k |v_air - v| (v_air - v) (world frame),
    with v_air the wind velocity and v the vehicle's. Without any wind
    configured the vehicle flies without drag, as in the paper's model.
    """

    mean_velocity: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # m/s, world
    drag_coefficient: float = DEFAULT_DRAG_COEFFICIENT  # N s^2/m^2, k = rho C_d A / 2
    gusts: GustConfig = field(default_factory=GustConfig)  # Dryden turbulence

    @property
    def is_active(self) -> bool:
        return self.drag_coefficient > 0 and (
            any(x != 0 for x in self.mean_velocity) or self.gusts.is_active
        )

    @property
    def blows(self) -> bool:
        """Whether the air moves (a mean wind or gusts), whatever the drag coefficient."""
        return any(x != 0 for x in self.mean_velocity) or self.gusts.is_active

    def acts_on(self, vehicle) -> bool:
        """Whether this wind acts on ``vehicle`` (QuadrotorParams): through its
        aerodynamics when it has them (vehicle.has_aero), else through this block's drag."""
        return self.blows if vehicle.has_aero else self.is_active

    @property
    def gust_airspeed(self) -> float:
        """V [m/s] of the Dryden filters (see GustConfig.airspeed)."""
        if self.gusts.airspeed > 0:
            return self.gusts.airspeed
        return max(math.hypot(*self.mean_velocity), MIN_GUST_AIRSPEED)

    def validate(self, *, name: str = "wind") -> "WindConfig":
        _check_vector(name, "mean_velocity", self.mean_velocity)
        check_nonnegative(name, "drag_coefficient", self.drag_coefficient)
        self.gusts.validate(name=f"{name}.gusts")
        return self


@dataclass
class PushConfig:
    """A push: a rectangular force pulse impulse / duration on [time, time + duration)."""

    impulse: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # N s, world frame
    time: float = 0.0  # s, start of the pulse
    duration: float = 0.05  # s, length of the pulse

    @property
    def is_active(self) -> bool:
        return any(x != 0 for x in self.impulse)

    @property
    def edges(self) -> tuple[float, float]:
        """(start, end) of the pulse [s]: the integrator must stop at both."""
        return (float(self.time), float(self.time + self.duration))

    @property
    def force(self) -> list[float]:
        """The force during the pulse [N], world frame."""
        return [x / self.duration for x in self.impulse]

    def validate(self, *, name: str = "push") -> "PushConfig":
        _check_vector(name, "impulse", self.impulse)
        check_nonnegative(name, "time", self.time)
        check_positive(name, "duration", self.duration)
        return self


@dataclass
class SensorNoiseConfig:
    """Noise and bias on the state the controller sees (the loggers keep the true state).

    measured = state + bias + noise; the noise is Gaussian, independent per
    component and per sample, held for ``period`` and a pure function of
    (seed, sample index). Standard deviations apply to each of the 3 axes.
    """

    seed: int = 0  # numpy default_rng((seed, k)) draws sample k
    period: float = 0.005  # s, sample-and-hold period of the noise
    position_std: float = 0.0  # m
    attitude_std: float = 0.0  # rad, roll, pitch, yaw
    velocity_std: float = 0.0  # m/s
    rate_std: float = 0.0  # rad/s, Euler-angle rates
    position_bias: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # m
    attitude_bias: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # rad
    velocity_bias: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # m/s
    rate_bias: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # rad/s

    _GROUPS = ("position", "attitude", "velocity", "rate")

    @property
    def std(self) -> list[float]:
        """Per-component standard deviation of the 12-state's noise."""
        return [getattr(self, f"{g}_std") for g in self._GROUPS for _ in range(3)]

    @property
    def bias(self) -> list[float]:
        """The 12-state's bias."""
        return [float(x) for g in self._GROUPS for x in getattr(self, f"{g}_bias")]

    @property
    def is_active(self) -> bool:
        return any(x != 0 for x in self.std + self.bias)

    def validate(self, *, name: str = "sensor_noise") -> "SensorNoiseConfig":
        check_integer(name, "seed", self.seed)
        check_positive(name, "period", self.period)
        for g in self._GROUPS:
            check_nonnegative(name, f"{g}_std", getattr(self, f"{g}_std"))
            _check_vector(name, f"{g}_bias", getattr(self, f"{g}_bias"))
        return self


@dataclass
class ModelErrorConfig:
    """The simulated vehicle differs from the controller's model by these factors.

    The plant flies scenario.vehicle with each field multiplied by its
    factor; the controller keeps scenario.vehicle.
    """

    mass: float = 1.0  # factor on the mass [-]
    Ixx: float = 1.0  # factor on Ixx [-]
    Iyy: float = 1.0  # factor on Iyy [-]
    Izz: float = 1.0  # factor on Izz [-]
    Kf: float = 1.0  # factor on the thrust coefficient [-]
    Km: float = 1.0  # factor on the drag-moment coefficient [-]
    Jr: float = 1.0  # factor on the rotor inertia [-]

    _FIELDS = ("mass", "Ixx", "Iyy", "Izz", "Kf", "Km", "Jr")

    @property
    def is_active(self) -> bool:
        return any(getattr(self, f) != 1.0 for f in self._FIELDS)

    def validate(self, *, name: str = "model_error") -> "ModelErrorConfig":
        for f in self._FIELDS:
            check_positive(name, f, getattr(self, f))
        return self

    def apply(self, params: QuadrotorParams, *, name: str = "model_error") -> QuadrotorParams:
        """``params`` with each field multiplied by its factor, validated."""
        self.validate(name=name)
        try:
            return dataclasses.replace(
                params, **{f: getattr(params, f) * getattr(self, f) for f in self._FIELDS}
            ).validate()
        except ConfigError as e:
            raise ConfigError(f"{name} makes the plant invalid: {e}") from None


@dataclass
class MotorConfig:
    """First-order lag from commanded to actual rotor speed.

    OS4's motor + module transfer function has its dominant pole at
    -8.36 rad/s, i.e. time_constant = 0.1196 s (equations.md §5.1); its DC
    gain (0.937) is taken as 1, which the integral action absorbs anyway.
    """

    time_constant: float = 0.0  # s; 0: ideal rotors (speed = command)

    @property
    def is_active(self) -> bool:
        return self.time_constant > 0

    def validate(self, *, name: str = "motor") -> "MotorConfig":
        check_nonnegative(name, "time_constant", self.time_constant)
        return self


@dataclass
class Disturbances:
    """The blocks add_tracking_loop inserts around plant and controller (all off by default).

    Model error is not here: it is the plant_params of add_tracking_loop.
    """

    wind: WindConfig = field(default_factory=WindConfig)
    push: PushConfig = field(default_factory=PushConfig)
    sensor_noise: SensorNoiseConfig = field(default_factory=SensorNoiseConfig)
    motor: MotorConfig = field(default_factory=MotorConfig)

    @property
    def is_active(self) -> bool:
        return any(c.is_active for c in (self.wind, self.push, self.sensor_noise, self.motor))

    def validate(self) -> "Disturbances":
        self.wind.validate()
        self.push.validate()
        self.sensor_noise.validate()
        self.motor.validate()
        return self

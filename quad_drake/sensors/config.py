"""The sensors' scenario blocks (docs/equations.md §13).

No `from __future__ import annotations`: Drake's yaml_load_typed reads the field types at
run time.
"""

import math
from dataclasses import dataclass, field

from quad_drake.config import (
    ConfigError,
    check_finite,
    check_integer,
    check_nonnegative,
    check_positive,
)
from quad_drake.limits import MAX_SENSOR_RATE_HZ

__all__ = ["ImuConfig", "MocapConfig", "Sensors", "RangeSensorConfig", "MAX_RANGE_RAYS"]


def check_rate(name: str, rate) -> None:
    """Raises ConfigError unless ``name``.rate is a rate in (0, MAX_SENSOR_RATE_HZ] Hz."""
    check_positive(name, "rate", rate)
    if rate > MAX_SENSOR_RATE_HZ:
        raise ConfigError(
            f"{name}.rate = {rate!r} Hz: at most {MAX_SENSOR_RATE_HZ:g} Hz (each "
            f"sample ends an integrator step)"
        )


@dataclass
class ImuConfig:
    """An inertial measurement unit: a 3-axis accelerometer and a 3-axis gyroscope.

    Each axis: y_k = sat(x(t_k) + b_k + n_k) at t_k = k / rate, with white noise n_k of
    density ``*_noise_density`` (std density sqrt(rate)), a bias b that starts at
    ``*_initial_bias`` and walks with ``*_random_walk`` (b_{k+1} = b_k + random_walk /
    sqrt(rate) w_k), and sat the clamp to +-``*_range`` (0: none). The accelerometer
    measures the specific force R^T (a + g e_z) [m/s^2] in the body frame, the gyroscope
    the body rates [rad/s]. The defaults are Kalibr's example IMU (ethz-asl/kalibr wiki,
    "IMU Noise Model": the ADIS16448 of the VI-Sensor), a MEMS unit of the common grade;
    the ranges are the ADIS16448 datasheet's (+-18 g, +-1000 deg/s).
    """

    enabled: bool = False  # whether the IMU is on the plant (its samples logged)
    rate: float = 200.0  # Hz; Kalibr example update_rate
    accel_noise_density: float = 2.0e-3  # (m/s^2)/sqrt(Hz); Kalibr example
    accel_random_walk: float = 3.0e-3  # (m/s^2)/sqrt(s) = m/s^3/sqrt(Hz); Kalibr example
    gyro_noise_density: float = 1.6968e-4  # (rad/s)/sqrt(Hz); Kalibr example
    gyro_random_walk: float = 1.9393e-5  # (rad/s)/sqrt(s) = rad/s^2/sqrt(Hz); Kalibr example
    accel_range: float = 18 * 9.80665  # m/s^2; ADIS16448 datasheet +-18 g
    gyro_range: float = math.radians(1000.0)  # rad/s; ADIS16448 datasheet +-1000 deg/s
    accel_initial_bias: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # m/s^2
    gyro_initial_bias: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])  # rad/s
    seed: int = 0  # the noise streams' seed (sample k is a function of (seed, k))

    def validate(self, name: str = "imu") -> "ImuConfig":
        """Raises ConfigError naming the first bad field; returns self."""
        if not isinstance(self.enabled, bool):
            raise ConfigError(f"{name}.enabled = {self.enabled!r}: must be true or false")
        check_rate(name, self.rate)
        for f in (
            "accel_noise_density",
            "accel_random_walk",
            "gyro_noise_density",
            "gyro_random_walk",
            "accel_range",
            "gyro_range",
        ):
            check_nonnegative(name, f, getattr(self, f))
        for f in ("accel_initial_bias", "gyro_initial_bias"):
            value = getattr(self, f)
            if not isinstance(value, (list, tuple)) or len(value) != 3:
                raise ConfigError(f"{name}.{f} = {value!r}: must have 3 entries")
            for i, x in enumerate(value):
                check_finite(name, f"{f}[{i}]", x)
        check_integer(name, "seed", self.seed)
        return self


@dataclass
class MocapConfig:
    """A motion-capture (or GNSS + compass) pose source: position and attitude, late and lossy.

    Sample k is taken of the true pose at t_k = k / rate and delivered ``latency`` s later
    (rounded to whole samples); the position gets white noise of ``position_std`` [m] per
    axis, the attitude a small rotation with white components of ``attitude_std`` [rad]
    (body frame); each sample is lost with probability ``dropout`` (the output holds the
    last delivered pose and ``valid`` is 0). The defaults are of an optical system (Vicon
    and OptiTrack specify sub-millimetre noise at 100-360 Hz and a few ms of latency):
    assumptions of that order, not a datasheet's.
    """

    enabled: bool = False  # whether the pose source is on the plant (its samples logged)
    rate: float = 100.0  # Hz
    latency: float = 0.01  # s, from the pose to its delivery
    position_std: float = 1e-3  # m per axis
    attitude_std: float = 0.005  # rad per axis (0.29 deg)
    dropout: float = 0.0  # probability that a sample is lost, in [0, 1)
    seed: int = 0  # the noise's and dropouts' seed (sample k is a function of (seed, k))

    def validate(self, name: str = "mocap") -> "MocapConfig":
        """Raises ConfigError naming the first bad field; returns self."""
        if not isinstance(self.enabled, bool):
            raise ConfigError(f"{name}.enabled = {self.enabled!r}: must be true or false")
        check_rate(name, self.rate)
        for f in ("latency", "position_std", "attitude_std", "dropout"):
            check_nonnegative(name, f, getattr(self, f))
        if self.dropout >= 1:
            raise ConfigError(
                f"{name}.dropout = {self.dropout!r}: must be < 1 (a probability "
                f"that some samples arrive)"
            )
        if self.latency * self.rate > 1000:
            raise ConfigError(
                f"{name}.latency = {self.latency!r} s at rate = {self.rate!r} Hz:"
                f" more than 1000 samples in flight"
            )
        check_integer(name, "seed", self.seed)
        return self


@dataclass
class Sensors:
    """The sensors a flight carries (each off unless enabled): add_tracking_loop's
    ``sensors``, from the scenario's ``imu`` and ``mocap`` blocks."""

    imu: ImuConfig = field(default_factory=ImuConfig)
    mocap: MocapConfig = field(default_factory=MocapConfig)

    def validate(self) -> "Sensors":
        self.imu.validate()
        self.mocap.validate()
        return self


#: Most rays one scan may cast (each is tested against every obstacle).
MAX_RANGE_RAYS = 20000
#: Longest range a lidar may have [m] (a long-range unit's class).
MAX_SENSOR_RANGE_M = 1000.0


@dataclass
class RangeSensorConfig:
    """A scanning lidar at the vehicle's centre, fixed to the body (the scenario's
    ``sensor:`` block; used by ``planner.kind: online``).

    Rays fan out in the body frame over ``horizontal_fov`` (centred on body x) in
    ``horizontal_resolution`` steps and over ``vertical_fov`` (centred on the body's
    x-y plane) in ``vertical_resolution`` steps. Each scan, taken every 1/rate s, gives
    per ray the exact distance to the first surface of a trunk, a box or the ground
    (z = 0) within ``max_range``, plus Gaussian noise of ``range_std``; a ray returns
    nothing with probability ``dropout`` (the mapper then learns nothing from it). The
    defaults are a wide-angle spinning lidar of the Ouster OS0's class (360 x 90 deg; 46
    beams 2 deg apart, 2 deg in azimuth; 10 m range). A narrow vertical field (a 30 deg
    VLP-16) cannot see the space just above and below the vehicle, which the planner
    needs known free (docs/equations.md §17.3).
    """

    horizontal_fov: float = 360.0  # deg, azimuth span centred on body x
    horizontal_resolution: float = 2.0  # deg between azimuths
    vertical_fov: float = 90.0  # deg, elevation span centred on the body x-y plane
    vertical_resolution: float = 2.0  # deg between elevations
    max_range: float = 10.0  # m; beyond it a ray returns "nothing within range"
    rate: float = 10.0  # Hz, scans per second
    range_std: float = 0.01  # m, Gaussian noise on each range (1 sigma)
    dropout: float = 0.01  # probability that a ray returns nothing at all
    seed: int = 0  # the noise's seed (scan k is a function of (seed, k))

    def validate(self, name: str = "sensor") -> "RangeSensorConfig":
        """Raises ConfigError naming the first bad field; returns self."""
        check_rate(name, self.rate)
        check_positive(name, "horizontal_fov", self.horizontal_fov)
        if self.horizontal_fov > 360.0:
            raise ConfigError(f"{name}.horizontal_fov = {self.horizontal_fov!r} deg: at most 360")
        check_nonnegative(name, "vertical_fov", self.vertical_fov)
        if self.vertical_fov >= 180.0:
            raise ConfigError(f"{name}.vertical_fov = {self.vertical_fov!r} deg: must be < 180")
        check_positive(name, "horizontal_resolution", self.horizontal_resolution)
        check_positive(name, "vertical_resolution", self.vertical_resolution)
        check_positive(name, "max_range", self.max_range)
        if self.max_range > MAX_SENSOR_RANGE_M:
            raise ConfigError(
                f"{name}.max_range = {self.max_range!r} m: at most {MAX_SENSOR_RANGE_M:g} m"
            )
        check_nonnegative(name, "range_std", self.range_std)
        check_finite(name, "dropout", self.dropout)
        if not 0.0 <= self.dropout < 1.0:
            raise ConfigError(f"{name}.dropout = {self.dropout!r}: a probability in [0, 1)")
        check_integer(name, "seed", self.seed)
        rays = self.ray_counts()
        if rays[0] * rays[1] > MAX_RANGE_RAYS:
            raise ConfigError(
                f"{name}: {rays[0]} azimuths x {rays[1]} elevations = {rays[0] * rays[1]} rays "
                f"per scan (> {MAX_RANGE_RAYS}): use a coarser horizontal_resolution "
                f"({self.horizontal_resolution!r} deg) or vertical_resolution "
                f"({self.vertical_resolution!r} deg)"
            )
        return self

    def ray_counts(self) -> tuple[int, int]:
        """(azimuths, elevations) of one scan."""
        full = self.horizontal_fov >= 360.0 - 1e-9
        h = int(math.floor(self.horizontal_fov / self.horizontal_resolution + 1e-9))
        h = max(h, 1) if full else h + 1
        v = int(math.floor(self.vertical_fov / self.vertical_resolution + 1e-9)) + 1
        return h, v

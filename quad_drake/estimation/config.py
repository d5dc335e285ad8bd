"""The state estimator's scenario block (docs/equations.md §15).

No `from __future__ import annotations`: Drake's yaml_load_typed reads the field types at
run time.
"""

import typing
from dataclasses import dataclass

from quad_drake.config import ConfigError, check_nonnegative, check_positive

__all__ = ["EstimatorConfig"]


@dataclass
class EstimatorConfig:
    """An error-state EKF fed by the IMU and the mocap (estimation.ErrorStateEkf, §15).

    The initial standard deviations set the covariance P at t = 0 around the initial state
    the filter is given (in a simulation: the vehicle's true start; the first mocap fix then
    takes over). The bias ones are PX4 EKF2's switch-on defaults (EKF2_GBIAS_INIT 0.1 rad/s,
    "5.7 deg/sec 1-sigma", PX4/PX4-Autopilot PR #4554; EKF2_ABIAS_INIT 0.2 m/s^2;
    EKF2_ANGERR_INIT 0.1 rad), the position and velocity ones assumptions of a vehicle set down
    by hand. The noise fields are null by default: the filter then takes the IMU's and the
    mocap's own figures from their configs (ImuConfig, MocapConfig): a filter tuned to the
    sensors it reads. A number given overrides the sensor's (a mistuned filter, on purpose).
    """

    enabled: bool = False  # whether the EKF runs on the IMU and mocap samples
    # Whether the controller flies on the estimate (true) or on the true state with the
    # filter running alongside, logged, for comparison (false).
    feeds_controller: bool = True
    initial_position_std: float = 0.1  # m per axis (assumption)
    initial_velocity_std: float = 0.1  # m/s per axis (assumption)
    initial_attitude_std: float = 0.1  # rad per axis; PX4 EKF2_ANGERR_INIT
    initial_accel_bias_std: float = 0.2  # m/s^2 per axis; PX4 EKF2_ABIAS_INIT
    initial_gyro_bias_std: float = 0.1  # rad/s per axis; PX4 EKF2_GBIAS_INIT
    # Process noise; null: ImuConfig's value of the same name.
    accel_noise_density: typing.Optional[float] = None  # (m/s^2)/sqrt(Hz)
    gyro_noise_density: typing.Optional[float] = None  # (rad/s)/sqrt(Hz)
    accel_random_walk: typing.Optional[float] = None  # (m/s^2)/sqrt(s)
    gyro_random_walk: typing.Optional[float] = None  # (rad/s)/sqrt(s)
    # Measurement noise; null: MocapConfig's position_std and attitude_std.
    position_std: typing.Optional[float] = None  # m per axis
    attitude_std: typing.Optional[float] = None  # rad per axis
    # A mocap fix whose innovation's squared Mahalanobis distance (6 dof) exceeds this is
    # rejected; 0: every fix is fused. (PX4 EKF2 gates each fusion likewise, in sigmas.)
    innovation_gate: float = 0.0

    _INITIAL = (
        "initial_position_std",
        "initial_velocity_std",
        "initial_attitude_std",
        "initial_accel_bias_std",
        "initial_gyro_bias_std",
    )
    _NOISE = (
        "accel_noise_density",
        "gyro_noise_density",
        "accel_random_walk",
        "gyro_random_walk",
        "position_std",
        "attitude_std",
    )

    def validate(self, name: str = "estimator") -> "EstimatorConfig":
        """Raises ConfigError naming the first bad field; returns self."""
        if not isinstance(self.enabled, bool):
            raise ConfigError(f"{name}.enabled = {self.enabled!r}: must be true or false")
        if not isinstance(self.feeds_controller, bool):
            raise ConfigError(
                f"{name}.feeds_controller = {self.feeds_controller!r}: must be true or false"
            )
        for f in self._INITIAL:
            check_positive(name, f, getattr(self, f))
        for f in self._NOISE:
            value = getattr(self, f)
            if value is not None:
                check_nonnegative(name, f, value)
        check_nonnegative(name, "innovation_gate", self.innovation_gate)
        return self

    def check_inputs(
        self, imu_enabled: bool, mocap_enabled: bool, sensor_noise_active: bool
    ) -> None:
        """ConfigError unless an enabled filter has both its sensors and is the one source
        of the controller's state."""
        if not self.enabled:
            return
        if not (imu_enabled and mocap_enabled):
            raise ConfigError(
                "estimator.enabled = true needs imu.enabled and mocap.enabled: "
                "the filter reads both"
            )
        if self.feeds_controller and sensor_noise_active:
            raise ConfigError(
                "estimator.feeds_controller = true with sensor_noise: both "
                "would give the controller its state; use one"
            )

    def noise(self, imu, mocap) -> dict:
        """The six noise figures the filter uses: this block's, or the sensors' (ImuConfig
        ``imu``, MocapConfig ``mocap``) where null. Raises ConfigError when the mocap's
        position and attitude noise are both zero and not overridden (the update would
        trust a perfect fix and P would lose its positive definiteness)."""
        out = {}
        for f in self._NOISE:
            own = getattr(self, f)
            source = mocap if f in ("position_std", "attitude_std") else imu
            out[f] = float(own if own is not None else getattr(source, f))
        for f in ("position_std", "attitude_std"):
            if out[f] <= 0:
                raise ConfigError(
                    f"estimator.{f} = {out[f]!r} (from "
                    f"{'estimator' if getattr(self, f) is not None else 'mocap'}"
                    f".{f}): the filter needs a measurement noise > 0; set "
                    f"estimator.{f}"
                )
        return out

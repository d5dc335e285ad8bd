"""The vehicle's sensors as Drake systems (docs/equations.md §13): what a real quadrotor
measures, with the noise, bias, rate and range of a real unit."""

from quad_drake.sensors.config import ImuConfig, MocapConfig, Sensors
from quad_drake.sensors.imu import ImuSensor, imu_white_noise
from quad_drake.sensors.mocap import MocapSensor, mocap_draws

__all__ = [
    "ImuConfig",
    "ImuSensor",
    "imu_white_noise",
    "MocapConfig",
    "MocapSensor",
    "mocap_draws",
    "Sensors",
]

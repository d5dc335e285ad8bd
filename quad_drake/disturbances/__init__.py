"""Disturbances and model error as systems of the Drake diagram.

- config.py: the scenario's blocks (wind, push, sensor_noise, model_error,
  motor) and the Disturbances bundle that add_tracking_loop takes.
- wind.py: Dryden gusts (MIL-HDBK-1797) and WindForce, the drag of the wind.
- push.py: PushForce, a rectangular force pulse.
- sensor.py: SensorNoise, between the plant and the controller.
- motor.py: MotorDynamics, a first-order lag on the rotor speeds.

Each is seeded and deterministic, and an inactive block adds no system.
"""

from quad_drake.disturbances.config import (
    DEFAULT_DRAG_COEFFICIENT,
    Disturbances,
    GustConfig,
    ModelErrorConfig,
    MotorConfig,
    PushConfig,
    SensorNoiseConfig,
    WindConfig,
)
from quad_drake.disturbances.motor import MotorDynamics, MotorDynamics_
from quad_drake.disturbances.push import PushForce
from quad_drake.disturbances.sensor import SensorNoise
from quad_drake.disturbances.wind import WindForce

__all__ = [
    "Disturbances",
    "GustConfig",
    "WindConfig",
    "PushConfig",
    "SensorNoiseConfig",
    "ModelErrorConfig",
    "MotorConfig",
    "DEFAULT_DRAG_COEFFICIENT",
    "WindForce",
    "PushForce",
    "SensorNoise",
    "MotorDynamics",
    "MotorDynamics_",
]

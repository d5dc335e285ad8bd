"""What FusedVehicle and BatchedVehicle share: their checked configuration, the vehicle
law's parameter vectors, and one vehicle's continuous state."""

from __future__ import annotations

import math

import numpy as np

from quad_drake.gym.actions import ACTION_LEVELS
from quad_drake.gym.rate_controller import BodyRateGains
from quad_drake.laws.layout import vehicle_vector
from quad_drake.params import QuadrotorParams
from quad_drake.plant import PLANT_MODELS, plant_state_from_euler, state_size

__all__ = ["VehicleModel"]


class VehicleModel:
    """A mixin of the vehicle systems: ``_configure`` checks and keeps their arguments.

    Attributes: level ("thrust_rates" or "rotor_speeds"), params (the controller's model of
    the vehicle: the rate loop and the mixer), plant_params (the simulated vehicle), model
    (the plant model), motor_time_constant [s] (0: ideal rotors), rate_gains, state_size
    (the plant's states, 12 or 13).
    """

    def _configure(
        self,
        owner: str,
        level: str,
        params: QuadrotorParams | None,
        plant_params: QuadrotorParams | None,
        model: str,
        motor_time_constant: float,
        rate_gains: BodyRateGains | None,
    ) -> None:
        if level not in ACTION_LEVELS:
            raise ValueError(
                f"{owner} level = {level!r}: valid levels are {', '.join(ACTION_LEVELS)}"
            )
        if model not in PLANT_MODELS:
            raise ValueError(
                f"{owner} model = {model!r}: valid models are {', '.join(PLANT_MODELS)}"
            )
        if (
            isinstance(motor_time_constant, bool)
            or not isinstance(motor_time_constant, int | float)
            or not (motor_time_constant >= 0 and math.isfinite(motor_time_constant))
        ):
            raise ValueError(
                f"{owner} motor_time_constant = {motor_time_constant!r}: must be a "
                f"finite number >= 0 (s)"
            )
        self.level = level
        self.params = (params or QuadrotorParams()).validate()
        self.plant_params = (plant_params or self.params).validate()
        self.model = model
        self.motor_time_constant = float(motor_time_constant)
        self.rate_gains = (rate_gains or BodyRateGains()).validate()
        self.state_size = state_size(model)
        self._thrust_rates = level == "thrust_rates"
        self._quaternion = model == "quaternion"
        self._paper = model == "paper"
        self._cv = np.array(vehicle_vector(self.params))
        self._pv = np.array(vehicle_vector(self.plant_params))
        self._k = self.rate_gains.as_vector()

    def initial_state(self, euler_state) -> np.ndarray:
        """One vehicle's continuous state for the Euler 12-state ``euler_state``: the
        plant's, then (rotors lagged) the 4 rotor speeds at the simulated vehicle's hover
        speed [rad/s]."""
        x = plant_state_from_euler(np.asarray(euler_state, float), self.model)
        if self.motor_time_constant > 0:
            x = np.concatenate([x, np.full(4, self.plant_params.hover_rotor_speed())])
        return x

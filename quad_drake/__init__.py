"""quad-drake: quadrotor obstacle avoidance with integral backstepping as a Drake diagram."""

from quad_drake.config import ConfigError
from quad_drake.controller import BacksteppingGains, IntegralBacksteppingController
from quad_drake.params import QuadrotorParams
from quad_drake.plant import QuadrotorPlant, QuadrotorPlant_

__all__ = ["BacksteppingGains", "ConfigError", "IntegralBacksteppingController",
           "QuadrotorParams", "QuadrotorPlant", "QuadrotorPlant_"]

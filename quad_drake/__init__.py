"""quad-drake: quadrotor obstacle avoidance with integral backstepping as a Drake diagram."""

from quad_drake.config import ConfigError
from quad_drake.params import QuadrotorParams
from quad_drake.plant import QuadrotorPlant, QuadrotorPlant_

__all__ = ["ConfigError", "QuadrotorParams", "QuadrotorPlant", "QuadrotorPlant_"]

"""quad-drake: quadrotor obstacle avoidance with integral backstepping as a Drake diagram.

The names below are imported on first use (quad_drake.lazy), so that ``import
quad_drake`` and the command line's ``--help`` and ``--version`` do not load Drake.
"""

from quad_drake.lazy import lazy_exports

__all__ = [
    "BacksteppingGains",
    "ConfigError",
    "IntegralBacksteppingController",
    "QuadrotorParams",
    "QuadrotorPlant",
    "QuadrotorPlant_",
]

__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "controller": ("BacksteppingGains", "IntegralBacksteppingController"),
        "config": ("ConfigError",),
        "params": ("QuadrotorParams",),
        "plant": ("QuadrotorPlant", "QuadrotorPlant_"),
    },
)

"""The online planner's scenario block (docs/equations.md §17).

No `from __future__ import annotations`: Drake's yaml_load_typed reads the field types at
run time.
"""

from dataclasses import dataclass

from quad_drake.config import ConfigError, check_finite, check_integer, check_positive
from quad_drake.sensors.config import check_rate

__all__ = ["OnlinePlannerConfig"]


@dataclass
class OnlinePlannerConfig:
    """The online planner's settings (the scenario's ``online:`` block; used by
    ``planner.kind: online``, with the ``sensor:`` block's lidar).

    The planner inflates the map by planner.safety_margin + the vehicle radius + half a
    map cell's diagonal (map_inflation) and flies trajectory.average_speed and
    trajectory.max_acceleration.
    """

    rate: float = 10.0  # Hz, replans per second
    map_resolution: float = 0.1  # m, the occupancy map's cell edge
    # m, farthest local goal from the reference position; 0: the sensor's max_range
    horizon: float = 0.0
    timeout: float = 60.0  # s of flight after which the mission stops short of the goal
    candidates: int = 8  # path points tried as local goals per replan, farthest first
    # The guide search runs on every guide_stride-th map cell per axis (2: 8x fewer cells);
    # the local goal and the trajectory are checked on the full map.
    guide_stride: int = 2
    # Unknown cells count as free for the guide search, at (1 + this) times a move's length:
    # of two routes it prefers the one through space already seen unless the other is much
    # shorter, and it does not climb over trunks whose tops it has not seen.
    unknown_surcharge: float = 0.5
    # The guide's A* weighs its distance-to-goal bound by this (weighted A*): 1 is optimal,
    # larger takes far fewer cells for a guide at most that factor longer.
    guide_heuristic_weight: float = 1.3
    # m beyond the map's inflation where the guide pays the surcharge too: it keeps to the
    # middle of gaps, where a trajectory's end can be safe.
    guide_clearance: float = 0.3
    # A guide move's vertical component counts this many times: climbing over unseen
    # treetops is dearer than going round.
    vertical_weight: float = 3.0
    # m: unknown pockets thinner than this (the gaps between the lidar's beams) count as
    # free when a trajectory is checked; every obstacle is assumed at least this wide.
    min_obstacle_size: float = 0.3

    def validate(self, name: str = "online") -> "OnlinePlannerConfig":
        """Raises ConfigError naming the first bad field; returns self."""
        check_rate(name, self.rate)
        for key in ("map_resolution", "timeout", "min_obstacle_size"):
            check_positive(name, key, getattr(self, key))
        # Fields with a lower bound: (field, bound, what the bound keeps true).
        for key, low, why in (
            ("horizon", 0.0, " (0: the sensor's max_range)"),
            ("guide_clearance", 0.0, ""),
            ("unknown_surcharge", 0.0, ""),
            ("guide_heuristic_weight", 1.0, ""),
            ("vertical_weight", 1.0, ""),
        ):
            value = getattr(self, key)
            check_finite(name, key, value)
            if value < low:
                raise ConfigError(f"{name}.{key} = {value!r}: must be >= {low:g}{why}")
        for key in ("candidates", "guide_stride"):
            check_integer(name, key, getattr(self, key), minimum=1)
        return self

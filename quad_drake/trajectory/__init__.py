"""Reference trajectories the trajectory source plays, as Drake PiecewisePolynomials.

- ``quintic``: the paper's rest-to-rest quintic segments between waypoints.
- ``min_snap``: minimum-snap polynomials through the waypoints (Mellinger and
  Kumar 2011), time-scaled to the limits and checked for clearance.
"""

from quad_drake.trajectory.min_snap import (
    MinSnapClearanceError,
    MinSnapConfig,
    MinSnapSolution,
    MinSnapTrajectory,
    plan_min_snap_trajectory,
    solve_min_snap,
)
from quad_drake.trajectory.quintic import (
    PEAK_ACCELERATION_FACTOR,
    PEAK_SPEED_FACTOR,
    TRAJECTORY_KINDS,
    QuinticTrajectory,
    SegmentTiming,
    TrajectoryConfig,
    plan_quintic_trajectory,
    quintic_segment_timing,
)

__all__ = [
    "TRAJECTORY_KINDS",
    "TrajectoryConfig",
    "SegmentTiming",
    "QuinticTrajectory",
    "quintic_segment_timing",
    "plan_quintic_trajectory",
    "PEAK_ACCELERATION_FACTOR",
    "PEAK_SPEED_FACTOR",
    "MinSnapConfig",
    "MinSnapSolution",
    "MinSnapTrajectory",
    "MinSnapClearanceError",
    "solve_min_snap",
    "plan_min_snap_trajectory",
]

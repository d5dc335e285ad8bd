"""Reference trajectories the trajectory source plays, as Drake PiecewisePolynomials.

- ``quintic``: the paper's rest-to-rest quintic segments between waypoints.
"""

from quad_drake.trajectory.quintic import (PEAK_ACCELERATION_FACTOR, PEAK_SPEED_FACTOR,
                                           TRAJECTORY_KINDS, QuinticTrajectory, SegmentTiming,
                                           TrajectoryConfig, plan_quintic_trajectory,
                                           quintic_segment_timing)

__all__ = [
    "TRAJECTORY_KINDS", "TrajectoryConfig", "SegmentTiming", "QuinticTrajectory",
    "quintic_segment_timing", "plan_quintic_trajectory",
    "PEAK_ACCELERATION_FACTOR", "PEAK_SPEED_FACTOR",
]

"""Offline path planning (plain numpy/scikit-image; no pydrake systems).

Pipeline (the paper's Section "Path planning"): World (bounds, trees, boxes)
-> occupancy grid (``grid.py``) -> Dijkstra raw path of cell centres
(``dijkstra.py``) -> condensed straight segments (``condense.py``), all behind
:func:`plan_path`. Lengths are in metres, times in seconds.

Its peer, :func:`plan_gcs` (``gcs.py``, pydrake): convex free regions (Iris)
-> a smooth rest-to-rest trajectory by Graphs of Convex Sets; imported on
first use, so that the grid planner stays free of pydrake.
"""

from quad_drake.planning.condense import condense_path, path_length
from quad_drake.planning.dijkstra import NoPathError, grid_dijkstra
from quad_drake.planning.grid import OccupancyGrid, build_occupancy_grid
from quad_drake.planning.planner import PlannerConfig, PlanResult, plan_path
from quad_drake.planning.world import Bounds, Box, PathClearance, Tree, World

__all__ = [
    "World", "Tree", "Box", "Bounds", "PathClearance",
    "PlannerConfig", "PlanResult", "plan_path", "NoPathError",
    "OccupancyGrid", "build_occupancy_grid", "grid_dijkstra",
    "condense_path", "path_length",
    "GcsConfig", "GcsPlan", "plan_gcs",
]


_LAZY = {"GcsConfig", "GcsPlan", "plan_gcs"}


def __getattr__(name):
    # The GCS planner needs pydrake; importing it only when asked keeps
    # ``import quad_drake.planning`` light for the grid planner.
    if name in _LAZY:
        from quad_drake.planning import gcs

        return getattr(gcs, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

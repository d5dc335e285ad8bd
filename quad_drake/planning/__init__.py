"""Offline path planning (plain numpy/scikit-image; no pydrake systems).

Pipeline (the paper's Section "Path planning"): World (bounds, trees, boxes)
-> occupancy grid (``grid.py``) -> Dijkstra raw path of cell centres
(``dijkstra.py``) -> condensed straight segments (``condense.py``), all behind
:func:`plan_path`. Lengths are in metres, times in seconds.

Its peer, :func:`plan_gcs` (``gcs.py``, pydrake): convex free regions (Iris)
-> a smooth rest-to-rest trajectory by Graphs of Convex Sets. Every name here
is imported on first use (quad_drake.lazy), so that the grid planner stays
free of pydrake.
"""

from quad_drake.lazy import lazy_exports

__all__ = [
    "World",
    "Tree",
    "Box",
    "Bounds",
    "PathClearance",
    "PlannerConfig",
    "PlanResult",
    "plan_path",
    "NoPathError",
    "OccupancyGrid",
    "build_occupancy_grid",
    "grid_dijkstra",
    "condense_path",
    "path_length",
    "GcsConfig",
    "GcsPlan",
    "plan_gcs",
]

__getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "condense": ("condense_path", "path_length"),
        "dijkstra": ("NoPathError", "grid_dijkstra"),
        "grid": ("OccupancyGrid", "build_occupancy_grid"),
        "planner": ("PlannerConfig", "PlanResult", "plan_path"),
        "world": ("Bounds", "Box", "PathClearance", "Tree", "World"),
        "gcs": ("GcsConfig", "GcsPlan", "plan_gcs"),
    },
)

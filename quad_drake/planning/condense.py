"""Condensing a discrete path into a few straight, collision-free segments.

The paper's step: from the current point, jump to the farthest later point of
the path that a straight segment reaches without collision; repeat from there
until the goal. "Without collision" is the exact test
``World.segments_clear(p_i, p_j, min_clearance)`` against the obstacle solids
(min_clearance = vehicle radius + safety margin), evaluated for all later
points j at once.
"""

from __future__ import annotations

import numpy as np

from quad_drake.planning.world import World

__all__ = ["condense_path", "path_length"]


def path_length(points) -> float:
    """Length [m] of the polyline through ``points`` (shape (N, 3))."""
    p = np.asarray(points, dtype=float)
    return float(np.sum(np.linalg.norm(np.diff(p, axis=0), axis=1)))


def condense_path(points, world: World, *, min_clearance: float, progress=None) -> np.ndarray:
    """Indices into ``points`` of the condensed path (first and last included).

    Args:
        points: (N, 3) path [m]; consecutive points must be joined by
            collision-free segments (true for a planner raw path).
        world: the obstacles.
        min_clearance: clearance [m] every segment must keep from every
            obstacle surface (vehicle radius + safety margin).
        progress: called as progress(i, N) with the index reached after each jump.

    Raises:
        ValueError if some step points[i] -> points[i+1] of the input is
        itself not collision-free (then no progress is possible from i).
    """
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) < 1:
        raise ValueError(f"points: expected an (N, 3) array with N >= 1, got shape {p.shape}")
    indices = [0]
    i = 0
    while i < len(p) - 1:
        later = np.arange(i + 1, len(p))
        clear = world.segments_clear(
            np.broadcast_to(p[i], (len(later), 3)), p[later], min_clearance
        )
        if not clear[0]:
            raise ValueError(
                f"path step {i} -> {i + 1} ({p[i].tolist()} -> {p[i + 1].tolist()}) keeps "
                f"less than {min_clearance} m from the obstacles; cannot condense"
            )
        i = int(later[np.nonzero(clear)[0][-1]])
        indices.append(i)
        if progress is not None:
            progress(i, len(p) - 1)
    return np.asarray(indices, dtype=int)

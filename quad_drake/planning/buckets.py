"""Dijkstra with a bucket queue (Dial's algorithm): the same optimal cost, no heap.

Every move costs at least the cell size r (r, r sqrt 2, r sqrt 3). Put each
reached cell in bucket floor(d / r) of its tentative distance d: two cells
of one bucket differ by less than r, so neither can improve the other, and
all cells of the lowest non-empty bucket are final together, in any order.
A move adds less than 2 r, so only three buckets are ever in use (a ring).
That makes the search linear in the cells it reaches instead of n log n,
and the result is Dijkstra's: the optimal cost (among several optimal
paths it may return another one than the heap search of dijkstra.py).

A* (astar.py) does not help there: on the paper forest the optimal path is
1.7 times the straight distance (it goes round a tree line), so with the
exact empty-grid bound as heuristic it still reaches most of the free cells.

Compiled with numba (``cache=True``). Memory per cell: distance (8 bytes),
the move that reached it (1), settled (1) and the padded grid (1), plus the
buckets: about 0.1 GB at 8.4 million cells, about half the heap search's
of dijkstra.py.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from quad_drake.planning.dijkstra import NoPathError, padded_3d_search

__all__ = ["grid_dijkstra_buckets"]


@njit(cache=True, nogil=True)
def _append(bucket, size, value):
    if size == bucket.shape[0]:
        grown = np.empty(2 * bucket.shape[0], np.int64)
        grown[:size] = bucket[:size]
        bucket = grown
    bucket[size] = value
    return bucket, size + 1


@njit(cache=True, nogil=True)  # nogil: a progress thread can report a long search
def _search(flat, start, target, steps, lengths, cell):
    """(cost, move index per cell: -1 unreached, else the move that reached it).

    flat: the grid padded by one occupied cell on every side, flattened, so
    that a move is an index offset (``steps``) and needs no bounds test.
    """
    n = flat.size
    distance = np.full(n, np.inf)
    came_by = np.full(n, -1, np.int8)
    settled = np.zeros(n, np.bool_)
    ring = [np.empty(1 << 12, np.int64) for _ in range(3)]
    sizes = np.zeros(3, np.int64)
    distance[start] = 0.0
    ring[0], sizes[0] = _append(ring[0], 0, start)
    k = 0
    while sizes[0] + sizes[1] + sizes[2] > 0:
        b = k % 3
        bucket = ring[b]
        # Cells added to this bucket while it is processed go to k + 1 or k + 2.
        for e in range(sizes[b]):
            index = bucket[e]
            if settled[index]:
                continue
            settled[index] = True
            d = distance[index]
            if index == target:
                return d, came_by
            for m in range(steps.shape[0]):
                neighbour = index + steps[m]
                if not flat[neighbour] or settled[neighbour]:
                    continue
                candidate = d + lengths[m]
                if candidate < distance[neighbour]:
                    distance[neighbour] = candidate
                    came_by[neighbour] = m
                    # At least k + 1 even if rounding says k: a move costs >= r.
                    target_bucket = max(k + 1, int(candidate / cell)) % 3
                    ring[target_bucket], sizes[target_bucket] = _append(
                        ring[target_bucket], sizes[target_bucket], neighbour
                    )
        sizes[b] = 0
        k += 1
    return np.inf, came_by


def grid_dijkstra_buckets(
    free: np.ndarray, start, goal, *, connectivity: int, resolution: float = 1.0
) -> tuple[float, np.ndarray]:
    """Shortest path between two cells of a 3-D boolean ``free`` grid (bucket-queue Dijkstra).

    Same arguments, result and errors as quad_drake.planning.grid_dijkstra
    (3-D grids only): (cost [m], (N, 3) cell path from start to goal).
    """
    grid, start, goal, moves = padded_3d_search(
        "grid_dijkstra_buckets", free, start, goal, connectivity
    )
    resolution = float(resolution)
    lengths = resolution * np.sqrt(np.sum(moves**2, axis=1).astype(float))
    cost, came_by = _search(grid.flat, grid.first, grid.last, grid.steps, lengths, resolution)
    if not np.isfinite(cost):
        raise NoPathError.between(start, goal)
    return float(cost), grid.path(came_by)

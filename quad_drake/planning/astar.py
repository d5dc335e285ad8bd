"""A* on an occupancy grid: Dijkstra's optimal cost, guided towards the goal.

A cell is taken in order of f = g + h, with g its distance from the start and
h a lower bound on its distance to the goal: the length of the shortest
move sequence on an empty grid,

    6-connected:  h = r (a + b + c),
    26-connected: h = r (sqrt(3) c + sqrt(2) (b - c) + (a - b)),

for the cell offsets a >= b >= c (absolute, sorted) to the goal and cell size
r [m]. Both are consistent (h(u) <= |u v| + h(v) for every move u -> v), so
every cell is final when taken and the goal's g is the optimal cost. h is
shrunk by a relative 1e-12, far more than its rounding error, so that it
stays consistent in floating point too. Among equal f the larger g is taken
first (the cell nearer the goal).

Where the optimal path is close to the straight line (a random forest
taller than the flight), A* takes a few thousand cells where Dijkstra takes
the whole disc around the start: about 1-3 ms against 10 ms on the
campaign's 65 x 49 x 25 grids. Where it must go far round (the paper
forest's tree line), it takes almost as many cells as Dijkstra, each dearer.
Among equally short paths it may return another one than Dijkstra.

Compiled with numba (``cache=True``); the queue is a binary heap of (f, g,
cell) entries, a stale entry skipped when taken.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from quad_drake.planning.dijkstra import NoPathError, move_lengths, padded_3d_search

__all__ = ["grid_astar"]

_SHRINK = 1.0 - 1e-12  # keeps h consistent despite rounding


@njit(cache=True, nogil=True, inline="always")
def _before(f1, g1, f2, g2):
    """True if entry (f1, g1) is taken before (f2, g2)."""
    return f1 < f2 or (f1 == f2 and g1 > g2)


@njit(cache=True, nogil=True)
def _search(flat, shape, start, target, steps, lengths, resolution, six, dear, surcharge, weight):
    """(cost, move index per cell: -1 the start or unreached, else the move that reached it)."""
    n = flat.size
    ny, nz = shape[1], shape[2]
    gx, gy, gz = target // (ny * nz), (target // nz) % ny, target % nz
    root2, root3 = np.sqrt(2.0), np.sqrt(3.0)
    g = np.full(n, np.inf)
    taken = np.zeros(n, np.bool_)
    came_by = np.full(n, -1, np.int16)
    keys = np.empty(1 << 12)
    costs = np.empty(1 << 12)
    cells = np.empty(1 << 12, np.int64)
    g[start] = 0.0
    keys[0], costs[0], cells[0] = 0.0, 0.0, start
    size = 1
    while size:
        index, d = cells[0], costs[0]
        # Pop: the last entry sifts down from the root.
        size -= 1
        f, c, cell = keys[size], costs[size], cells[size]
        i = 0
        while True:
            child = 2 * i + 1
            if child >= size:
                break
            if child + 1 < size and _before(
                keys[child + 1], costs[child + 1], keys[child], costs[child]
            ):
                child += 1
            if not _before(keys[child], costs[child], f, c):
                break
            keys[i], costs[i], cells[i] = keys[child], costs[child], cells[child]
            i = child
        keys[i], costs[i], cells[i] = f, c, cell
        if taken[index] or d > g[index]:
            continue  # a stale entry: the cell was queued again with a lower g
        taken[index] = True
        if index == target:
            return d, came_by
        for m in range(steps.shape[0]):
            neighbour = index + steps[m]
            if taken[neighbour] or not flat[neighbour]:
                continue
            candidate = d + (
                lengths[m] * (1.0 + surcharge) if surcharge and dear[neighbour] else lengths[m]
            )
            if not candidate < g[neighbour]:
                continue
            g[neighbour] = candidate
            came_by[neighbour] = m
            a = abs(neighbour // (ny * nz) - gx)
            b = abs((neighbour // nz) % ny - gy)
            e = abs(neighbour % nz - gz)
            if six:
                h = resolution * (a + b + e)
            else:
                low, high = min(a, b, e), max(a, b, e)
                middle = a + b + e - low - high
                h = resolution * (root3 * low + root2 * (middle - low) + (high - middle))
            f = candidate + weight * h
            if size == keys.shape[0]:
                keys = np.concatenate((keys, np.empty(size)))
                costs = np.concatenate((costs, np.empty(size)))
                cells = np.concatenate((cells, np.empty(size, np.int64)))
            # Push: sift up from the end.
            i = size
            size += 1
            while i:
                parent = (i - 1) >> 1
                if not _before(f, candidate, keys[parent], costs[parent]):
                    break
                keys[i], costs[i], cells[i] = keys[parent], costs[parent], cells[parent]
                i = parent
            keys[i], costs[i], cells[i] = f, candidate, neighbour
    return np.inf, came_by


def grid_astar(
    free: np.ndarray,
    start,
    goal,
    *,
    connectivity: int,
    resolution: float = 1.0,
    dear: np.ndarray | None = None,
    surcharge: float = 0.0,
    heuristic_weight: float = 1.0,
    vertical_weight: float = 1.0,
) -> tuple[float, np.ndarray]:
    """Shortest path between two cells of a 3-D boolean ``free`` grid (A*).

    Same arguments, result and errors as quad_drake.planning.grid_dijkstra
    (3-D grids only): (cost [m], (N, 3) cell path from start to goal).
    dear: optional bool grid (free's shape): a move into a dear cell costs
    (1 + ``surcharge``) times its length (surcharge >= 0, so h stays a lower bound).
    heuristic_weight: f = g + heuristic_weight h; above 1 (weighted A*) far fewer cells
    are taken and the cost found is within that factor of the optimum (Pohl 1970).
    vertical_weight: a move's length counts its z component this many times (>= 1, so h
    stays a lower bound): climbing costs more than flying level.
    """
    grid, start, goal, moves = padded_3d_search("grid_astar", free, start, goal, connectivity)
    if dear is None or not surcharge > 0:
        flat_dear, surcharge = np.zeros(1, np.bool_), 0.0
    else:
        padded = np.zeros(grid.shape, dtype=bool)
        padded[1:-1, 1:-1, 1:-1] = dear
        flat_dear = padded.ravel()
    cost, came_by = _search(
        grid.flat,
        np.array(grid.shape, np.int64),
        grid.first,
        grid.last,
        grid.steps,
        move_lengths(moves * np.array([1, 1, vertical_weight]), resolution),
        float(resolution),
        connectivity == 6,
        flat_dear,
        float(surcharge),
        _SHRINK * float(heuristic_weight),
    )
    if not np.isfinite(cost):
        raise NoPathError.between(start, goal)
    return float(cost), grid.path(came_by)

"""Dijkstra's shortest path on an occupancy grid (6- or 26-connected).

The search is the paper's algorithm: repeatedly take the unvisited vertex with
the lowest tentative distance, relax the distance of each unvisited neighbour
through it, and mark it visited, until the goal is taken. Edge cost is the
Euclidean length of the move: ``resolution`` for a face step, ``sqrt(2)`` and
``sqrt(3)`` times it for edge and corner diagonals (26-connectivity).

The work is done by ``skimage.graph.MCP_Geometric``, a compiled (Cython)
binary-heap Dijkstra on the implicit grid graph: with unit cost in free cells
and infinite cost in occupied ones, its move cost
``|offset| * (cost_a + cost_b) / 2`` is exactly the Euclidean move length and
occupied cells are never entered. It stops as soon as the goal is settled.
Memory is a few arrays of the grid's size (about 0.9 GB for 8.4 million cells
at 0.1 m), not an explicit edge list; see benchmarks/bench_planner.py.
"""

from __future__ import annotations

import numpy as np
from skimage.graph import MCP_Geometric

__all__ = ["NoPathError", "grid_dijkstra", "check_search_input"]


class NoPathError(ValueError):
    """The goal cell cannot be reached from the start cell."""


def check_search_input(free: np.ndarray, start, goal, connectivity: int):
    """(start, goal) as int tuples; ValueError naming a bad connectivity or cell."""
    ndim = free.ndim
    if connectivity not in (2 * ndim, 3 ** ndim - 1):
        raise ValueError(f"connectivity = {connectivity!r}: must be {2 * ndim} or "
                         f"{3 ** ndim - 1} for a {ndim}-D grid")
    cells = []
    for name, index in (("start", start), ("goal", goal)):
        index = tuple(int(i) for i in index)
        if len(index) != ndim or any(not 0 <= i < n for i, n in zip(index, free.shape)):
            raise ValueError(f"{name} cell {index} is outside the grid of shape {free.shape}")
        if not free[index]:
            raise ValueError(f"{name} cell {index} is occupied")
        cells.append(index)
    return tuple(cells)


def grid_dijkstra(free: np.ndarray, start, goal, *, connectivity: int,
                  resolution: float = 1.0) -> tuple[float, np.ndarray]:
    """Shortest path between two cells of a boolean ``free`` grid (any dimension).

    Args:
        free: bool array, True where a cell may be entered.
        start, goal: integer cell indices (one entry per grid dimension).
        connectivity: 6 (face neighbours) or 26 (faces, edges and corners) in
            3-D; in general 2*ndim or 3**ndim - 1.
        resolution: cell edge length [m]; costs are in the same unit.

    Returns:
        (cost [m], path) with path an (N, ndim) int array of cell indices from
        start to goal inclusive.

    Raises:
        ValueError if start or goal is outside the grid or occupied, or the
        connectivity is invalid; NoPathError if the goal is unreachable.
    """
    free = np.asarray(free, dtype=bool)
    ndim = free.ndim
    cells = dict(zip(("start", "goal"), check_search_input(free, start, goal, connectivity)))
    fully_connected = connectivity == 3 ** ndim - 1
    costs = np.where(free, 1.0, np.inf)
    mcp = MCP_Geometric(costs, fully_connected=fully_connected,
                        sampling=(float(resolution),) * ndim)
    cumulative, _ = mcp.find_costs([cells["start"]], [cells["goal"]])
    cost = float(cumulative[cells["goal"]])
    if not np.isfinite(cost):
        raise NoPathError(f"no path from cell {cells['start']} to cell {cells['goal']}: "
                          f"the goal is not connected to the start through free cells")
    path = np.asarray(mcp.traceback(cells["goal"]), dtype=int).reshape(-1, ndim)
    return cost, path

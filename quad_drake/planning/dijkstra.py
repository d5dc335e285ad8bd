"""Dijkstra's shortest path on an occupancy grid (6- or 26-connected).

The search is the paper's algorithm: repeatedly take the unvisited vertex with
the lowest tentative distance, relax the distance of each unvisited neighbour
through it, and mark it visited, until the goal is taken. Edge cost is the
Euclidean length of the move: ``resolution`` for a face step, ``sqrt(2)`` and
``sqrt(3)`` times it for edge and corner diagonals (26-connectivity).

Compiled with numba (``cache=True``) on the implicit grid graph: the grid is
padded by one occupied cell on every side and flattened, so that a move is an
index offset and needs no bounds test. The priority queue is a tournament
tree over a list of (distance, cell) entries (a new cell is appended, a
lower distance is written in place, the taken entry is replaced by the last
one), and it takes the first of equal minima in that list. This is the
queue, move order and move lengths of ``skimage.graph.MCP_Geometric`` (unit
cost in free cells): among equally short paths the search returns the one
skimage's does, bit for bit (tests/test_planning_speed_equivalence.py).
It stops as soon as the goal is settled. Memory per cell: the queue's cross
reference (8 bytes), the move that reached it (2), the padded grid and its
cells still open (1 each), plus the queue itself (at most 24 bytes per queued
cell).
"""

from __future__ import annotations

import itertools

import numpy as np
from numba import njit

__all__ = [
    "NoPathError",
    "grid_dijkstra",
    "check_search_input",
    "grid_moves",
    "move_lengths",
    "PaddedGrid",
    "padded_3d_search",
]


class NoPathError(ValueError):
    """The goal cell cannot be reached from the start cell."""

    @classmethod
    def between(cls, start, goal) -> NoPathError:
        """The error for the cells ``start`` and ``goal``."""
        return cls(
            f"no path from cell {start} to cell {goal}: "
            f"the goal is not connected to the start through free cells"
        )


def check_search_input(free: np.ndarray, start, goal, connectivity: int):
    """(start, goal) as int tuples; ValueError naming a bad connectivity or cell."""
    ndim = free.ndim
    if connectivity not in (2 * ndim, 3**ndim - 1):
        raise ValueError(
            f"connectivity = {connectivity!r}: must be {2 * ndim} or "
            f"{3**ndim - 1} for a {ndim}-D grid"
        )
    cells = []
    for name, index in (("start", start), ("goal", goal)):
        index = tuple(int(i) for i in index)
        if len(index) != ndim or any(not 0 <= i < n for i, n in zip(index, free.shape)):
            raise ValueError(f"{name} cell {index} is outside the grid of shape {free.shape}")
        if not free[index]:
            raise ValueError(f"{name} cell {index} is occupied")
        cells.append(index)
    return tuple(cells)


def grid_moves(ndim: int, connectivity: int) -> np.ndarray:
    """(m, ndim) int64 cell offsets of the moves, in lexicographic order of (-1, 0, 1)^ndim.

    Face moves only when connectivity == 2 * ndim, every neighbour otherwise.
    """
    return np.array(
        [
            d
            for d in itertools.product((-1, 0, 1), repeat=ndim)
            if any(d) and (connectivity != 2 * ndim or sum(map(abs, d)) == 1)
        ],
        np.int64,
    ).reshape(-1, ndim)


def move_lengths(moves: np.ndarray, resolution: float) -> np.ndarray:
    """(m,) length [m] of each move, |resolution * offset|, rounded as skimage rounds it."""
    return np.sqrt(np.sum((np.full(moves.shape[1], float(resolution)) * moves) ** 2, axis=1))


class PaddedGrid:
    """A free grid padded by one occupied cell per side and flattened (C order).

    ``flat`` (bool) is what the compiled searches walk; ``steps`` the flat
    index offset of each of ``moves``; ``first``/``last`` the flat indices of
    the start and goal cells.
    """

    def __init__(self, free: np.ndarray, start, goal, moves: np.ndarray):
        padded = np.zeros(tuple(n + 2 for n in free.shape), dtype=bool)
        padded[(slice(1, -1),) * free.ndim] = free
        self.shape = padded.shape
        self.flat = padded.ravel()
        strides = np.array([int(np.prod(self.shape[i + 1 :])) for i in range(free.ndim)], np.int64)
        self.steps = moves @ strides
        self.first, self.last = (
            int(np.ravel_multi_index(tuple(np.array(c) + 1), self.shape)) for c in (start, goal)
        )

    def path(self, came_by: np.ndarray) -> np.ndarray:
        """(N, ndim) int cells (unpadded) from the start to the goal along ``came_by``."""
        cells = _trace(came_by, self.steps, self.first, self.last)
        return np.column_stack(np.unravel_index(cells, self.shape)).astype(int) - 1


def padded_3d_search(search: str, free, start, goal, connectivity: int):
    """A 3-D search's checked input: (PaddedGrid, start, goal, moves); ``search`` names the
    caller in the error for a grid of another dimension."""
    free = np.asarray(free, dtype=bool)
    if free.ndim != 3:
        raise ValueError(f"{search} needs a 3-D grid, not shape {free.shape}")
    start, goal = check_search_input(free, start, goal, connectivity)
    moves = grid_moves(3, connectivity)
    return PaddedGrid(free, start, goal, moves), start, goal, moves


@njit(cache=True, nogil=True)
def _trace(came_by, steps, first, last):
    """Flat indices from ``first`` to ``last``, following the move that reached each cell."""
    count, index = 1, last
    while index != first:
        index -= steps[came_by[index]]
        count += 1
    path = np.empty(count, np.int64)
    index = last
    for k in range(count - 1, -1, -1):
        path[k] = index
        if k:
            index -= steps[came_by[index]]
    return path


@njit(cache=True, nogil=True, inline="always")
def _sift_up(tree, leaf, levels):
    """Re-evaluates the minima above ``leaf`` (an index into ``tree``).

    Stops at the first minimum that keeps its value: the ones above it
    depend on the leaves only through it.
    """
    i = leaf - 1 + (leaf & 1)  # the left one of the pair
    for _ in range(levels - 1):
        parent = (i - 1) >> 1
        least = tree[i] if tree[i] < tree[i + 1] else tree[i + 1]
        if tree[parent] == least:
            return
        tree[parent] = least
        i = parent - 1 + (parent & 1)


@njit(cache=True, nogil=True)
def _grown(tree, cells, levels):
    """The queue with twice the capacity, entries in the same order."""
    capacity = 1 << levels
    bigger = np.full(4 * capacity, np.inf)
    bigger[2 * capacity - 1 : 3 * capacity - 1] = tree[capacity - 1 : 2 * capacity - 1]
    levels += 1
    for level in range(levels, 1, -1):
        begin = (1 << level) - 1
        for i in range(begin, 2 * begin + 1, 2):
            bigger[(i - 1) // 2] = bigger[i] if bigger[i] < bigger[i + 1] else bigger[i + 1]
    more = np.full(2 * capacity, -1, np.int64)
    more[:capacity] = cells
    return bigger, more, levels


@njit(cache=True, nogil=True)
def _search(flat, start, target, steps, lengths):
    """(cost, move index per cell: -1 the start or unreached, else the move that reached it).

    The queue: ``tree`` holds 2**levels leaves (entry k at tree[2**levels - 1 + k],
    inf when empty) under their pairwise minima; ``cells[k]`` is entry k's cell,
    ``slot[cell]`` its entry (-1 when not queued).
    """
    n = flat.size
    open_ = flat.copy()  # free and not yet taken
    came_by = np.full(n, -1, np.int16)
    slot = np.full(n, -1, np.int64)
    levels = 7
    tree = np.full(2 << levels, np.inf)
    cells = np.full(1 << levels, -1, np.int64)
    # The start, queued at distance 0.
    tree[(1 << levels) - 1] = 0.0
    cells[0] = start
    slot[start] = 0
    count = 1
    _sift_up(tree, (1 << levels) - 1, levels)
    while count:
        # Take the first entry of least distance: down the tree, left on ties.
        i = 1
        for _ in range(1, levels):
            i = 2 * i + 1 if tree[i] <= tree[i + 1] else 2 * i + 3
        if not tree[i] <= tree[i + 1]:
            i += 1
        base = (1 << levels) - 1
        d = tree[i]
        index = cells[i - base]
        # Remove it: the last entry moves into its place.
        last = base + count - 1
        slot[cells[count - 1]] = i - base
        slot[index] = -1
        tree[i] = tree[last]
        cells[i - base] = cells[count - 1]
        tree[last] = np.inf
        count -= 1
        _sift_up(tree, i, levels)
        _sift_up(tree, last, levels)
        open_[index] = False
        if index == target:
            return d, came_by
        for m in range(steps.shape[0]):
            neighbour = index + steps[m]
            if not open_[neighbour]:
                continue
            candidate = d + lengths[m]
            k = slot[neighbour]
            if k == -1:  # a new entry at the end
                if count == 1 << levels:
                    tree, cells, levels = _grown(tree, cells, levels)
                    base = (1 << levels) - 1
                tree[base + count] = candidate
                cells[count] = neighbour
                slot[neighbour] = count
                count += 1
                _sift_up(tree, base + count - 1, levels)
                came_by[neighbour] = m
            elif tree[base + k] > candidate:  # a shorter way to a queued cell
                tree[base + k] = candidate
                _sift_up(tree, base + k, levels)
                came_by[neighbour] = m
    return np.inf, came_by


def grid_dijkstra(
    free: np.ndarray, start, goal, *, connectivity: int, resolution: float = 1.0
) -> tuple[float, np.ndarray]:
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
    start, goal = check_search_input(free, start, goal, connectivity)
    moves = grid_moves(free.ndim, connectivity)
    grid = PaddedGrid(free, start, goal, moves)
    cost, came_by = _search(
        grid.flat, grid.first, grid.last, grid.steps, move_lengths(moves, resolution)
    )
    if not np.isfinite(cost):
        raise NoPathError.between(start, goal)
    return float(cost), grid.path(came_by)

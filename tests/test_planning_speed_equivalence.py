"""The compiled grid searches against independent implementations.

grid_dijkstra against skimage.graph.MCP_Geometric: equal cost and the
identical cell path, tie-breaks included, on random grids. grid_astar
against scipy's Dijkstra on the explicit graph: equal cost, and a valid path
of that length; and through plan_path on the campaign's forests.
"""

import dataclasses
import itertools
import math

import numpy as np
import pytest
import scipy.sparse
from campaign_runs import drawn_runs
from scipy.sparse.csgraph import dijkstra
from skimage.graph import MCP_Geometric

from quad_drake.planning import NoPathError, build_occupancy_grid, grid_dijkstra, plan_path
from quad_drake.planning.astar import grid_astar


def skimage_path(free, start, goal, connectivity, resolution):
    """(cost, path) of skimage's Dijkstra with unit cost in free cells; None if unreachable."""
    mcp = MCP_Geometric(
        np.where(free, 1.0, np.inf),
        fully_connected=connectivity == 3**free.ndim - 1,
        sampling=(resolution,) * free.ndim,
    )
    cumulative, _ = mcp.find_costs([start], [goal])
    if not np.isfinite(cumulative[goal]):
        return None
    return float(cumulative[goal]), np.asarray(mcp.traceback(goal), dtype=int)


def random_case(seed):
    rng = np.random.default_rng(seed)
    ndim = 2 if seed % 5 == 0 else 3
    shape = tuple(int(n) for n in rng.integers(2, 40 if ndim == 2 else 22, ndim))
    free = rng.random(shape) > rng.uniform(0.0, 0.5)
    start, goal = (tuple(int(rng.integers(0, n)) for n in shape) for _ in range(2))
    free[start] = free[goal] = True
    connectivity = (2 * ndim, 3**ndim - 1)[seed % 2]
    resolution = float(rng.choice([1.0, 0.1, 0.2, 0.25, 0.3, 0.7]))
    return free, start, goal, connectivity, resolution


@pytest.mark.parametrize("seed", range(60))
def test_grid_dijkstra_returns_skimages_cost_and_path(seed):
    free, start, goal, connectivity, resolution = random_case(seed)
    expected = skimage_path(free, start, goal, connectivity, resolution)
    if expected is None:
        with pytest.raises(NoPathError):
            grid_dijkstra(free, start, goal, connectivity=connectivity, resolution=resolution)
        return
    cost, path = grid_dijkstra(free, start, goal, connectivity=connectivity, resolution=resolution)
    assert cost == expected[0], f"cost {cost!r} != skimage's {expected[0]!r}"
    np.testing.assert_array_equal(path, expected[1], err_msg="another path than skimage's")


@pytest.mark.parametrize("connectivity", [6, 26])
def test_grid_dijkstra_ties_on_an_open_grid_as_skimage(connectivity):
    """An empty grid: every staircase of a 6-connected path ties, and the queue holds
    thousands of cells (it grows past its first capacity several times)."""
    free = np.ones((41, 37, 23), dtype=bool)
    free[10:30, 5:35, :20] = False  # a wall to go round or over
    start, goal = (1, 2, 3), (39, 30, 5)
    cost, path = grid_dijkstra(free, start, goal, connectivity=connectivity, resolution=0.2)
    expected_cost, expected_path = skimage_path(free, start, goal, connectivity, 0.2)
    assert cost == expected_cost
    np.testing.assert_array_equal(path, expected_path)


# ---- A* against scipy's Dijkstra on the explicit graph -----------------------------


def scipy_cost(free, start, goal, connectivity, resolution):
    """Shortest distance by scipy.sparse.csgraph.dijkstra over the explicit edge list."""
    moves = [
        m
        for m in itertools.product((-1, 0, 1), repeat=3)
        if any(m) and (connectivity == 26 or sum(map(abs, m)) == 1)
    ]
    index = np.arange(free.size).reshape(free.shape)
    rows, cols, weights = [], [], []
    for m in moves:
        src = tuple(slice(max(0, -d), n - max(0, d)) for d, n in zip(m, free.shape))
        dst = tuple(slice(max(0, d), n - max(0, -d)) for d, n in zip(m, free.shape))
        both = free[src] & free[dst]
        rows.append(index[src][both])
        cols.append(index[dst][both])
        weights.append(np.full(both.sum(), resolution * math.sqrt(sum(c * c for c in m))))
    graph = scipy.sparse.csr_matrix(
        (np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
        shape=(free.size, free.size),
    )
    return float(dijkstra(graph, indices=index[start])[index[goal]])


@pytest.mark.parametrize("seed", range(40))
def test_grid_astar_finds_scipys_cost_on_random_grids(seed):
    rng = np.random.default_rng(1000 + seed)
    shape = tuple(int(n) for n in rng.integers(2, 24, 3))
    free = rng.random(shape) > rng.uniform(0.0, 0.5)
    start, goal = (tuple(int(rng.integers(0, n)) for n in shape) for _ in range(2))
    free[start] = free[goal] = True
    connectivity = (6, 26)[seed % 2]
    resolution = float(rng.choice([1.0, 0.1, 0.25, 0.7]))
    expected = scipy_cost(free, start, goal, connectivity, resolution)
    if not math.isfinite(expected):
        with pytest.raises(NoPathError):
            grid_astar(free, start, goal, connectivity=connectivity, resolution=resolution)
        return
    cost, path = grid_astar(free, start, goal, connectivity=connectivity, resolution=resolution)
    assert cost == pytest.approx(expected, rel=1e-12, abs=1e-12)
    assert tuple(path[0]) == start and tuple(path[-1]) == goal
    steps = np.diff(path, axis=0)
    assert np.all(np.abs(steps).max(axis=1, initial=1) == 1), "a step is not one move"
    if connectivity == 6:
        assert np.all(np.abs(steps).sum(axis=1) == 1), "a 6-connected path moved diagonally"
    assert np.all(free[tuple(path.T)]), "the path enters an occupied cell"
    length = resolution * np.linalg.norm(steps, axis=1).sum()
    assert length == pytest.approx(cost, rel=1e-12, abs=1e-12)


# ---- plan_path on the campaign's forests --------------------------------------------


def campaign_scenarios(count):
    return drawn_runs("campaign_lag_limited", count)[1]


def test_astar_plans_the_optimal_cost_on_the_campaigns_forests():
    """On the first campaign runs, A* through plan_path finds the cost skimage's
    Dijkstra finds on the same grid."""
    for scenario in campaign_scenarios(8):
        plan = plan_path(scenario, config=dataclasses.replace(scenario.planner, algorithm="astar"))
        grid = build_occupancy_grid(
            scenario.world, plan.resolution, threshold=plan.free_cell_threshold
        )
        start, goal = (tuple(int(i) for i in plan.raw_cells[k]) for k in (0, -1))
        expected, _ = skimage_path(grid.free, start, goal, plan.connectivity, plan.resolution)
        assert plan.dijkstra_cost == pytest.approx(expected, rel=1e-12)

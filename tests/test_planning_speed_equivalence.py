"""The compiled planner against independent implementations: same costs, same paths.

grid_dijkstra against skimage.graph.MCP_Geometric (the planner's search until
it was compiled here): equal cost and the identical cell path, tie-breaks
included, on random grids.
"""

import numpy as np
import pytest
from skimage.graph import MCP_Geometric

from quad_drake.planning import NoPathError, grid_dijkstra


def skimage_path(free, start, goal, connectivity, resolution):
    """(cost, path) of skimage's Dijkstra with unit cost in free cells; None if unreachable."""
    mcp = MCP_Geometric(np.where(free, 1.0, np.inf),
                        fully_connected=connectivity == 3 ** free.ndim - 1,
                        sampling=(resolution,) * free.ndim)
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
    connectivity = (2 * ndim, 3 ** ndim - 1)[seed % 2]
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
    cost, path = grid_dijkstra(free, start, goal, connectivity=connectivity,
                               resolution=resolution)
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

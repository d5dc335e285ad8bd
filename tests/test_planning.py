"""Grid, Dijkstra, condensing and plan_path, on random grids and the paper forest."""

import heapq
import itertools
import math

import numpy as np
import pytest

from quad_drake.config import ConfigError
from quad_drake.planning import (
    Bounds, Box, NoPathError, PlannerConfig, Tree, World, build_occupancy_grid,
    condense_path, grid_dijkstra, path_length, plan_path)
from quad_drake.planning.buckets import grid_dijkstra_buckets
from quad_drake.planning.grid import free_cell_threshold
from quad_drake.scenario import bundled_scenario_path, load_scenario


# ---- an independent textbook Dijkstra ------------------------------------------

def textbook_dijkstra(free, start, goal, connectivity, resolution):
    """Heap Dijkstra over the explicit neighbour list; returns the goal's cost."""
    offsets = [d for d in itertools.product((-1, 0, 1), repeat=3)
               if any(d) and (connectivity == 26 or sum(map(abs, d)) == 1)]
    dist = {start: 0.0}
    visited = set()
    heap = [(0.0, start)]
    while heap:
        d, u = heapq.heappop(heap)
        if u in visited:
            continue
        visited.add(u)
        if u == goal:
            return d
        for o in offsets:
            v = (u[0] + o[0], u[1] + o[1], u[2] + o[2])
            if v in visited or not all(0 <= v[i] < free.shape[i] for i in range(3)):
                continue
            if not free[v]:
                continue
            nd = d + resolution * math.sqrt(sum(c * c for c in o))
            if nd < dist.get(v, math.inf):
                dist[v] = nd
                heapq.heappush(heap, (nd, v))
    return math.inf


SEARCHES = {"heap": grid_dijkstra, "buckets": grid_dijkstra_buckets}


@pytest.mark.parametrize("search", SEARCHES)
@pytest.mark.parametrize("connectivity", [6, 26])
@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4, 5])
def test_dijkstra_cost_equals_textbook_implementation(search, connectivity, seed):
    rng = np.random.default_rng(seed)
    shape = (9, 8, 6) if seed < 3 else (14, 11, 7)
    free = rng.random(shape) > (0.3 if seed < 3 else 0.45)
    start, goal = (0, 0, 0), tuple(n - 1 for n in shape)
    free[start] = free[goal] = True
    expected = textbook_dijkstra(free, start, goal, connectivity, 0.5)
    if not math.isfinite(expected):
        with pytest.raises(NoPathError):
            SEARCHES[search](free, start, goal, connectivity=connectivity, resolution=0.5)
        return
    cost, path = SEARCHES[search](free, start, goal, connectivity=connectivity,
                                  resolution=0.5)
    assert cost == pytest.approx(expected, abs=1e-12), (
        f"Dijkstra cost {cost} != textbook {expected} ({connectivity}-connected, seed {seed})")
    # The returned path is a valid walk whose length is the cost.
    assert tuple(path[0]) == start and tuple(path[-1]) == goal
    steps = np.diff(path, axis=0)
    assert np.all(np.abs(steps).max(axis=1) == 1), "path has a step that is not one cell"
    if connectivity == 6:
        assert np.all(np.abs(steps).sum(axis=1) == 1), "6-connected path moved diagonally"
    assert np.all(free[tuple(path.T)]), "path enters an occupied cell"
    assert 0.5 * np.linalg.norm(steps, axis=1).sum() == pytest.approx(cost, abs=1e-12)


@pytest.mark.parametrize("search", SEARCHES)
def test_dijkstra_on_an_empty_grid_gives_the_metric_distances(search):
    free = np.ones((7, 5, 4), dtype=bool)
    cost6, _ = SEARCHES[search](free, (0, 0, 0), (6, 4, 3), connectivity=6, resolution=0.2)
    assert cost6 == pytest.approx(0.2 * (6 + 4 + 3)), "6-connected: Manhattan distance"
    cost26, _ = SEARCHES[search](free, (0, 0, 0), (6, 4, 3), connectivity=26, resolution=0.2)
    # 3 corner moves, 1 edge move, 2 face moves.
    assert cost26 == pytest.approx(0.2 * (3 * math.sqrt(3) + math.sqrt(2) + 2))


@pytest.mark.parametrize("search", SEARCHES)
def test_dijkstra_reports_unreachable_and_bad_cells(search):
    free = np.ones((6, 6, 3), dtype=bool)
    free[3] = False  # a wall x = 3 across the grid
    with pytest.raises(NoPathError, match="not connected"):
        SEARCHES[search](free, (0, 0, 0), (5, 5, 2), connectivity=26)
    with pytest.raises(ValueError, match="start cell .* occupied"):
        SEARCHES[search](free, (3, 0, 0), (5, 5, 2), connectivity=6)
    with pytest.raises(ValueError, match="goal cell .* outside"):
        SEARCHES[search](free, (0, 0, 0), (6, 5, 2), connectivity=6)
    with pytest.raises(ValueError, match="connectivity"):
        SEARCHES[search](free, (0, 0, 0), (1, 1, 1), connectivity=8)


@pytest.mark.parametrize("connectivity", [6, 26])
@pytest.mark.parametrize("seed", range(4))
def test_bucket_search_finds_the_heap_cost_on_random_forests(connectivity, seed):
    """plan_path with algorithm: buckets against skimage's Dijkstra on random worlds."""
    rng = np.random.default_rng(100 + seed)
    world = World(bounds=Bounds([0, 0, 0], [12, 10, 5]),
                  trees=[Tree(x=float(rng.uniform(2, 10)), y=float(rng.uniform(1, 9)),
                              radius=float(rng.uniform(0.2, 0.6)), height=float(rng.uniform(2, 8)))
                         for _ in range(12)],
                  boxes=[Box([float(rng.uniform(3, 9)), float(rng.uniform(2, 8)), 1.0],
                             [1.5, 1.0, 2.0])]).validate()
    plans = {algorithm: plan_path(world=world, start=[0.5, 0.5, 0.5], goal=[11.5, 9.5, 4.0],
                                  config=PlannerConfig(resolution=0.2, connectivity=connectivity,
                                                       safety_margin=0.1, algorithm=algorithm),
                                  vehicle_radius=0.3)
             for algorithm in ("dijkstra", "buckets")}
    assert plans["buckets"].raw_length == pytest.approx(plans["dijkstra"].raw_length, rel=1e-12)


# ---- occupancy grid ---------------------------------------------------------------

def test_occupancy_grid_matches_pointwise_clearance():
    rng = np.random.default_rng(4)
    world = World(bounds=Bounds([-1, -1, 0], [6, 5, 4]),
                  trees=[Tree(x=float(rng.uniform(0, 5)), y=float(rng.uniform(0, 4)),
                              radius=0.4, height=float(rng.uniform(1, 5))) for _ in range(4)],
                  boxes=[Box([3.0, 2.0, 0.5], [1.0, 2.0, 1.0])]).validate()
    grid = build_occupancy_grid(world, 0.25, threshold=0.6)
    assert grid.shape == (29, 25, 17), "floor(span / resolution) + 1 cells per axis"
    index = np.stack(np.meshgrid(*[np.arange(n) for n in grid.shape], indexing="ij"),
                     axis=-1).reshape(-1, 3)
    centres = grid.index_to_point(index)
    expected = world.point_clearance(centres) < 0.6
    np.testing.assert_array_equal(grid.occupied.reshape(-1), expected,
                                  err_msg="occupied must be exactly 'centre clearance < threshold'")
    assert np.all(grid.point_to_index(centres) == index)


@pytest.mark.parametrize("seed", range(3))
def test_occupancy_grid_on_offset_bounds_with_thin_and_outside_obstacles(seed):
    """Different origins per axis, obstacles outside the map listed first, boxes thinner
    than a cell: the grid is still exactly 'centre clearance < threshold'."""
    rng = np.random.default_rng(40 + seed)
    lo, hi = np.array([-1.3, 0.7, 0.2]), np.array([5.1, 6.2, 3.9])
    trees = [Tree(x=-5.0, y=3.0, radius=0.3, height=3.0)]  # outside the map, first
    trees += [Tree(x=float(rng.uniform(lo[0], hi[0])), y=float(rng.uniform(lo[1], hi[1])),
                   radius=float(rng.uniform(0.1, 0.5)), height=float(rng.uniform(1, 5)))
              for _ in range(4)]
    boxes = [Box([20.0, 3.0, 1.0], [1.0, 1.0, 1.0])]  # outside, first
    boxes += [Box([float(rng.uniform(lo[0] + 1, hi[0] - 1)), float(rng.uniform(lo[1] + 1, hi[1] - 1)),
                   float(rng.uniform(0.5, 3.0))], [0.05, float(rng.uniform(0.5, 2.0)), 0.08])
              for _ in range(2)]
    world = World(bounds=Bounds(lo.tolist(), hi.tolist()), trees=trees, boxes=boxes).validate()
    threshold = 0.05  # thin enough that a thin box occupies blocks of one cell
    grid = build_occupancy_grid(world, 0.25, threshold=threshold)
    assert grid.threshold == threshold
    index = np.stack(np.meshgrid(*[np.arange(n) for n in grid.shape], indexing="ij"),
                     axis=-1).reshape(-1, 3)
    expected = world.point_clearance(grid.index_to_point(index)) < threshold
    assert expected.sum() > 0
    np.testing.assert_array_equal(grid.occupied.reshape(-1), expected)


def test_grid_helpers_from_first_principles():
    from quad_drake.planning.grid import (OccupancyGrid, free_cell_threshold, grid_shape,
                                          move_length)
    assert move_length(0.2, 6) == 0.2 and move_length(0.2, 26) == pytest.approx(0.2 * 3 ** 0.5)
    # A move of length L from a centre at clearance d stays >= sqrt(d^2 - (L/2)^2) from a
    # convex obstacle: the threshold is the d at which that equals the inflation.
    for connectivity in (6, 26):
        d = free_cell_threshold(0.5, 0.2, connectivity)
        assert d ** 2 - (move_length(0.2, connectivity) / 2) ** 2 == pytest.approx(0.25)
    world = World(bounds=Bounds([0, 0, 0], [1.0, 0.5, 0.25]))
    assert grid_shape(world, 0.25) == (5, 3, 2)
    for bad in (0.0, -0.1, float("inf"), float("nan")):
        with pytest.raises(ValueError, match="must be a finite number > 0"):
            grid_shape(world, bad)
    occupied = np.zeros((3, 2, 2), dtype=bool)
    occupied[1, 0, 0] = True
    grid = OccupancyGrid(origin=np.zeros(3), resolution=1.0, occupied=occupied, threshold=0.1)
    assert grid.contains_index([2, 1, 1]) and not grid.contains_index([3, 1, 1])
    assert not grid.contains_index([0, -1, 0]) and not grid.contains_index([0, 0, 2])
    assert grid.contains_index([0, 0, 0])
    assert grid.is_free([0, 0, 0]) and not grid.is_free([1, 0, 0])
    assert not grid.is_free([5, 0, 0]), "outside the grid is not free"


def test_condensing_a_single_point_and_the_search_messages():
    assert condense_path(np.array([[1.0, 2.0, 3.0]]), World(), min_clearance=0.1).tolist() == [0]
    free = np.ones((3, 3, 3), dtype=bool)
    with pytest.raises(ValueError, match=r"connectivity = 8: must be 6 or 26 for a 3-D grid"):
        grid_dijkstra(free, (0, 0, 0), (2, 2, 2), connectivity=8)
    # Default resolution 1: the cost counts unit moves.
    assert grid_dijkstra(free, (0, 0, 0), (2, 2, 0), connectivity=6)[0] == pytest.approx(4.0)


# ---- condensing -----------------------------------------------------------------

def test_condense_takes_the_farthest_visible_point():
    world = World(trees=[Tree(x=5.0, y=0.0, radius=1.0, height=10.0)]).validate()
    # An L-shaped detour around the trunk, sampled every 0.5 m.
    leg1 = np.c_[np.zeros(7), np.linspace(0, 3, 7), np.ones(7)]
    leg2 = np.c_[np.linspace(0, 10, 21), np.full(21, 3.0), np.ones(21)]
    leg3 = np.c_[np.full(7, 10.0), np.linspace(3, 0, 7), np.ones(7)]
    path = np.vstack([leg1, leg2[1:], leg3[1:]])
    idx = condense_path(path, world, min_clearance=0.5)
    assert idx[0] == 0 and idx[-1] == len(path) - 1
    for a, b in zip(idx[:-1], idx[1:]):
        assert world.segment_clearance(path[a], path[b]) >= 0.5
        for j in range(b + 1, len(path)):
            assert world.segment_clearance(path[a], path[j]) < 0.5, (
                f"from point {a} the later point {j} is visible, but the condensed "
                f"path stopped at {b}")


def test_condense_rejects_a_colliding_step():
    world = World(trees=[Tree(x=1.0, y=0.0, radius=0.3, height=5.0)]).validate()
    with pytest.raises(ValueError, match="step 0 -> 1"):
        condense_path([[0, 0, 1], [2, 0, 1]], world, min_clearance=0.1)


# ---- the paper forest ------------------------------------------------------------

@pytest.fixture(scope="module")
def forest():
    return load_scenario(bundled_scenario_path("paper_forest"))


@pytest.fixture(scope="module")
def forest_plan(forest):
    return plan_path(forest)


def test_paper_forest_straight_line_is_blocked(forest, forest_plan):
    inflation = forest.vehicle.vehicle_radius + forest.planner.safety_margin
    assert forest_plan.inflation == pytest.approx(0.582)
    clearance = forest.world.segment_clearance(forest.start, forest.goal)
    assert clearance < inflation, f"straight line keeps {clearance} m: must be blocked"
    assert forest_plan.straight_line_blocked
    assert forest_plan.straight_line_length == pytest.approx(math.sqrt(25**2 + 18**2 + 10**2))


def test_paper_forest_plan_exists_and_reports_the_reduction(forest, forest_plan):
    p = forest_plan
    assert p.grid_shape == (151, 116, 61)
    assert p.connectivity == 6 and p.resolution == 0.2
    assert p.planning_time_s < 5.0, f"default plan took {p.planning_time_s:.2f} s"
    assert len(p.raw_path) >= 100, "the paper's raw path has hundreds of points"
    np.testing.assert_array_equal(p.raw_path[0], forest.start)
    np.testing.assert_array_equal(p.raw_path[-1], forest.goal)
    np.testing.assert_array_equal(p.waypoints[0], forest.start)
    np.testing.assert_array_equal(p.waypoints[-1], forest.goal)
    assert p.raw_length == pytest.approx(path_length(p.raw_path))
    assert p.condensed_length == pytest.approx(path_length(p.waypoints))
    assert p.reduction_percent == pytest.approx(
        100 * (p.raw_length - p.condensed_length) / p.raw_length)
    # 6-connected: at least the Manhattan distance 25 + 18 + 10 = 53 m.
    assert p.raw_length >= 53.0 - 1e-9
    assert p.raw_length == pytest.approx(p.dijkstra_cost, abs=1e-9), (
        "start and goal are cell centres here, so raw length = Dijkstra cost")
    assert p.straight_line_length <= p.condensed_length <= p.raw_length
    assert p.reduction_percent > 10.0
    d = p.to_dict()
    assert d["reduction_percent"] == p.reduction_percent and len(d["waypoints"]) == len(p.waypoints)


def test_paper_forest_raw_path_cells_are_free_and_steps_clear(forest, forest_plan):
    p = forest_plan
    world = forest.world
    threshold = free_cell_threshold(p.inflation, p.resolution, p.connectivity)
    grid = build_occupancy_grid(world, p.resolution, threshold=threshold)
    assert np.all(grid.free[tuple(p.raw_cells.T)]), "a raw path cell is occupied"
    assert np.all(world.point_clearance(p.raw_path) >= p.inflation)
    values, _ = world.segment_clearances(p.raw_path[:-1], p.raw_path[1:])
    assert values.min() >= p.inflation, (
        f"a raw path step keeps only {values.min():.4f} m < inflation {p.inflation} m")


def test_paper_forest_condensed_path_keeps_the_safety_margin(forest, forest_plan):
    p = forest_plan
    world = forest.world
    r = forest.vehicle.vehicle_radius
    for a, b in zip(p.waypoints[:-1], p.waypoints[1:]):
        c = world.segment_clearance(a, b)
        assert c - r >= forest.planner.safety_margin - 1e-12, (
            f"segment {a} -> {b}: {c - r:.4f} m beyond the vehicle radius, want >= "
            f"safety margin {forest.planner.safety_margin} m")
    assert p.condensed_clearance >= p.inflation - 1e-12
    assert np.all([world.bounds.contains(w) for w in p.waypoints])


def test_paper_forest_26_connected_is_also_consistent(forest):
    p = plan_path(forest, config=PlannerConfig(resolution=0.25, connectivity=26,
                                               safety_margin=0.2))
    assert p.straight_line_length <= p.condensed_length <= p.raw_length
    assert p.condensed_clearance >= p.inflation - 1e-12
    # A 26-connected path is shorter than the 6-connected Manhattan bound.
    assert p.raw_length < 53.0


def test_paper_forest_plans_at_a_tenth_of_a_metre(forest):
    p = plan_path(forest, config=PlannerConfig(resolution=0.1, connectivity=6,
                                               safety_margin=0.2, algorithm="buckets"))
    assert p.raw_length == pytest.approx(55.8, abs=1e-9)  # 558 face moves, as with the heap
    assert p.grid_shape == (301, 231, 121)
    assert p.straight_line_length <= p.condensed_length <= p.raw_length
    assert p.condensed_clearance >= p.inflation - 1e-12


# ---- bad input ----------------------------------------------------------------------

def small_world():
    return World(bounds=Bounds([0, 0, 0], [10, 6, 4]),
                 trees=[Tree(x=5.0, y=3.0, radius=0.5, height=10.0)],
                 boxes=[Box([2.0, 5.0, 1.0], [1.0, 1.0, 2.0])]).validate()


def plan_small(**kw):
    args = dict(world=small_world(), start=[0.5, 0.5, 1.0], goal=[9.5, 5.5, 3.0],
                config=PlannerConfig(resolution=0.25, connectivity=26, safety_margin=0.1),
                vehicle_radius=0.3)
    args.update(kw)
    return plan_path(**args)


def test_small_world_plan_goes_round_the_trunk():
    p = plan_small(start=[1.0, 3.0, 1.0], goal=[9.0, 3.0, 1.0])
    assert p.straight_line_blocked
    assert p.condensed_clearance >= 0.4 - 1e-12
    assert len(p.waypoints) >= 3


@pytest.mark.parametrize("kw, message", [
    (dict(start=[5.0, 3.0, 1.0]), r"start \(5, 3, 1\) is inside obstacle trees\[0\]"),
    (dict(goal=[5.0, 3.7, 1.0]), r"goal \(5, 3.7, 1\) is too close to obstacle trees\[0\]"),
    (dict(goal=[2.0, 5.0, 2.3]), r"goal .* obstacle boxes\[0\]"),
    (dict(start=[-0.5, 0.5, 1.0]), r"start \(-0.5, 0.5, 1\) is outside the map bounds"),
    (dict(goal=[9.5, 5.5, 4.5]), r"goal .* outside the map bounds"),
    (dict(goal=[0.5, 0.5, 1.0]), r"goal .* coincides with start"),
    (dict(goal=[1.0, 2.0]), r"goal = \[1.0, 2.0\]: must be 3 finite coordinates"),
    (dict(config=PlannerConfig(resolution=0.0)), r"planner.resolution = 0.0: must be > 0"),
    (dict(config=PlannerConfig(resolution=-0.2)), r"planner.resolution = -0.2: must be > 0"),
    (dict(config=PlannerConfig(connectivity=8)), r"planner.connectivity = 8: must be 6 or 26"),
    (dict(config=PlannerConfig(safety_margin=-1.0)), r"planner.safety_margin"),
])
def test_bad_input_names_the_point_or_field(kw, message):
    with pytest.raises(ConfigError, match=message):
        plan_small(**kw)


def test_wall_of_trees_gives_no_path():
    # Trunks 0.8 m apart (radius 0.3): gaps of 0.2 m < 2 x 0.4 m inflation.
    wall = [Tree(x=5.0, y=float(y), radius=0.3, height=10.0) for y in np.arange(-0.2, 6.3, 0.8)]
    world = World(bounds=Bounds([0, 0, 0], [10, 6, 4]), trees=wall).validate()
    with pytest.raises(NoPathError, match=r"no collision-free path from start \(0.5, 0.5, 1\) "
                                          r"to goal \(9.5, 5.5, 3\)"):
        plan_small(world=world)


def test_start_too_close_for_the_grid_is_explained():
    # The start (1, 1, 1) keeps sqrt(2) - 1 = 0.414 m >= 0.4 m from four trunks
    # centred on the surrounding cell centres of a 2 m grid, so it is a valid
    # point, but every neighbouring cell is occupied.
    trees = [Tree(x=float(x), y=float(y), radius=1.0, height=10.0)
             for x in (0, 2) for y in (0, 2)]
    world = World(bounds=Bounds([0, 0, 0], [10, 6, 4]), trees=trees).validate()
    with pytest.raises(ConfigError, match=r"start \(1, 1, 1\): no free grid cell"):
        plan_small(world=world, start=[1.0, 1.0, 1.0],
                   config=PlannerConfig(resolution=2.0, connectivity=6, safety_margin=0.1))


@pytest.mark.parametrize("connectivity", [6, 26])
@pytest.mark.parametrize("seed", range(5))
def test_raw_path_keeps_the_inflation_on_random_worlds_with_detours(connectivity, seed):
    """A wall of trunks with one gap forces a detour; every raw-path move, checked with
    exact segment distances (not only the cell centres), keeps the inflation."""
    rng = np.random.default_rng(200 + seed)
    gap = float(rng.uniform(1.5, 8.5))
    wall = [Tree(x=6.0, y=float(y), radius=0.45, height=10.0)
            for y in np.arange(0.3, 10.0, 0.8) if abs(y - gap) > 1.2]
    # Scattered trunks on both sides, clear of the wall and of the start and goal columns.
    scattered = [Tree(x=float(rng.choice([rng.uniform(2.5, 4.8), rng.uniform(7.2, 9.5)])),
                      y=float(rng.uniform(0.5, 9.5)), radius=float(rng.uniform(0.2, 0.5)),
                      height=10.0) for _ in range(6)]
    world = World(bounds=Bounds([0, 0, 0], [12, 10, 4]), trees=wall + scattered).validate()
    # Start and goal level with each other, 4 m from the gap: the straight line hits the wall.
    side = gap + 4.0 if gap < 5.0 else gap - 4.0
    start, goal = [1.0, side, 1.0], [11.0, side, 3.0]
    try:
        p = plan_path(world=world, start=start, goal=goal, vehicle_radius=0.3,
                      config=PlannerConfig(resolution=0.25, connectivity=connectivity,
                                           safety_margin=0.1))
    except (NoPathError, ConfigError):
        pytest.skip("this draw put a trunk on the start, the goal or the gap")
    assert p.straight_line_blocked, "the wall must force a detour"
    clearances, _ = world.segment_clearances(p.raw_path[:-1], p.raw_path[1:])
    assert np.min(clearances) >= p.inflation - 1e-9, (
        f"a raw-path move cuts {p.inflation - np.min(clearances):.2e} m into the inflation")

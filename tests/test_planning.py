"""Grid, Dijkstra, condensing and plan_path, on random grids and the paper forest."""

import dataclasses
import heapq
import itertools
import math
import types

import numpy as np
import pytest

from quad_drake.config import ConfigError
from quad_drake.planning import (
    Bounds,
    Box,
    NoPathError,
    PlannerConfig,
    Tree,
    World,
    build_occupancy_grid,
    condense_path,
    grid_dijkstra,
    path_length,
    plan_path,
)
from quad_drake.planning.astar import grid_astar
from quad_drake.planning.buckets import grid_dijkstra_buckets
from quad_drake.planning.grid import OccupancyGrid, free_cell_threshold
from quad_drake.planning.planner import _attach, _check_endpoint
from quad_drake.scenario import bundled_scenario_path, load_scenario

# ---- an independent textbook Dijkstra ------------------------------------------


def textbook_dijkstra(free, start, goal, connectivity, resolution):
    """Heap Dijkstra over the explicit neighbour list; returns the goal's cost."""
    offsets = [
        d
        for d in itertools.product((-1, 0, 1), repeat=3)
        if any(d) and (connectivity == 26 or sum(map(abs, d)) == 1)
    ]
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


SEARCHES = {"heap": grid_dijkstra, "buckets": grid_dijkstra_buckets, "astar": grid_astar}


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
    cost, path = SEARCHES[search](free, start, goal, connectivity=connectivity, resolution=0.5)
    assert cost == pytest.approx(expected, abs=1e-12), (
        f"Dijkstra cost {cost} != textbook {expected} ({connectivity}-connected, seed {seed})"
    )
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
    world = World(
        bounds=Bounds([0, 0, 0], [12, 10, 5]),
        trees=[
            Tree(
                x=float(rng.uniform(2, 10)),
                y=float(rng.uniform(1, 9)),
                radius=float(rng.uniform(0.2, 0.6)),
                height=float(rng.uniform(2, 8)),
            )
            for _ in range(12)
        ],
        boxes=[Box([float(rng.uniform(3, 9)), float(rng.uniform(2, 8)), 1.0], [1.5, 1.0, 2.0])],
    ).validate()
    plans = {
        algorithm: plan_path(
            world=world,
            start=[0.5, 0.5, 0.5],
            goal=[11.5, 9.5, 4.0],
            config=PlannerConfig(
                resolution=0.2, connectivity=connectivity, safety_margin=0.1, algorithm=algorithm
            ),
            vehicle_radius=0.3,
        )
        for algorithm in ("dijkstra", "buckets")
    }
    assert plans["buckets"].raw_length == pytest.approx(plans["dijkstra"].raw_length, rel=1e-12)


# ---- occupancy grid ---------------------------------------------------------------


def test_occupancy_grid_matches_pointwise_clearance():
    rng = np.random.default_rng(4)
    world = World(
        bounds=Bounds([-1, -1, 0], [6, 5, 4]),
        trees=[
            Tree(
                x=float(rng.uniform(0, 5)),
                y=float(rng.uniform(0, 4)),
                radius=0.4,
                height=float(rng.uniform(1, 5)),
            )
            for _ in range(4)
        ],
        boxes=[Box([3.0, 2.0, 0.5], [1.0, 2.0, 1.0])],
    ).validate()
    grid = build_occupancy_grid(world, 0.25, threshold=0.6)
    assert grid.shape == (29, 25, 17), "floor(span / resolution) + 1 cells per axis"
    index = np.stack(
        np.meshgrid(*[np.arange(n) for n in grid.shape], indexing="ij"), axis=-1
    ).reshape(-1, 3)
    centres = grid.index_to_point(index)
    expected = world.point_clearance(centres) < 0.6
    np.testing.assert_array_equal(
        grid.occupied.reshape(-1),
        expected,
        err_msg="occupied must be exactly 'centre clearance < threshold'",
    )
    assert np.all(grid.point_to_index(centres) == index)


@pytest.mark.parametrize("seed", range(3))
def test_occupancy_grid_on_offset_bounds_with_thin_and_outside_obstacles(seed):
    """Different origins per axis, obstacles outside the map listed first, boxes thinner
    than a cell: the grid is still exactly 'centre clearance < threshold'."""
    rng = np.random.default_rng(40 + seed)
    lo, hi = np.array([-1.3, 0.7, 0.2]), np.array([5.1, 6.2, 3.9])
    trees = [Tree(x=-5.0, y=3.0, radius=0.3, height=3.0)]  # outside the map, first
    trees += [
        Tree(
            x=float(rng.uniform(lo[0], hi[0])),
            y=float(rng.uniform(lo[1], hi[1])),
            radius=float(rng.uniform(0.1, 0.5)),
            height=float(rng.uniform(1, 5)),
        )
        for _ in range(4)
    ]
    boxes = [Box([20.0, 3.0, 1.0], [1.0, 1.0, 1.0])]  # outside, first
    boxes += [
        Box(
            [
                float(rng.uniform(lo[0] + 1, hi[0] - 1)),
                float(rng.uniform(lo[1] + 1, hi[1] - 1)),
                float(rng.uniform(0.5, 3.0)),
            ],
            [0.05, float(rng.uniform(0.5, 2.0)), 0.08],
        )
        for _ in range(2)
    ]
    world = World(bounds=Bounds(lo.tolist(), hi.tolist()), trees=trees, boxes=boxes).validate()
    threshold = 0.05  # thin enough that a thin box occupies blocks of one cell
    grid = build_occupancy_grid(world, 0.25, threshold=threshold)
    assert grid.threshold == threshold
    index = np.stack(
        np.meshgrid(*[np.arange(n) for n in grid.shape], indexing="ij"), axis=-1
    ).reshape(-1, 3)
    expected = world.point_clearance(grid.index_to_point(index)) < threshold
    assert expected.sum() > 0
    np.testing.assert_array_equal(grid.occupied.reshape(-1), expected)


def test_grid_helpers_from_first_principles():
    from quad_drake.planning.grid import OccupancyGrid, free_cell_threshold, grid_shape, move_length

    assert move_length(0.2, 6) == 0.2 and move_length(0.2, 26) == pytest.approx(0.2 * 3**0.5)
    # A move of length L from a centre at clearance d stays >= sqrt(d^2 - (L/2)^2) from a
    # convex obstacle: the threshold is the d at which that equals the inflation.
    for connectivity in (6, 26):
        d = free_cell_threshold(0.5, 0.2, connectivity)
        assert d**2 - (move_length(0.2, connectivity) / 2) ** 2 == pytest.approx(0.25)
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
                f"path stopped at {b}"
            )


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
    assert 0.0 < p.planning_time_s < math.inf  # measured; its figures: benchmarks/bench_planner.py
    assert len(p.raw_path) >= 100, "the paper's raw path has hundreds of points"
    np.testing.assert_array_equal(p.raw_path[0], forest.start)
    np.testing.assert_array_equal(p.raw_path[-1], forest.goal)
    np.testing.assert_array_equal(p.waypoints[0], forest.start)
    np.testing.assert_array_equal(p.waypoints[-1], forest.goal)
    assert p.raw_length == pytest.approx(path_length(p.raw_path))
    assert p.condensed_length == pytest.approx(path_length(p.waypoints))
    assert p.reduction_percent == pytest.approx(
        100 * (p.raw_length - p.condensed_length) / p.raw_length
    )
    # 6-connected: at least the Manhattan distance 25 + 18 + 10 = 53 m.
    assert p.raw_length >= 53.0 - 1e-9
    assert p.raw_length == pytest.approx(p.dijkstra_cost, abs=1e-9), (
        "start and goal are cell centres here, so raw length = Dijkstra cost"
    )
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
        f"a raw path step keeps only {values.min():.4f} m < inflation {p.inflation} m"
    )


def test_paper_forest_condensed_path_keeps_the_safety_margin(forest, forest_plan):
    p = forest_plan
    world = forest.world
    r = forest.vehicle.vehicle_radius
    for a, b in zip(p.waypoints[:-1], p.waypoints[1:]):
        c = world.segment_clearance(a, b)
        assert c - r >= forest.planner.safety_margin - 1e-12, (
            f"segment {a} -> {b}: {c - r:.4f} m beyond the vehicle radius, want >= "
            f"safety margin {forest.planner.safety_margin} m"
        )
    assert p.condensed_clearance >= p.inflation - 1e-12
    assert np.all([world.bounds.contains(w) for w in p.waypoints])


def test_paper_forest_26_connected_is_also_consistent(forest):
    p = plan_path(forest, config=PlannerConfig(resolution=0.25, connectivity=26, safety_margin=0.2))
    assert p.straight_line_length <= p.condensed_length <= p.raw_length
    assert p.condensed_clearance >= p.inflation - 1e-12
    # A 26-connected path is shorter than the 6-connected Manhattan bound.
    assert p.raw_length < 53.0


@pytest.mark.slow
def test_paper_forest_plans_at_a_tenth_of_a_metre(forest):
    p = plan_path(
        forest,
        config=PlannerConfig(
            resolution=0.1, connectivity=6, safety_margin=0.2, algorithm="buckets"
        ),
    )
    assert p.raw_length == pytest.approx(55.8, abs=1e-9)  # 558 face moves, as with the heap
    assert p.grid_shape == (301, 231, 121)
    assert p.straight_line_length <= p.condensed_length <= p.raw_length
    assert p.condensed_clearance >= p.inflation - 1e-12


# ---- bad input ----------------------------------------------------------------------


def small_world():
    return World(
        bounds=Bounds([0, 0, 0], [10, 6, 4]),
        trees=[Tree(x=5.0, y=3.0, radius=0.5, height=10.0)],
        boxes=[Box([2.0, 5.0, 1.0], [1.0, 1.0, 2.0])],
    ).validate()


def plan_small(**kw):
    args = dict(
        world=small_world(),
        start=[0.5, 0.5, 1.0],
        goal=[9.5, 5.5, 3.0],
        config=PlannerConfig(resolution=0.25, connectivity=26, safety_margin=0.1),
        vehicle_radius=0.3,
    )
    args.update(kw)
    return plan_path(**args)


def test_small_world_plan_goes_round_the_trunk():
    p = plan_small(start=[1.0, 3.0, 1.0], goal=[9.0, 3.0, 1.0])
    assert p.straight_line_blocked
    assert p.condensed_clearance >= 0.4 - 1e-12
    assert len(p.waypoints) >= 3


@pytest.mark.parametrize(
    "kw, message",
    [
        (dict(start=[5.0, 3.0, 1.0]), r"start \(5, 3, 1\) is inside obstacle trees\[0\]"),
        (dict(goal=[5.0, 3.7, 1.0]), r"goal \(5, 3.7, 1\) is too close to obstacle trees\[0\]"),
        (dict(goal=[2.0, 5.0, 2.3]), r"goal .* obstacle boxes\[0\]"),
        (dict(start=[-0.5, 0.5, 1.0]), r"start \(-0.5, 0.5, 1\) is outside the map bounds"),
        (dict(goal=[9.5, 5.5, 4.5]), r"goal .* outside the map bounds"),
        (dict(goal=[0.5, 0.5, 1.0]), r"goal .* coincides with start"),
        (dict(goal=[1.0, 2.0]), r"goal = \[1.0, 2.0\]: must be 3 finite coordinates"),
        (dict(start=["a", 0.5, 1.0]), r"start = \['a', 0.5, 1.0\]: must be 3 finite coordinates"),
        (dict(config=PlannerConfig(resolution=0.0)), r"planner.resolution = 0.0: must be > 0"),
        (dict(config=PlannerConfig(resolution=-0.2)), r"planner.resolution = -0.2: must be > 0"),
        (dict(config=PlannerConfig(connectivity=8)), r"planner.connectivity = 8: must be 6 or 26"),
        (dict(config=PlannerConfig(safety_margin=-1.0)), r"planner.safety_margin"),
    ],
)
def test_bad_input_names_the_point_or_field(kw, message):
    with pytest.raises(ConfigError, match=message):
        plan_small(**kw)


def test_wall_of_trees_gives_no_path():
    # Trunks 0.8 m apart (radius 0.3): gaps of 0.2 m < 2 x 0.4 m inflation.
    wall = [Tree(x=5.0, y=float(y), radius=0.3, height=10.0) for y in np.arange(-0.2, 6.3, 0.8)]
    world = World(bounds=Bounds([0, 0, 0], [10, 6, 4]), trees=wall).validate()
    with pytest.raises(
        NoPathError,
        match=r"no collision-free path from start \(0.5, 0.5, 1\) "
        r"to goal \(9.5, 5.5, 3\)",
    ):
        plan_small(world=world)


def test_start_too_close_for_the_grid_is_explained():
    # The start (1, 1, 1) keeps sqrt(2) - 1 = 0.414 m >= 0.4 m from four trunks
    # centred on the surrounding cell centres of a 2 m grid, so it is a valid
    # point, but every neighbouring cell is occupied.
    trees = [Tree(x=float(x), y=float(y), radius=1.0, height=10.0) for x in (0, 2) for y in (0, 2)]
    world = World(bounds=Bounds([0, 0, 0], [10, 6, 4]), trees=trees).validate()
    with pytest.raises(ConfigError, match=r"start \(1, 1, 1\): no free grid cell"):
        plan_small(
            world=world,
            start=[1.0, 1.0, 1.0],
            config=PlannerConfig(resolution=2.0, connectivity=6, safety_margin=0.1),
        )


@pytest.mark.parametrize("connectivity", [6, 26])
@pytest.mark.parametrize("seed", range(5))
def test_raw_path_keeps_the_inflation_on_random_worlds_with_detours(connectivity, seed):
    """A wall of trunks with one gap forces a detour; every raw-path move, checked with
    exact segment distances (not only the cell centres), keeps the inflation."""
    rng = np.random.default_rng(200 + seed)
    gap = float(rng.uniform(1.5, 8.5))
    wall = [
        Tree(x=6.0, y=float(y), radius=0.45, height=10.0)
        for y in np.arange(0.3, 10.0, 0.8)
        if abs(y - gap) > 1.2
    ]
    # Scattered trunks on both sides, clear of the wall and of the start and goal columns.
    scattered = [
        Tree(
            x=float(rng.choice([rng.uniform(2.5, 4.8), rng.uniform(7.2, 9.5)])),
            y=float(rng.uniform(0.5, 9.5)),
            radius=float(rng.uniform(0.2, 0.5)),
            height=10.0,
        )
        for _ in range(6)
    ]
    world = World(bounds=Bounds([0, 0, 0], [12, 10, 4]), trees=wall + scattered).validate()
    # Start and goal level with each other, 4 m from the gap: the straight line hits the wall.
    side = gap + 4.0 if gap < 5.0 else gap - 4.0
    start, goal = [1.0, side, 1.0], [11.0, side, 3.0]
    # These five draws leave the start, the goal and the gap free: a path must be found.
    p = plan_path(
        world=world,
        start=start,
        goal=goal,
        vehicle_radius=0.3,
        config=PlannerConfig(resolution=0.25, connectivity=connectivity, safety_margin=0.1),
    )
    assert p.straight_line_blocked, "the wall must force a detour"
    clearances, _ = world.segment_clearances(p.raw_path[:-1], p.raw_path[1:])
    assert np.min(clearances) >= p.inflation - 1e-9, (
        f"a raw-path move cuts {p.inflation - np.min(clearances):.2e} m into the inflation"
    )


# ---- plan_path result fields on a world small enough to work out by hand --------------


def hand_world():
    """Bounds 4 x 4 x 2 m; a slab whose underside is 1.5 m above the ground over the
    start-goal line, and a short trunk far from it (listed first, so the slab is boxes[0]
    while trees[0] is the first obstacle)."""
    return World(
        bounds=Bounds([0, 0, 0], [4, 4, 2]),
        trees=[Tree(x=0.5, y=3.5, radius=0.25, height=1.0)],
        boxes=[Box(center=[2.0, 0.5, 1.75], size=[4.0, 1.0, 0.5])],
    ).validate()


HAND_CONFIG = dict(resolution=0.5, connectivity=6, safety_margin=0.1)


def test_plan_fields_from_first_principles():
    """Start (0.1, 0.1, 0) beside cell (0, 0, 0); goal on the centre of cell (8, 2, 0).

    Every shortest 6-connected cell path makes 8 + 2 moves of 0.5 m (cost 5 m) through
    11 cells at z = 0; the goal's centre coincides with the goal and is dropped, the
    start's is not. Nothing blocks the straight segment, which runs 1.5 m under the slab."""
    start, goal = [0.1, 0.1, 0.0], [4.0, 1.0, 0.0]
    p = plan_path(
        world=hand_world(),
        start=start,
        goal=goal,
        config=PlannerConfig(**HAND_CONFIG),
        vehicle_radius=0.3,
    )
    assert p.grid_shape == (9, 9, 5)  # 4 / 0.5 + 1, 4 / 0.5 + 1, 2 / 0.5 + 1
    assert (p.resolution, p.connectivity) == (0.5, 6)
    assert p.inflation == pytest.approx(0.4, abs=1e-15)
    assert p.safety_margin == 0.1
    assert p.free_cell_threshold == pytest.approx(math.hypot(0.4, 0.25), abs=1e-15)
    assert p.dijkstra_cost == pytest.approx(5.0, abs=1e-12)
    assert p.raw_cells.shape == (11, 3)
    np.testing.assert_array_equal(p.raw_cells[0], [0, 0, 0])
    np.testing.assert_array_equal(p.raw_cells[-1], [8, 2, 0])
    assert len(p.raw_path) == 12, "start + 11 centres + goal - the goal's own centre"
    np.testing.assert_array_equal(p.raw_path[0], start)
    np.testing.assert_array_equal(p.raw_path[1], [0.0, 0.0, 0.0])
    np.testing.assert_array_equal(p.raw_path[-1], goal)
    steps = np.linalg.norm(np.diff(p.raw_path, axis=0), axis=1)
    assert steps.min() > 0.1, "a zero-length step: a duplicated centre was kept"
    raw = math.hypot(0.1, 0.1) + 5.0
    straight = math.hypot(3.9, 0.9)
    assert p.raw_length == pytest.approx(raw, abs=1e-12)
    np.testing.assert_array_equal(p.waypoints, [start, goal])
    np.testing.assert_array_equal(p.waypoint_indices, [0, 11])
    assert p.condensed_length == pytest.approx(straight, abs=1e-12)
    assert p.straight_line_length == pytest.approx(straight, abs=1e-12)
    assert p.reduction_percent == pytest.approx(100.0 * (raw - straight) / raw, abs=1e-10)
    assert p.straight_line_clearance == pytest.approx(1.5, abs=1e-12)
    assert p.condensed_clearance == pytest.approx(1.5, abs=1e-12)
    assert p.condensed_nearest_obstacle == "boxes[0]"
    assert not p.straight_line_blocked
    assert p.planning_time_s == pytest.approx(
        p.grid_time_s + p.search_time_s + p.condense_time_s, abs=1e-9
    )
    assert min(p.grid_time_s, p.search_time_s, p.condense_time_s) > 0.0

    d = p.to_dict()
    expected = {
        "grid_shape": [9, 9, 5],
        "grid_cells": 405,
        "resolution_m": 0.5,
        "connectivity": 6,
        "inflation_m": p.inflation,
        "safety_margin_m": 0.1,
        "free_cell_threshold_m": p.free_cell_threshold,
        "planning_time_s": p.planning_time_s,
        "grid_time_s": p.grid_time_s,
        "search_time_s": p.search_time_s,
        "condense_time_s": p.condense_time_s,
        "raw_points": 12,
        "raw_length_m": p.raw_length,
        "dijkstra_cost_m": p.dijkstra_cost,
        "condensed_length_m": p.condensed_length,
        "reduction_percent": p.reduction_percent,
        "straight_line_length_m": p.straight_line_length,
        "straight_line_clearance_m": p.straight_line_clearance,
        "straight_line_blocked": False,
        "condensed_clearance_m": p.condensed_clearance,
        "condensed_nearest_obstacle": "boxes[0]",
        "waypoints": [start, goal],
    }
    assert d == expected
    assert type(d["grid_cells"]) is int and type(d["raw_points"]) is int


def test_plan_from_a_cell_centre_start_drops_the_duplicate_centre():
    """Start on the centre of cell (0, 0, 0), goal beside cell (8, 2, 0): now the start's
    centre is dropped and the goal's kept."""
    start, goal = [0.0, 0.0, 0.0], [3.9, 0.9, 0.0]
    p = plan_path(
        world=hand_world(),
        start=start,
        goal=goal,
        config=PlannerConfig(**HAND_CONFIG),
        vehicle_radius=0.3,
    )
    assert len(p.raw_path) == 12
    np.testing.assert_array_equal(
        p.raw_path[1], [0.5, 0.0, 0.0] if p.raw_cells[1][0] == 1 else [0.0, 0.5, 0.0]
    )
    np.testing.assert_array_equal(p.raw_path[-2], [4.0, 1.0, 0.0])
    np.testing.assert_array_equal(p.raw_path[-1], goal)
    assert p.raw_length == pytest.approx(5.0 + math.hypot(0.1, 0.1), abs=1e-12)
    # The same away from the origin: start on the centre of cell (1, 1, 0).
    p = plan_path(
        world=hand_world(),
        start=[0.5, 0.5, 0.0],
        goal=[3.9, 0.9, 0.0],
        config=PlannerConfig(**HAND_CONFIG),
        vehicle_radius=0.3,
    )
    assert len(p.raw_path) == 10  # start, 9 centres after cell (1, 1, 0)... (8, 2, 0), goal
    assert np.linalg.norm(p.raw_path[1] - p.raw_path[0]) == pytest.approx(0.5, abs=1e-15)
    assert p.raw_length == pytest.approx(4.0 + math.hypot(0.1, 0.1), abs=1e-12)


def test_plan_with_the_default_config():
    # PlannerConfig(): 0.2 m cells, 6-connected, 0.2 m margin; no radius: a point vehicle.
    p = plan_path(world=hand_world(), start=[0.0, 0.0, 0.0], goal=[4.0, 1.0, 0.0])
    assert p.grid_shape == (21, 21, 11)  # 4 / 0.2 + 1, 4 / 0.2 + 1, 2 / 0.2 + 1
    assert (p.resolution, p.connectivity, p.safety_margin, p.inflation) == (0.2, 6, 0.2, 0.2)
    assert p.dijkstra_cost == pytest.approx(5.0, abs=1e-9)  # 20 + 5 moves of 0.2 m


def test_straight_line_blocked_is_a_strict_comparison_with_the_inflation():
    p = plan_path(
        world=hand_world(),
        start=[0.1, 0.1, 0.0],
        goal=[4.0, 1.0, 0.0],
        config=PlannerConfig(**HAND_CONFIG),
        vehicle_radius=0.3,
    )
    assert not dataclasses.replace(p, straight_line_clearance=p.inflation).straight_line_blocked
    assert dataclasses.replace(
        p, straight_line_clearance=np.nextafter(p.inflation, 0.0)
    ).straight_line_blocked


def test_endpoint_on_the_bounds_is_accepted_and_clipped():
    # Bounds are a closed box with 1e-9 m slack; a point in the slack is moved onto it.
    world = hand_world()
    p = plan_path(
        world=world,
        start=[0.0, 0.0, 0.0],
        goal=[4.0 + 5e-10, 1.0, -5e-10],
        config=PlannerConfig(**HAND_CONFIG),
        vehicle_radius=0.3,
    )
    np.testing.assert_array_equal(p.raw_path[-1], [4.0, 1.0, 0.0])
    with pytest.raises(
        ConfigError,
        match=r"^goal \(4, 1, -2e-09\) is outside the map bounds "
        r"min \(0, 0, 0\) \.\. max \(4, 4, 2\)$",
    ):
        plan_path(
            world=world,
            start=[0.0, 0.0, 0.0],
            goal=[4.0, 1.0, -2e-9],
            config=PlannerConfig(**HAND_CONFIG),
            vehicle_radius=0.3,
        )


def test_endpoint_clearance_boundaries():
    """Exactly the inflation from the trunk is allowed; on the surface is 'too close to',
    not 'inside' (binary-exact numbers: trunk radius 0.5 at x = 5, inflation 0.5)."""
    world = small_world()
    np.testing.assert_array_equal(
        _check_endpoint("start", [6.0, 3.0, 1.0], world, 0.5), [6.0, 3.0, 1.0]
    )
    with pytest.raises(ConfigError) as info:
        _check_endpoint("start", [6.0 - 2**-20, 3.0, 1.0], world, 0.5)
    assert str(info.value) == (
        f"start ({6.0 - 2**-20:g}, 3, 1) is too close to obstacle trees[0] inflated by 0.5 m "
        f"(vehicle radius + safety margin): its distance to the surface is "
        f"{0.5 - 2**-20:.4g} m < 0.5 m"
    )
    with pytest.raises(
        ConfigError,
        match=r"^goal \(5.5, 3, 1\) is too close to obstacle "
        r"trees\[0\] .* is 0 m < 0.5 m$",
    ):
        _check_endpoint("goal", [5.5, 3.0, 1.0], world, 0.5)
    with pytest.raises(
        ConfigError,
        match=r"^goal \(5.25, 3, 1\) is inside obstacle "
        r"trees\[0\] .* is -0.25 m < 0.5 m$",
    ):
        _check_endpoint("goal", [5.25, 3.0, 1.0], world, 0.5)
    for bad in (None, [1.0, 2.0, math.nan], [[1.0, 2.0, 3.0]]):
        with pytest.raises(
            ConfigError,
            match=r"^start = .*: must be 3 finite coordinates "
            r"\(x, y, z\) in m$",
        ):
            _check_endpoint("start", bad, world, 0.5)


def test_planner_config_and_vehicle_radius_messages():
    for config, message in [
        (PlannerConfig(connectivity=True), "planner.connectivity = True: must be 6 or 26"),
        (PlannerConfig(connectivity=26.5), "planner.connectivity = 26.5: must be 6 or 26"),
        (PlannerConfig(safety_margin=-0.5), "planner.safety_margin = -0.5: must be >= 0"),
        (
            PlannerConfig(algorithm="bfs"),
            "planner.algorithm = 'bfs': valid algorithms are dijkstra, buckets, astar",
        ),
    ]:
        with pytest.raises(ConfigError) as info:
            plan_small(config=config)
        assert str(info.value) == message
    assert PlannerConfig(safety_margin=0.0, connectivity=26).validate().safety_margin == 0.0
    assert PlannerConfig(algorithm="buckets").validate().algorithm == "buckets"
    with pytest.raises(ConfigError, match=r"^mine.resolution = 0: must be > 0$"):
        PlannerConfig(resolution=0).validate(name="mine")
    for radius in (-0.1, math.nan, math.inf):
        with pytest.raises(ConfigError, match=r"^vehicle_radius = .*: must be >= 0 \(m\)$"):
            plan_small(vehicle_radius=radius)
    with pytest.raises(ValueError, match="^plan_path needs a world"):
        plan_path(start=[0.5, 0.5, 1.0], goal=[9.5, 5.5, 3.0])
    with pytest.raises(ConfigError, match=r"^world.trees\[0\].radius = 0.0: must be > 0$"):
        plan_small(world=World(trees=[Tree(radius=0.0)]))


def test_grid_size_limit_message():
    # 10, 12, 14 m / 0.03 m = 333.3, 400, 466.7: 334 x 401 x 467 = 6.25e7 > 3e7 cells.
    world = World(bounds=Bounds([0, 0, 0], [10, 12, 14])).validate()
    cells = 334 * 401 * 467
    with pytest.raises(ConfigError) as info:
        plan_path(
            world=world, start=[1, 1, 1], goal=[2, 2, 2], config=PlannerConfig(resolution=0.03)
        )
    assert str(info.value) == (
        f"planner.resolution = 0.03 m gives a 334 x 401 x 467 grid ({cells:.3g} cells, about "
        f"{cells * 50 / 1e9:.0f} GB to plan); the limit is 3e+07 cells: use a coarser "
        f"resolution or smaller world.bounds (min (0, 0, 0), max (10, 12, 14))"
    )
    assert f"{cells * 50 / 1e9:.0f}" == "3"


def test_grid_size_limit_is_inclusive(monkeypatch):
    """Exactly 3e7 cells (300 x 250 x 400 at 1 m) passes the check; one more plane fails.
    The grid is not built: a stand-in for build_occupancy_grid stops the plan there."""
    import quad_drake.planning.planner as planner

    class Built(Exception):
        pass

    def stop(*args, **kwargs):
        raise Built

    monkeypatch.setattr(planner, "build_occupancy_grid", stop)
    world = World(bounds=Bounds([0, 0, 0], [299, 249, 399])).validate()
    with pytest.raises(Built):
        plan_path(
            world=world, start=[1, 1, 1], goal=[2, 2, 2], config=PlannerConfig(resolution=1.0)
        )
    world = World(bounds=Bounds([0, 0, 0], [299, 249, 400])).validate()
    with pytest.raises(ConfigError, match=r"300 x 250 x 401 grid"):
        plan_path(
            world=world, start=[1, 1, 1], goal=[2, 2, 2], config=PlannerConfig(resolution=1.0)
        )


def test_attach_takes_the_nearest_free_corner_of_the_enclosing_cell():
    """p sits at (1.3, 1.2, 1.1) cells inside the cube of cells (1..2)^3 of a grid with an
    offset origin and 0.5 m cells. Its distances [cells] to the 8 corners, from the
    offsets (dx, dy, dz) in {0.3, 0.7} x {0.2, 0.8} x {0.1, 0.9}, order them as below;
    occupying them one by one must move the attachment down this list."""
    origin, res = np.array([-1.0, 2.0, 0.5]), 0.5
    p = origin + res * np.array([1.3, 1.2, 1.1])
    order = [(1, 1, 1), (2, 1, 1), (1, 2, 1), (1, 1, 2), (2, 2, 1), (2, 1, 2), (1, 2, 2), (2, 2, 2)]
    dist = [math.dist((1.3, 1.2, 1.1), c) for c in order]
    assert dist == sorted(dist)
    world = World(bounds=Bounds(origin.tolist(), (origin + 3 * res).tolist())).validate()
    occupied = np.zeros((4, 4, 4), dtype=bool)
    for c in order:
        grid = OccupancyGrid(origin=origin, resolution=res, occupied=occupied.copy(), threshold=0.0)
        (got,) = _attach({"start": p}, grid, world, 0.1)
        assert tuple(got) == c, f"with {occupied.sum()} corners occupied: got {tuple(got)}"
        assert got.dtype.kind == "i"
        occupied[c] = True
    grid = OccupancyGrid(origin=origin, resolution=res, occupied=occupied, threshold=0.0)
    with pytest.raises(
        ConfigError,
        match=r"^start \(-0.35, 2.6, 1.05\): no free grid cell "
        r"next to it .* at resolution 0.5 m",
    ):
        _attach({"start": p}, grid, world, 0.1)


def test_goal_too_close_for_the_grid_is_explained():
    trees = [Tree(x=float(x), y=float(y), radius=1.0, height=10.0) for x in (8, 10) for y in (4, 6)]
    world = World(bounds=Bounds([0, 0, 0], [10, 6, 4]), trees=trees).validate()
    with pytest.raises(ConfigError, match=r"^goal \(9, 5, 1\): no free grid cell"):
        plan_small(
            world=world,
            start=[1.0, 1.0, 1.0],
            goal=[9.0, 5.0, 1.0],
            config=PlannerConfig(resolution=2.0, connectivity=6, safety_margin=0.1),
        )


def test_a_one_cell_plan():
    # Start and goal on neighbouring cell centres, 0.5 m apart: both centres are dropped.
    p = plan_path(
        world=hand_world(),
        start=[0.0, 0.0, 0.0],
        goal=[0.5, 0.0, 0.0],
        config=PlannerConfig(**HAND_CONFIG),
        vehicle_radius=0.3,
    )
    np.testing.assert_array_equal(p.raw_path, [[0, 0, 0], [0.5, 0, 0]])
    assert p.raw_length == 0.5 and p.reduction_percent == 0.0
    # From (0.1, 0.1, 0): start, centre (0, 0, 0), goal; under 1 m of raw path, and the
    # straight segment saves 100 (r - c) / r percent of it.
    p = plan_path(
        world=hand_world(),
        start=[0.1, 0.1, 0.0],
        goal=[0.5, 0.0, 0.0],
        config=PlannerConfig(**HAND_CONFIG),
        vehicle_radius=0.3,
    )
    raw, straight = math.hypot(0.1, 0.1) + 0.5, math.hypot(0.4, 0.1)
    np.testing.assert_array_equal(p.raw_path, [[0.1, 0.1, 0], [0, 0, 0], [0.5, 0, 0]])
    assert p.raw_length == pytest.approx(raw, abs=1e-15)
    assert p.reduction_percent == pytest.approx(100 * (raw - straight) / raw, abs=1e-12)


def test_no_path_message_names_the_settings():
    wall = [Tree(x=5.0, y=float(y), radius=0.3, height=10.0) for y in np.arange(-0.2, 6.3, 0.8)]
    world = World(bounds=Bounds([0, 0, 0], [10, 6, 4]), trees=wall).validate()
    with pytest.raises(NoPathError) as info:
        plan_small(world=world)
    assert str(info.value) == (
        "no collision-free path from start (0.5, 0.5, 1) to goal (9.5, 5.5, 3) at resolution "
        "0.25 m, 26-connected, with obstacles inflated by 0.4 m: the goal is cut off from "
        "the start (e.g. by a wall of trees or boxes)"
    )
    assert info.value.__cause__ is None and info.value.__suppress_context__


def test_scenario_values_and_keyword_overrides():
    scenario = types.SimpleNamespace(
        world=hand_world(),
        start=[0.1, 0.1, 0.0],
        goal=[4.0, 1.0, 0.0],
        planner=PlannerConfig(**HAND_CONFIG),
        vehicle=types.SimpleNamespace(vehicle_radius=0.3),
    )
    p = plan_path(scenario)
    assert p.inflation == pytest.approx(0.4, abs=1e-15)
    np.testing.assert_array_equal(p.waypoints, [scenario.start, scenario.goal])
    # Keywords win over the scenario's values.
    q = plan_path(
        scenario,
        start=[0.0, 0.0, 0.0],
        goal=[3.5, 0.5, 0.0],
        vehicle_radius=0.2,
        config=PlannerConfig(resolution=0.5, connectivity=26, safety_margin=0.05),
    )
    assert q.inflation == pytest.approx(0.25, abs=1e-15) and q.connectivity == 26
    np.testing.assert_array_equal(q.waypoints, [[0, 0, 0], [3.5, 0.5, 0]])
    other = World(bounds=Bounds([0, 0, 0], [4, 4, 2])).validate()
    r = plan_path(scenario, world=other)
    assert r.condensed_clearance == math.inf and r.condensed_nearest_obstacle is None
    # Without a scenario or a radius the vehicle is a point.
    s = plan_path(
        world=hand_world(),
        start=[0.1, 0.1, 0.0],
        goal=[4.0, 1.0, 0.0],
        config=PlannerConfig(**HAND_CONFIG),
    )
    assert s.inflation == 0.1

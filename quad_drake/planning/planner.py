"""plan_path: occupancy grid -> Dijkstra raw path -> condensed waypoints.

Every obstacle is inflated by ``inflation = vehicle_radius + safety_margin``
[m]: a point or segment is collision-free when its exact clearance from every
obstacle surface is at least ``inflation`` (the vehicle is a sphere of radius
``vehicle_radius`` around its centre, plus the margin).
"""

import math
import time
from dataclasses import dataclass, field
from decimal import Decimal

import numpy as np

from quad_drake.config import ConfigError, check_nonnegative, check_positive
from quad_drake.kinds import PLANNER_KINDS
from quad_drake.planning.astar import grid_astar
from quad_drake.planning.buckets import grid_dijkstra_buckets
from quad_drake.planning.condense import condense_path, path_length
from quad_drake.planning.dijkstra import NoPathError, grid_dijkstra
from quad_drake.planning.grid import (
    OccupancyGrid,
    build_occupancy_grid,
    free_cell_threshold,
    grid_shape,
)
from quad_drake.planning.world import World
from quad_drake.progress import Step

__all__ = ["PlannerConfig", "PlanResult", "plan_path", "check_grid_size", "NoPathError"]


#: Largest grid plan_path builds. Planning costs about 50 bytes per cell
#: (measured: a peak of 0.38 GB for the 8.4e6-cell 0.1 m paper forest, Python
#: included, benchmarks/bench_planner.py), so this is ~1.5 GB.
MAX_GRID_CELLS = 3e7
#: PlannerConfig.algorithm -> the grid search it runs.
SEARCHES = {"dijkstra": grid_dijkstra, "buckets": grid_dijkstra_buckets, "astar": grid_astar}
_BYTES_PER_CELL = 50
#: Grid searches over at least this many cells announce themselves when they
#: start: they take seconds (~0.1-1 us a cell) in one compiled call.
LARGE_SEARCH_CELLS = 2e6


@dataclass
class PlannerConfig:
    """Planner settings (YAML: the scenario's ``planner:`` block).

    ``kind: gcs`` plans with the scenario's ``gcs:`` settings and the same
    bounds and inflation (safety_margin); the grid fields then only shape
    the grid path whose points seed GCS's regions.
    """

    kind: str = "grid"  # "grid" (Dijkstra + condensing) or "gcs" (convex regions + GCS)
    resolution: float = 0.2  # m, grid cell edge length
    connectivity: int = 6  # moves per cell: 6 (faces only) or 26 (faces, edges, corners)
    safety_margin: float = 0.2  # m, clearance kept beyond the vehicle radius from every obstacle
    # "dijkstra" (a compiled heap; the default, whose paths are skimage's
    # MCP_Geometric's), "buckets" (the same algorithm with a bucket queue:
    # faster and leaner on fine grids) or "astar" (A*: far fewer cells where
    # the path is nearly straight). All three find the optimal cost; among
    # equally short paths they may pick different ones.
    algorithm: str = "dijkstra"

    def validate(self, *, name: str = "planner") -> "PlannerConfig":
        """Raises ConfigError naming the first invalid field; returns self."""
        if self.kind not in PLANNER_KINDS:
            raise ConfigError(
                f"{name}.kind = {self.kind!r}: valid planners are {', '.join(PLANNER_KINDS)}"
            )
        check_positive(name, "resolution", self.resolution)
        if isinstance(self.connectivity, bool) or self.connectivity not in (6, 26):
            raise ConfigError(f"{name}.connectivity = {self.connectivity!r}: must be 6 or 26")
        check_nonnegative(name, "safety_margin", self.safety_margin)
        if self.algorithm not in SEARCHES:
            raise ConfigError(
                f"{name}.algorithm = {self.algorithm!r}: valid algorithms are {', '.join(SEARCHES)}"
            )
        return self


@dataclass
class PlanResult:
    """Everything plan_path found (lengths in m, times in s)."""

    grid_shape: tuple[int, int, int]  # cells along x, y, z
    resolution: float  # m, cell edge length
    connectivity: int  # 6 or 26
    inflation: float  # m, vehicle radius + safety margin
    safety_margin: float  # m
    planning_time_s: float  # s, grid + Dijkstra + condensing (wall clock)
    grid_time_s: float  # s, building the occupancy grid
    search_time_s: float  # s, Dijkstra
    condense_time_s: float  # s, condensing
    raw_path: np.ndarray  # (N, 3) m, exact start, Dijkstra cell centres, exact goal
    raw_cells: np.ndarray  # (M, 3) int, grid indices of the Dijkstra cells
    waypoints: np.ndarray  # (K, 3) m, condensed path from start to goal
    waypoint_indices: np.ndarray  # (K,) int, rows of raw_path kept as waypoints
    raw_length: float  # m, length of raw_path
    dijkstra_cost: float  # m, grid path cost from the start cell to the goal cell
    condensed_length: float  # m, length of waypoints
    reduction_percent: float  # %, 100 * (raw - condensed) / raw
    straight_line_length: float  # m, |goal - start|
    straight_line_clearance: float  # m, exact clearance of the segment start-goal
    condensed_clearance: float  # m, exact clearance of the condensed path
    condensed_nearest_obstacle: str | None  # obstacle where that minimum occurs
    free_cell_threshold: float = field(default=math.nan)  # m, clearance a free cell centre has

    @property
    def straight_line_blocked(self) -> bool:
        """True if the straight segment start-goal keeps less than the inflation."""
        return self.straight_line_clearance < self.inflation

    def to_dict(self) -> dict:
        """A JSON-friendly summary (lists and floats; raw path omitted)."""
        return {
            "grid_shape": list(self.grid_shape),
            "grid_cells": int(np.prod(self.grid_shape)),
            "resolution_m": self.resolution,
            "connectivity": self.connectivity,
            "inflation_m": self.inflation,
            "safety_margin_m": self.safety_margin,
            "free_cell_threshold_m": self.free_cell_threshold,
            "planning_time_s": self.planning_time_s,
            "grid_time_s": self.grid_time_s,
            "search_time_s": self.search_time_s,
            "condense_time_s": self.condense_time_s,
            "raw_points": int(len(self.raw_path)),
            "raw_length_m": self.raw_length,
            "dijkstra_cost_m": self.dijkstra_cost,
            "condensed_length_m": self.condensed_length,
            "reduction_percent": self.reduction_percent,
            "straight_line_length_m": self.straight_line_length,
            "straight_line_clearance_m": self.straight_line_clearance,
            "straight_line_blocked": self.straight_line_blocked,
            "condensed_clearance_m": self.condensed_clearance,
            "condensed_nearest_obstacle": self.condensed_nearest_obstacle,
            "waypoints": self.waypoints.tolist(),
        }


def check_grid_size(
    world: World, resolution: float, field: str = "planner.resolution"
) -> tuple[int, int, int]:
    """The grid shape of ``world`` at ``resolution`` [m]; ConfigError (naming ``field``)
    beyond MAX_GRID_CELLS."""
    shape = grid_shape(world, resolution)
    cells = math.prod(shape)
    if cells > MAX_GRID_CELLS:
        gigabytes = cells * _BYTES_PER_CELL // 10**9
        nx, ny, nz = (_count(n, "d") for n in shape)
        raise ConfigError(
            f"{field} = {resolution!r} m gives a {nx} x {ny} x {nz} grid "
            f"({_count(cells, '.3g')} cells, about {_count(gigabytes, '.0f')} GB "
            f"to plan); the limit is {MAX_GRID_CELLS:.0e} cells: use a coarser resolution or "
            f"smaller world.bounds (min {_fmt(world.bounds.min)}, max "
            f"{_fmt(world.bounds.max)})"
        )
    return shape


def _count(n: int, spec: str) -> str:
    """``n`` formatted by ``spec``; beyond a float's range (a tiny resolution) as 1.23e+456."""
    if n < 1e15:
        return format(n if spec == "d" else float(n), spec)
    return f"{Decimal(n):.3g}"


def _fmt(p) -> str:
    return "(" + ", ".join(f"{v:g}" for v in p) + ")"


def _check_endpoint(name: str, p, world: World, inflation: float) -> np.ndarray:
    try:
        arr = np.asarray(p, dtype=float) if p is not None else None
    except (TypeError, ValueError):  # e.g. ["a", 0, 0]: not numbers at all
        arr = None
    if arr is None or arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ConfigError(f"{name} = {p!r}: must be 3 finite coordinates (x, y, z) in m")
    if not world.bounds.contains(arr):
        raise ConfigError(
            f"{name} {_fmt(arr)} is outside the map bounds "
            f"min {_fmt(world.bounds.min)} .. max {_fmt(world.bounds.max)}"
        )
    obstacle, d = world.nearest_obstacle(arr)
    if d < inflation:
        where = "inside" if d < 0 else "too close to"
        raise ConfigError(
            f"{name} {_fmt(arr)} is {where} obstacle {obstacle} inflated by "
            f"{inflation:g} m (vehicle radius + safety margin): its distance to the "
            f"surface is {d:.4g} m < {inflation:g} m"
        )
    return np.clip(arr, world.bounds.min, world.bounds.max)


def _attach(
    points: dict[str, np.ndarray], grid: OccupancyGrid, world: World, inflation: float
) -> list[np.ndarray]:
    """For each named exact point p: the free grid cell next to it, joined to it by a
    clear segment (the nearest such corner of its cell, or its nearest cell centre).

    One exact clearance query for all the points; ConfigError for the first point
    that has no such cell.
    """
    candidates = []
    for p in points.values():
        base = np.floor((p - grid.origin) / grid.resolution + 1e-9).astype(int)
        corners = base + np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)])
        cells = np.unique(np.vstack([grid.point_to_index(p)[None], corners]), axis=0)
        free = [c for c in cells if grid.is_free(c)]
        free.sort(key=lambda c: float(np.linalg.norm(grid.index_to_point(c) - p)))
        candidates.append(np.array(free, dtype=int).reshape(-1, 3))
    ends = grid.index_to_point(np.vstack(candidates))
    starts = np.repeat(
        np.array(list(points.values()), dtype=float), [len(c) for c in candidates], axis=0
    )
    clear = np.split(
        world.segments_clear(starts, ends, inflation), np.cumsum([len(c) for c in candidates])[:-1]
    )
    attached = []
    for (name, p), cells, ok in zip(points.items(), candidates, clear):
        if not np.any(ok):
            raise ConfigError(
                f"{name} {_fmt(p)}: no free grid cell next to it is reachable by a "
                f"collision-free straight segment at resolution {grid.resolution:g} m; it is "
                f"too close to an obstacle for this grid: move it or use a finer resolution"
            )
        attached.append(cells[int(np.argmax(ok))])
    return attached


def plan_path(
    scenario=None,
    *,
    world: World | None = None,
    start=None,
    goal=None,
    config: PlannerConfig | None = None,
    vehicle_radius: float | None = None,
) -> PlanResult:
    """Plans a collision-free path: grid, Dijkstra, condensing.

    Either pass a ``scenario`` (anything with ``world``, ``start``, ``goal``,
    ``planner`` and ``vehicle.vehicle_radius``, e.g. quad_drake.scenario.Scenario)
    or the pieces as keywords; keywords override the scenario's values.

    Args:
        world: obstacles and bounds.
        start, goal: exact points [m]; must lie in the bounds and keep
            ``vehicle_radius + config.safety_margin`` from every obstacle.
        config: resolution, connectivity, safety margin (default PlannerConfig()).
        vehicle_radius: radius [m] of the vehicle (arm length + propeller
            radius); default 0 when neither it nor a scenario is given.

    Raises:
        ConfigError (a ValueError) naming the point or field for bad input;
        NoPathError (a ValueError) if the goal cannot be reached.
    """
    if scenario is not None:
        world = scenario.world if world is None else world
        start = scenario.start if start is None else start
        goal = scenario.goal if goal is None else goal
        config = scenario.planner if config is None else config
        if vehicle_radius is None:
            vehicle_radius = scenario.vehicle.vehicle_radius
    if world is None:
        raise ValueError("plan_path needs a world (or a scenario)")
    config = PlannerConfig() if config is None else config
    config.validate()
    world.validate()
    vehicle_radius = 0.0 if vehicle_radius is None else float(vehicle_radius)
    if not math.isfinite(vehicle_radius) or vehicle_radius < 0:
        raise ConfigError(f"vehicle_radius = {vehicle_radius!r}: must be >= 0 (m)")
    inflation = vehicle_radius + config.safety_margin
    start = _check_endpoint("start", start, world, inflation)
    goal = _check_endpoint("goal", goal, world, inflation)
    if np.linalg.norm(goal - start) < 1e-9:
        raise ConfigError(f"goal {_fmt(goal)} coincides with start {_fmt(start)}: nothing to plan")

    t0 = time.perf_counter()
    threshold = free_cell_threshold(inflation, config.resolution, config.connectivity)
    shape = check_grid_size(world, config.resolution)
    size = f"{shape[0]} x {shape[1]} x {shape[2]} = {int(np.prod(shape)):.3g} cells"
    with Step(f"occupancy grid ({size})") as step:
        grid = build_occupancy_grid(
            world,
            config.resolution,
            threshold=threshold,
            progress=lambda k, n: step.advance(k, n, "obstacles"),
        )
    start_cell, goal_cell = _attach({"start": start, "goal": goal}, grid, world, inflation)
    t1 = time.perf_counter()
    try:
        with Step(
            f"grid search ({config.algorithm}, {config.connectivity}-connected, {size})",
            announce=bool(np.prod(shape) >= LARGE_SEARCH_CELLS),
        ):
            cost, cells = SEARCHES[config.algorithm](
                grid.free,
                start_cell,
                goal_cell,
                connectivity=config.connectivity,
                resolution=config.resolution,
            )
    except NoPathError:
        raise NoPathError(
            f"no collision-free path from start {_fmt(start)} to goal {_fmt(goal)} "
            f"at resolution {config.resolution:g} m, {config.connectivity}-connected, "
            f"with obstacles inflated by {inflation:g} m: the goal is cut off from "
            f"the start (e.g. by a wall of trees or boxes)"
        ) from None
    t2 = time.perf_counter()
    centres = grid.index_to_point(cells)
    # The raw path runs from the exact start through the cell centres to the
    # exact goal; a centre that coincides with the start or goal is dropped.
    raw_path = np.vstack([start, centres, goal])
    keep = np.ones(len(raw_path), dtype=bool)
    tol = 1e-9 * max(1.0, config.resolution)
    if np.linalg.norm(centres[0] - start) <= tol:
        keep[1] = False
    if np.linalg.norm(centres[-1] - goal) <= tol:
        keep[-2] = False
    raw_path = raw_path[keep]
    with Step(f"condensing the {len(raw_path)}-point raw path") as step:
        idx = condense_path(
            raw_path,
            world,
            min_clearance=inflation,
            progress=lambda k, n: step.advance(k, n, "points"),
        )
    t3 = time.perf_counter()

    waypoints = raw_path[idx]
    raw_length = path_length(raw_path)
    condensed_length = path_length(waypoints)
    # The condensed segments and the straight line in one exact clearance query.
    values, names = world.segment_clearances(
        np.vstack([waypoints[:-1], start]), np.vstack([waypoints[1:], goal])
    )
    nearest = int(np.argmin(values[:-1]))
    return PlanResult(
        grid_shape=grid.shape,
        resolution=float(config.resolution),
        connectivity=int(config.connectivity),
        inflation=inflation,
        safety_margin=float(config.safety_margin),
        planning_time_s=t3 - t0,
        grid_time_s=t1 - t0,
        search_time_s=t2 - t1,
        condense_time_s=t3 - t2,
        raw_path=raw_path,
        raw_cells=cells,
        waypoints=waypoints,
        waypoint_indices=idx,
        raw_length=raw_length,
        dijkstra_cost=cost,
        condensed_length=condensed_length,
        reduction_percent=(
            100.0 * (raw_length - condensed_length) / raw_length if raw_length > 0 else 0.0
        ),
        straight_line_length=float(np.linalg.norm(goal - start)),
        straight_line_clearance=float(values[-1]),
        condensed_clearance=float(values[nearest]),
        condensed_nearest_obstacle=names[nearest],  # None without obstacles
        free_cell_threshold=threshold,
    )

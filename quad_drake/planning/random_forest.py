"""Seeded random forests: trunks (and optional boxes) scattered over a scenario's map.

``generate_forest`` draws vertical trunks, then boxes resting on the ground,
by rejection sampling with ``np.random.default_rng(seed)``, so a seed always
gives the same forest. Every obstacle

* lies inside the map bounds in x and y (its whole footprint);
* keeps ``min_spacing`` between its footprint and every other one (the
  horizontal gap between surfaces, a lower bound on the 3-D gap);
* keeps at least ``inflation + endpoint_clearance`` from the start and the
  goal, by the exact signed distances of quad_drake.planning.world, so the
  endpoints are always free.

Whether a path exists through the forest is not decided here: plan_path
raises NoPathError when it does not (quad_drake.mission.plan_mission names the
forest in the message).

``scenario_forest(scenario)`` is the world of a scenario's ``forest:`` block
(quad_drake.scenario.Scenario.resolved applies it). Units: metres; trunks
stand on z = 0, like every World obstacle.
"""

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from quad_drake.config import ConfigError, check_integer, check_nonnegative, check_positive
from quad_drake.kinds import FOREST_KINDS
from quad_drake.limits import check_obstacle_count
from quad_drake.planning.grid import move_length
from quad_drake.planning.world import Bounds, Box, Tree, World, box_sdf, tree_sdf

__all__ = ["ForestConfig", "FOREST_KINDS", "generate_forest", "scenario_forest", "describe_forest"]


#: Rejection sampling gives up after this many failed draws in a row for one
#: obstacle: the map is then (nearly) full at the requested spacing.
MAX_CONSECUTIVE_REJECTIONS = 2000


@dataclass
class ForestConfig:
    """Where the obstacles come from (YAML: the scenario's ``forest:`` block)."""

    kind: str = "scenario"  # "scenario": world as given; "random": generated trees and boxes
    seed: int = 0  # seed of np.random.default_rng; the same seed gives the same forest
    tree_count: int = 30  # number of trunks (unless tree_density > 0)
    tree_density: float = 0.0  # trunks per m^2 of map area (x-y); > 0 overrides tree_count
    radius: list[float] = field(default_factory=lambda: [0.2, 0.5])  # m, trunk radius range
    height: list[float] = field(default_factory=lambda: [12.0, 18.0])  # m, trunk height range
    min_spacing: float = 0.5  # m, least horizontal gap between any two obstacle surfaces
    box_count: int = 0  # number of boxes (rocks, huts) resting on the ground
    box_size_min: list[float] = field(default_factory=lambda: [0.5, 0.5, 0.5])  # m, x, y, z
    box_size_max: list[float] = field(default_factory=lambda: [2.0, 2.0, 2.0])  # m, x, y, z
    # m, free radius around start and goal beyond the planner inflation; scenario_forest
    # raises it to what the grid needs to attach the endpoints (sqrt(3) cells + half a move).
    endpoint_clearance: float = 0.5

    def validate(self, *, name: str = "forest") -> "ForestConfig":
        """Raises ConfigError naming the first invalid field; returns self."""
        if self.kind not in FOREST_KINDS:
            raise ConfigError(
                f"{name}.kind = {self.kind!r}: valid kinds are {', '.join(FOREST_KINDS)}"
            )
        for key in ("seed", "tree_count", "box_count"):
            check_integer(name, key, getattr(self, key))
        check_nonnegative(name, "tree_density", self.tree_density)
        check_nonnegative(name, "min_spacing", self.min_spacing)
        check_nonnegative(name, "endpoint_clearance", self.endpoint_clearance)
        for key, n in (("radius", 2), ("height", 2), ("box_size_min", 3), ("box_size_max", 3)):
            value = getattr(self, key)
            if len(value) != n:
                raise ConfigError(f"{name}.{key} = {value!r}: must have {n} entries")
            for i, v in enumerate(value):
                check_positive(name, f"{key}[{i}]", v)
        for key in ("radius", "height"):
            lo, hi = getattr(self, key)
            if lo > hi:
                raise ConfigError(
                    f"{name}.{key} = {[lo, hi]!r}: must be [min, max] with min <= max"
                )
        for i, (lo, hi) in enumerate(zip(self.box_size_min, self.box_size_max)):
            if lo > hi:
                raise ConfigError(
                    f"{name}.box_size_min[{i}] = {lo!r} must be <= box_size_max[{i}] = {hi!r}"
                )
        return self

    def tree_number(self, bounds: Bounds) -> int:
        """Trunks to place in ``bounds``: tree_density * map area if > 0, else tree_count."""
        if self.tree_density > 0:
            area = (bounds.max[0] - bounds.min[0]) * (bounds.max[1] - bounds.min[1])
            return int(round(self.tree_density * area))
        return self.tree_count

    def check_obstacle_count(self, bounds: Bounds, *, name: str = "forest") -> None:
        """ConfigError when the forest in ``bounds`` would exceed the obstacle limit
        (quad_drake.limits.MAX_OBSTACLES)."""
        n = self.tree_number(bounds)
        source = (
            f"{name}.tree_density = {self.tree_density!r} per m^2 ({n} trees)"
            if self.tree_density > 0
            else f"{name}.tree_count = {self.tree_count!r}"
        )
        check_obstacle_count(n, self.box_count, name=source)


def _rect_sdf(px, py, cx, cy, hx, hy):
    """2-D signed distance [m] from points to axis-aligned rectangles (half sizes hx, hy)."""
    qx = np.abs(px - cx) - hx
    qy = np.abs(py - cy) - hy
    return np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0)) + np.minimum(np.maximum(qx, qy), 0.0)


class _Footprints:
    """The x-y footprints placed so far: discs (x, y, r) and rectangles (x, y, hx, hy)."""

    def __init__(self):
        self.discs = np.empty((0, 3))
        self.rects = np.empty((0, 4))

    def gap_to_disc(self, x, y, r) -> float:
        """Least signed gap [m] between the disc and every footprint (inf if none)."""
        d, q = self.discs, self.rects
        gaps = np.concatenate(
            [
                np.hypot(d[:, 0] - x, d[:, 1] - y) - d[:, 2] - r,
                _rect_sdf(x, y, q[:, 0], q[:, 1], q[:, 2], q[:, 3]) - r,
            ]
        )
        return float(gaps.min()) if len(gaps) else math.inf

    def gap_to_rect(self, x, y, hx, hy) -> float:
        """Least signed gap [m] between the rectangle and every footprint (inf if none)."""
        d, q = self.discs, self.rects
        # Rectangle-rectangle: the SDF of the Minkowski sum at the other's centre.
        gaps = np.concatenate(
            [
                _rect_sdf(d[:, 0], d[:, 1], x, y, hx, hy) - d[:, 2],
                _rect_sdf(x, y, q[:, 0], q[:, 1], q[:, 2] + hx, q[:, 3] + hy),
            ]
        )
        return float(gaps.min()) if len(gaps) else math.inf


def generate_forest(
    config: ForestConfig, *, bounds: Bounds, start, goal, inflation: float
) -> World:
    """A seeded random World inside ``bounds`` whose ``start`` and ``goal`` are free.

    Trunks get a radius and height drawn uniformly from ``config.radius`` and
    ``config.height`` and an axis position that keeps the whole trunk inside
    the bounds; boxes get a size drawn per axis from [box_size_min,
    box_size_max], rest on z = 0 and stay inside the bounds in x and y. A
    draw is rejected when it comes closer than ``config.min_spacing`` to an
    earlier obstacle, or closer than ``inflation + config.endpoint_clearance``
    [m] to ``start`` or ``goal`` (exact 3-D signed distance).

    Deterministic: ``np.random.default_rng(config.seed)`` draws the trunks,
    then the boxes. Raises ConfigError when the requested number does not
    fit (after MAX_CONSECUTIVE_REJECTIONS failed draws in a row), saying how
    many did.
    """
    config.validate()
    check_nonnegative("generate_forest", "inflation", inflation)
    lo = np.asarray(bounds.min, dtype=float)
    hi = np.asarray(bounds.max, dtype=float)
    ends = np.array([start, goal], dtype=float).reshape(2, 3)
    keep_out = inflation + config.endpoint_clearance
    rng = np.random.default_rng(config.seed)
    placed = _Footprints()
    span = hi[:2] - lo[:2]
    where = (
        f"map x-y {span[0]:g} x {span[1]:g} m (world.bounds), forest.min_spacing "
        f"{config.min_spacing:g} m, {keep_out:g} m kept free round start and goal "
        f"(the inflation {inflation:g} m: vehicle radius from vehicle.arm_length and "
        f"vehicle.propeller_radius, plus planner.safety_margin; and "
        f"forest.endpoint_clearance {config.endpoint_clearance:g} m), seed {config.seed}"
    )

    config.check_obstacle_count(bounds)
    n_trees = config.tree_number(bounds)
    if n_trees and 2 * config.radius[1] > span.min():
        raise ConfigError(
            f"forest.radius = {config.radius!r}: trunks up to "
            f"{2 * config.radius[1]:g} m wide do not fit the {where}"
        )
    trees: list[Tree] = []
    rejections = 0
    while len(trees) < n_trees:
        if rejections >= MAX_CONSECUTIVE_REJECTIONS:
            raise ConfigError(
                f"forest: only {len(trees)} of {n_trees} trees fit ({where}): "
                f"lower forest.tree_count/tree_density or min_spacing"
            )
        r = rng.uniform(config.radius[0], config.radius[1])
        h = rng.uniform(config.height[0], config.height[1])
        x, y = rng.uniform(lo[:2] + r, hi[:2] - r)
        free = tree_sdf(ends[:, 0], ends[:, 1], ends[:, 2], x, y, r, h)
        if np.all(free >= keep_out) and placed.gap_to_disc(x, y, r) >= config.min_spacing:
            trees.append(Tree(x=float(x), y=float(y), radius=float(r), height=float(h)))
            placed.discs = np.vstack([placed.discs, [x, y, r]])
            rejections = 0
        else:
            rejections += 1

    size_lo = np.asarray(config.box_size_min, dtype=float)
    size_hi = np.asarray(config.box_size_max, dtype=float)
    if config.box_count and np.any(size_hi[:2] > span):
        raise ConfigError(
            f"forest.box_size_max = {config.box_size_max!r}: boxes that large "
            f"do not fit the {where}"
        )
    boxes: list[Box] = []
    rejections = 0
    while len(boxes) < config.box_count:
        if rejections >= MAX_CONSECUTIVE_REJECTIONS:
            raise ConfigError(
                f"forest: only {len(boxes)} of {config.box_count} boxes fit "
                f"among the {n_trees} trees ({where}): lower forest.box_count, "
                f"the box sizes or min_spacing"
            )
        half = 0.5 * rng.uniform(size_lo, size_hi)
        x, y = rng.uniform(lo[:2] + half[:2], hi[:2] - half[:2])
        free = box_sdf(ends[:, 0], ends[:, 1], ends[:, 2], x, y, half[2], *half)
        if (
            np.all(free >= keep_out)
            and placed.gap_to_rect(x, y, half[0], half[1]) >= config.min_spacing
        ):
            boxes.append(
                Box(center=[float(x), float(y), float(half[2])], size=[float(s) for s in 2 * half])
            )
            placed.rects = np.vstack([placed.rects, [x, y, half[0], half[1]]])
            rejections = 0
        else:
            rejections += 1
    return World(
        bounds=Bounds(min=[float(v) for v in lo], max=[float(v) for v in hi]),
        trees=trees,
        boxes=boxes,
    ).validate()


def scenario_forest(scenario) -> World:
    """The world a ``forest.kind: random`` scenario flies: its generated trees and boxes.

    ``scenario`` is a quad_drake.scenario.Scenario (anything with ``forest``,
    ``world``, ``start``, ``goal``, ``planner`` and ``vehicle``). The world
    keeps ``world.bounds`` and gets the trees and boxes of generate_forest,
    with the planner's inflation (vehicle radius + safety margin) and an
    endpoint clearance of at least sqrt(3) resolution + half the longest grid
    move, so that plan_path can always join the start and the goal to a free
    grid cell. Scenario.resolved() calls it, once per scenario.
    """
    forest, planner = scenario.forest, scenario.planner
    attach = math.sqrt(3.0) * planner.resolution + 0.5 * move_length(
        planner.resolution, planner.connectivity
    )
    config = dataclasses.replace(forest, endpoint_clearance=max(forest.endpoint_clearance, attach))
    return generate_forest(
        config,
        bounds=scenario.world.bounds,
        start=scenario.start,
        goal=scenario.goal,
        inflation=scenario.vehicle.vehicle_radius + planner.safety_margin,
    )


def describe_forest(scenario) -> str:
    """A resolved scenario's forest, e.g. "random forest (seed 3: 20 trees, 1 box)"."""
    if scenario.forest.kind != "random":
        return "the scenario's forest"
    t, b = len(scenario.world.trees), len(scenario.world.boxes)
    return (
        f"random forest (seed {scenario.forest.seed}: {t} tree{'s' * (t != 1)}, "
        f"{b} box{'es' * (b != 1)})"
    )

"""The forest world: map bounds, vertical tree trunks and axis-aligned boxes.

Every collision question in quad-drake goes through the exact signed distance
(SDF) of the obstacle solids defined here:

* ``World.point_clearance(p)``: signed distance [m] from a point to the nearest
  obstacle surface (positive outside, zero on the surface, negative inside:
  minus the depth below the surface).
* ``World.segment_clearance(p0, p1)``: the minimum of that signed distance along
  the straight segment p0-p1 [m]: positive means the segment keeps that much
  clearance, zero means it touches, negative means it penetrates (the value is
  minus the deepest penetration along the segment).
* ``World.path_clearance(points)``: the same over every segment of a polyline,
  with the segment and obstacle where the minimum occurs.

The obstacles are the real (NOT inflated) solids. Planning inflates them by
``vehicle_radius + safety_margin`` simply by requiring a clearance of at least
that value.

What quad-drake reports (``plan``, ``fly``, campaign rows) is instead the
clearance beyond the vehicle radius, ``clearance_beyond_radius``: the gap
between the vehicle's bounding sphere and the obstacles (CLEARANCE_DEFINITION),
which the planner keeps at least ``safety_margin``.

Exactness. The SDF of a convex solid is a convex function of position, so along
a segment it is a convex function of the segment parameter. Its minimum is found
by golden-section search on every (segment, obstacle) pair that can matter, run
until the bracket is below 1e-15 of the segment length (value error below
1e-13 m for segments up to 100 m, because the SDF is 1-Lipschitz); the segment
ends are always evaluated exactly. No sampling is involved. Pairs that cannot
matter are skipped with rigorous lower bounds. The loops are compiled with numba
(quad_drake.planning.clearance_kernels).

Units: metres throughout; the world frame has z up and the ground at z = 0.
"""

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from quad_drake.config import ConfigError, check_finite, check_positive
from quad_drake.limits import check_obstacle_count
from quad_drake.planning import clearance_kernels as kernels
from quad_drake.planning.clearance_kernels import box_sdf, tree_sdf

__all__ = [
    "Tree",
    "Box",
    "Bounds",
    "World",
    "PathClearance",
    "CLEARANCE_DEFINITION",
    "clearance_beyond_radius",
]

#: What every reported clearance is (the JSON reports carry it as "clearance_definition").
CLEARANCE_DEFINITION = (
    "beyond the vehicle radius: the distance [m] from the vehicle's "
    "bounding sphere (radius arm_length + propeller_radius, centred on the "
    "path) to the nearest obstacle surface; negative: contact"
)


@dataclass
class Tree:
    """A vertical tree trunk: a solid cylinder standing on the ground."""

    x: float = 0.0  # m, trunk axis position in world x
    y: float = 0.0  # m, trunk axis position in world y
    radius: float = 0.3  # m, trunk radius
    height: float = 15.0  # m, trunk top above the ground; the trunk spans z in [0, height]


@dataclass
class Box:
    """An axis-aligned solid box (a rock, a hut, a wall section)."""

    center: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.5])  # m, box centre (x, y, z)
    size: list[float] = field(
        default_factory=lambda: [1.0, 1.0, 1.0]
    )  # m, full edge lengths along x, y, z


@dataclass
class Bounds:
    """The map box that the vehicle's centre must stay in."""

    min: list[float] = field(default_factory=lambda: [-2.0, -2.0, 0.0])  # m, lower corner (x, y, z)
    max: list[float] = field(
        default_factory=lambda: [28.0, 21.0, 12.0]
    )  # m, upper corner (x, y, z)

    def contains(self, p, *, tol: float = 1e-9) -> bool:
        """True if the point p [m] lies in the closed box (with tol [m] slack)."""
        p = np.asarray(p, dtype=float)
        return bool(
            np.all(p >= np.asarray(self.min) - tol) and np.all(p <= np.asarray(self.max) + tol)
        )


def clearance_beyond_radius(centre_clearance: float, vehicle_radius: float) -> float | None:
    """The reported clearance [m] (CLEARANCE_DEFINITION) of a path whose centre line keeps
    ``centre_clearance`` [m] from the obstacle surfaces; None without obstacles (infinite)."""
    if not math.isfinite(centre_clearance):
        return None
    return float(centre_clearance) - float(vehicle_radius)


class PathClearance(NamedTuple):
    """Minimum clearance of a polyline from every obstacle."""

    clearance: float  # m, min signed distance over the whole path (inf if no obstacles)
    segment_index: int  # index i of the segment points[i]-points[i+1] where it occurs (-1 if none)
    obstacle: str | None  # name of the nearest obstacle, e.g. "trees[3]" or "boxes[0]"


def _as_points(p, what: str) -> np.ndarray:
    arr = np.asarray(p, dtype=float)
    if arr.shape[-1:] != (3,):
        raise ValueError(f"{what}: expected 3 coordinates per point, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{what}: coordinates must be finite, got {arr.tolist()}")
    return arr


class _Obstacles:
    """All obstacles of a world as flat parameter arrays (index o in [0, n))."""

    def __init__(self, world: "World"):
        trees = np.array(
            [[t.x, t.y, t.radius, t.height] for t in world.trees], dtype=float
        ).reshape(-1, 4)
        boxes = np.array(
            [list(b.center) + [0.5 * s for s in b.size] for b in world.boxes], dtype=float
        ).reshape(-1, 6)
        self.n_trees = len(trees)
        self.n = len(trees) + len(boxes)
        self.names = [f"trees[{i}]" for i in range(len(trees))] + [
            f"boxes[{i}]" for i in range(len(boxes))
        ]
        self.trees = trees
        self.boxes = boxes
        # Axis-aligned bounding boxes of every obstacle, (n, 3) lower/upper [m].
        lo = np.concatenate(
            [
                np.c_[trees[:, 0] - trees[:, 2], trees[:, 1] - trees[:, 2], np.zeros(len(trees))],
                boxes[:, :3] - boxes[:, 3:],
            ]
        ).reshape(-1, 3)
        hi = np.concatenate(
            [
                np.c_[trees[:, 0] + trees[:, 2], trees[:, 1] + trees[:, 2], trees[:, 3]],
                boxes[:, :3] + boxes[:, 3:],
            ]
        ).reshape(-1, 3)
        self.aabb_lo, self.aabb_hi = lo, hi
        #: The arguments the clearance kernels take after the points.
        self.kernel_arrays = (trees, boxes, lo, hi)

    def sdf_all(self, p: np.ndarray) -> np.ndarray:
        """SDF of every point (shape (m, 3)) to every obstacle: shape (m, n)."""
        out = np.empty((len(p), self.n))
        x, y, z = (p[:, i : i + 1] for i in range(3))
        if self.n_trees:
            t = self.trees
            out[:, : self.n_trees] = tree_sdf(x, y, z, t[:, 0], t[:, 1], t[:, 2], t[:, 3])
        if self.n > self.n_trees:
            b = self.boxes
            out[:, self.n_trees :] = box_sdf(
                x, y, z, b[:, 0], b[:, 1], b[:, 2], b[:, 3], b[:, 4], b[:, 5]
            )
        return out


@dataclass
class World:
    """Map bounds and obstacles; loadable from YAML (see quad_drake.scenario)."""

    bounds: Bounds = field(default_factory=Bounds)  # m, box the vehicle centre stays in
    trees: list[Tree] = field(default_factory=list)  # vertical trunks standing on z = 0
    boxes: list[Box] = field(default_factory=list)  # axis-aligned solid boxes

    # ---- validation ----------------------------------------------------------
    def validate(self, *, name: str = "world") -> "World":
        """Raises ConfigError naming the first invalid field; returns self."""
        for key in ("min", "max"):
            value = getattr(self.bounds, key)
            if len(value) != 3:
                raise ConfigError(f"{name}.bounds.{key} = {value!r}: must have 3 entries (x, y, z)")
            for i, v in enumerate(value):
                check_finite(f"{name}.bounds", f"{key}[{i}]", v)
        for i, (lo, hi) in enumerate(zip(self.bounds.min, self.bounds.max)):
            if not lo < hi:
                raise ConfigError(f"{name}.bounds: min[{i}] = {lo!r} must be < max[{i}] = {hi!r}")
        check_obstacle_count(len(self.trees), len(self.boxes), name=name)
        for i, tree in enumerate(self.trees):
            owner = f"{name}.trees[{i}]"
            check_finite(owner, "x", tree.x)
            check_finite(owner, "y", tree.y)
            check_positive(owner, "radius", tree.radius)
            check_positive(owner, "height", tree.height)
        for i, box in enumerate(self.boxes):
            owner = f"{name}.boxes[{i}]"
            for key in ("center", "size"):
                value = getattr(box, key)
                if len(value) != 3:
                    raise ConfigError(f"{owner}.{key} = {value!r}: must have 3 entries (x, y, z)")
            for j in range(3):
                check_finite(owner, f"center[{j}]", box.center[j])
                check_positive(owner, f"size[{j}]", box.size[j])
        # (the obstacle lists' key, their arrays): not a field, set by _obstacles()
        self._cache: tuple[tuple, _Obstacles] | None = None
        return self

    # ---- obstacle arrays (rebuilt when the obstacle lists change) ----------
    def _obstacles(self) -> _Obstacles:
        key = (
            tuple((t.x, t.y, t.radius, t.height) for t in self.trees),
            tuple((tuple(b.center), tuple(b.size)) for b in self.boxes),
        )
        cache = getattr(self, "_cache", None)
        if cache is None or cache[0] != key:
            cache = (key, _Obstacles(self))
            self._cache = cache
        return cache[1]

    def obstacle_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The obstacles as arrays [m]: trees (n, 4) x, y, radius, height; boxes (m, 6)
        centre, half sizes; and every obstacle's bounding box, lower and upper corners
        (n + m, 3), trees first: this world's cached arrays, not to be modified."""
        return self._obstacles().kernel_arrays

    @property
    def obstacle_names(self) -> list[str]:
        """Names of all obstacles: "trees[i]" then "boxes[j]" (their YAML paths)."""
        return self._obstacles().names

    # ---- clearance queries -------------------------------------------------
    def point_clearances(self, points) -> np.ndarray:
        """Signed distance [m] of each point (shape (m, 3)) to every obstacle: (m, n)."""
        p = _as_points(points, "points").reshape(-1, 3)
        return self._obstacles().sdf_all(p)

    def point_clearance(self, p):
        """Signed distance [m] from p to the nearest obstacle surface.

        Positive outside every obstacle, zero on a surface, negative inside
        (minus the depth). ``p`` is one point (3,) -> float, or (m, 3) ->
        (m,) array. ``inf`` when the world has no obstacles.
        """
        arr = _as_points(p, "p")
        flat = arr.reshape(-1, 3)
        obs = self._obstacles()
        values = obs.sdf_all(flat).min(axis=1) if obs.n else np.full(len(flat), np.inf)
        return float(values[0]) if arr.ndim == 1 else values

    def nearest_obstacle(self, p) -> tuple[str | None, float]:
        """(name, signed distance [m]) of the obstacle nearest to the point p."""
        obs = self._obstacles()
        if not obs.n:
            return None, math.inf
        d = obs.sdf_all(_as_points(p, "p").reshape(1, 3))[0]
        k = int(np.argmin(d))
        return obs.names[k], float(d[k])

    def _segments_min(self, a: np.ndarray, b: np.ndarray, threshold: float | None):
        """Core of the segment queries; a, b of shape (m, 3).

        threshold None: returns (min SDF (m,), obstacle index (m,)), exact.
        threshold given: returns a bool (m,) array, True where the minimum SDF
        along the segment is >= threshold (exact decision).
        """
        obs = self._obstacles()
        m = len(a)
        if obs.n == 0 or m == 0:
            if threshold is not None:
                return np.ones(m, dtype=bool)
            return np.full(m, np.inf), np.full(m, -1)
        a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
        if threshold is None:
            return kernels.segment_minima(a, b, *obs.kernel_arrays)
        return kernels.segments_above(a, b, threshold, *obs.kernel_arrays)

    def segment_clearance(self, p0, p1) -> float:
        """Minimum signed distance [m] from the segment p0-p1 to every obstacle.

        Positive: the clearance kept by the whole segment. Zero: it touches a
        surface. Negative: it penetrates; the value is minus the deepest
        penetration along the segment. Obstacles are NOT inflated. ``inf``
        when the world has no obstacles.
        """
        a = _as_points(p0, "p0").reshape(1, 3)
        b = _as_points(p1, "p1").reshape(1, 3)
        return float(self._segments_min(a, b, None)[0][0])

    def segment_clearances(self, p0, p1) -> tuple[np.ndarray, list[str | None]]:
        """Vectorised segment_clearance over segments p0[k]-p1[k] (shape (m, 3)).

        Returns (clearances [m] of shape (m,), nearest obstacle name per segment).
        """
        a = _as_points(p0, "p0").reshape(-1, 3)
        b = _as_points(p1, "p1").reshape(-1, 3)
        if a.shape != b.shape:
            raise ValueError(f"p0 and p1 must have the same shape, got {a.shape} and {b.shape}")
        values, k = self._segments_min(a, b, None)
        names = self._obstacles().names
        return values, [names[i] if i >= 0 else None for i in k]

    def segments_clear(self, p0, p1, min_clearance: float) -> np.ndarray:
        """True for each segment p0[k]-p1[k] whose clearance is >= min_clearance [m].

        Exact decision (same computation as segment_clearance), but faster:
        obstacles that provably stay farther than min_clearance are skipped.
        """
        a = _as_points(p0, "p0").reshape(-1, 3)
        b = _as_points(p1, "p1").reshape(-1, 3)
        if a.shape != b.shape:
            raise ValueError(f"p0 and p1 must have the same shape, got {a.shape} and {b.shape}")
        return self._segments_min(a, b, float(min_clearance))

    def path_clearance(self, points) -> PathClearance:
        """Minimum clearance [m] of the polyline through ``points`` (shape (N, 3)).

        Checks the continuous path (every segment points[i]-points[i+1]
        exactly, not only the points). Returns PathClearance(clearance,
        segment_index, obstacle). A single point gives its point clearance
        with segment_index 0. Fast: 10^4 segments among 36 obstacles take a few
        ms, because the smallest vertex value bounds the answer and only the
        pairs a lower bound leaves below it are minimised.
        """
        p = _as_points(points, "points").reshape(-1, 3)
        if len(p) == 0:
            raise ValueError("points: the path has no points")
        if len(p) == 1:
            p = np.vstack([p, p])
        obs = self._obstacles()
        if obs.n == 0:
            return PathClearance(math.inf, -1, None)
        value, i, k = kernels.path_minimum(np.ascontiguousarray(p), *obs.kernel_arrays)
        return PathClearance(float(value), int(i), obs.names[k])

"""plan_gcs: a smooth trajectory through convex free regions, by Graphs of Convex Sets.

The peer of the grid planner (:func:`quad_drake.planning.plan_path`): the same
world, start, goal, map bounds and inflation ``vehicle_radius +
safety_margin`` [m], but the result is a time-parametrised trajectory found by
convex optimisation (Marcucci, Petersen, von Wrangel, Tedrake, "Motion planning
around obstacles with convex optimization", Science Robotics 2023) with
Drake's ``GcsTrajectoryOptimization``.

Regions. Every obstacle is replaced by a convex polytope that CONTAINS the
obstacle inflated by ``inflation + region_margin``: a tree of radius r and
height H becomes the prism over the regular ``polygon_sides``-gon
circumscribed about the circle of radius r + inflation + margin, from z =
-(inflation + margin) to H + inflation + margin; a box becomes the box grown
by inflation + margin on every side. A point outside such a prism is at least
``inflation`` from the trunk, and a point outside the grown box is at least
``inflation`` from the box (L-infinity distance >= inflation implies Euclidean
distance >= inflation). ``pydrake.geometry.optimization.Iris`` grows convex
regions around seeds inside the domain = the map bounds (the grid planner's
bounds: the vehicle centre stays in the closed box; the ground z = min_z is
not an obstacle). Each region is then certified: it must not intersect any of
the margin-free prisms (an LP per pair, ``HPolyhedron.IntersectsWith``), so
it keeps at least ``region_margin`` beyond the inflated obstacles up to the LP
tolerance. (Iris returns the whole domain when its first iteration already
excludes the seed, so the certificate is not a formality.)

Seeds. The start and the goal first (pushed ``seed_offset`` into the
interior when they lie on the map boundary, because Iris tests the seed's
containment with a strict inequality), then points of the grid planner's raw
Dijkstra path (cell centres that keep the grid's free-cell clearance from every
obstacle): the first raw point no region contains yet, until every raw point
is covered and the regions' intersection graph connects a region holding the
start with a region holding the goal; if all points are covered but the graph
is still cut, the midpoint of the first consecutive raw pair that shares no
region is seeded. Raw points whose region failed (the seed was not kept, or
the certificate failed) are skipped. Finally the regions that neither the
coverage nor the connection needs are dropped (``prune_regions``): the GCS
solve time grows fast with overlapping regions (paper forest: 16 -> 10
regions, solve 6 s -> 0.4 s).

Trajectory. One Bezier curve of ``order`` per visited region, with all of its
control points in the region (so by the convex hull property the whole curve
segment is in it): ``AddRegions``, ``AddTimeCost``, ``AddPathLengthCost``,
``AddVelocityBounds`` (the box |v_i| <= max_speed per axis),
``AddPathContinuityConstraints`` for orders 1..continuity_order, and zero
velocity and acceleration at the start and goal points (order-0 subgraphs
joined by ``AddZeroDerivativeConstraints``). Path continuity in Drake
constrains the derivatives in the segment parameter s in [0, 1]; the time
derivatives are d^k q/dt^k = (d^k r/ds^k) / h^k with h the segment duration,
so they are continuous only when neighbouring segments have the same h. Every
edge therefore also gets the linear constraint h_u = h_v (all segments share
one duration): then path continuity IS time continuity, and the problem stays
convex (a time-continuity constraint proper, ``AddContinuityConstraints``, is
nonlinear; measured on the paper forest it needed SNOPT and 47 s). Solved with
the convex relaxation and rounding (``GraphOfConvexSetsOptions``).

Acceleration. GCS bounds velocity, not acceleration. The solution is then
time-scaled uniformly, t -> alpha t, with the smallest alpha that brings its
peak |acceleration| within max_acceleration and its peak |velocity| within
max_speed (Euclidean norms; the GCS velocity bound is per axis): velocity
scales by 1/alpha, acceleration by 1/alpha^2, while the path (every control
point, so the region containment) and the rest conditions at both ends are
unchanged. Since all segments share one duration h, a linear (so convex)
sufficient acceleration bound exists: q'' = r''(s) / h^2 and h^2 >= 2 h_ref h -
h_ref^2 for every h, so bounding each control point of r'' (per axis) by
max_acceleration (2 h_ref h - h_ref^2) bounds |q''_i| <= max_acceleration.
With ``acceleration_iterations`` > 0, GCS is solved again with this bound at
h_ref = the last scaled duration, and the shortest scaled flight is kept
(paper forest: 26.7 s of flight without, 22.0 s with).

Output. The Bezier segments are converted exactly to power-basis polynomials
(see :func:`bezier_to_power`) in a 3-row PiecewisePolynomial, which the
mission's TrajectorySource and ``quad_drake.simulation.with_hold`` use like
the quintic trajectory. Lengths in m, times in s.
"""

import contextlib
import logging
import math
import time
from dataclasses import dataclass
from typing import Optional

import numpy as np
from pydrake.geometry.optimization import (
    GraphOfConvexSetsOptions,
    HPolyhedron,
    Iris,
    IrisOptions,
    Point,
)
from pydrake.planning import GcsTrajectoryOptimization
from pydrake.polynomial import Polynomial
from pydrake.trajectories import BezierCurve, PiecewisePolynomial

from quad_drake.config import ConfigError, check_integer, check_nonnegative, check_positive
from quad_drake.planning.dijkstra import NoPathError
from quad_drake.planning.planner import PlannerConfig, _check_endpoint, _fmt, plan_path
from quad_drake.planning.world import World
from quad_drake.progress import Step

__all__ = [
    "GcsConfig",
    "GcsPlan",
    "plan_gcs",
    "obstacle_polytopes",
    "bezier_to_power",
    "peak_norm",
    "SOLVERS",
]

#: GcsConfig.solver -> pydrake.solvers class name (None: Drake chooses).
SOLVERS = {
    "clarabel": "ClarabelSolver",
    "scs": "ScsSolver",
    "mosek": "MosekSolver",
    "gurobi": "GurobiSolver",
    "auto": None,
}
_CONTAIN_TOL = 1e-6  # m, slack when asking which region holds a point or control point
#: Most GcsConfig.polygon_sides: a 360-gon overshoots its circle by 0.004 %, and
#: Iris's time grows with the faces (20 000 sides: one paper-forest region > 90 s).
MAX_POLYGON_SIDES = 360


@dataclass
class GcsConfig:
    """Settings of plan_gcs (lengths m, times s)."""

    order: int = 5  # Bezier order of each segment (control points: order + 1)
    continuity_order: int = 2  # C^k in time across segments (velocity, acceleration for 2)
    max_speed: Optional[float] = (
        None  # m/s, |v| bound; None: the scenario's trajectory.average_speed
    )
    max_acceleration: Optional[float] = (
        None  # m/s^2; None: the scenario's trajectory.max_acceleration
    )
    time_weight: float = 1.0  # weight of the total duration in the GCS cost [1/s]
    path_length_weight: float = 1.0  # weight of the path-length bound in the GCS cost [1/m]
    min_segment_duration: float = 1e-3  # s, h_min of every region's segment
    max_segment_duration: float = 20.0  # s, h_max of every region's segment
    polygon_sides: int = 32  # sides of the polygon circumscribed about each inflated trunk
    region_margin: float = 1e-3  # m, extra growth of the obstacle polytopes for Iris
    seed_offset: float = 0.05  # m, seeds on the map boundary are moved this far inside
    max_regions: int = 100  # give up (NoPathError) after this many regions
    prune_regions: bool = True  # drop regions the coverage and connection do not need
    iris_iteration_limit: int = 100  # Iris alternations per region
    iris_termination_threshold: float = 2e-2  # m^3, Iris stops when the ellipsoid grows less
    max_rounded_paths: int = 5  # paths GCS rounds from the relaxation
    # GCS re-solves with a linear acceleration bound (tangent of h^2 at the last
    # scaled duration); the shortest scaled flight is kept. 0: velocity bound only.
    acceleration_iterations: int = 3
    rounding_seed: int = 0  # seed of the randomised rounding
    solver: str = "clarabel"  # convex solver: clarabel, scs, mosek, gurobi or auto

    def validate(self, *, name: str = "gcs") -> "GcsConfig":
        """Raises ConfigError naming the first invalid field; returns self."""
        check_integer(name, "order", self.order, minimum=3)
        check_integer(name, "continuity_order", self.continuity_order, minimum=1)
        if self.continuity_order >= self.order:
            raise ConfigError(
                f"{name}.continuity_order = {self.continuity_order!r}: must be "
                f"< order = {self.order!r}"
            )
        for key in ("max_speed", "max_acceleration"):
            if getattr(self, key) is not None:
                check_positive(name, key, getattr(self, key))
        check_nonnegative(name, "time_weight", self.time_weight)
        check_nonnegative(name, "path_length_weight", self.path_length_weight)
        if self.time_weight == 0 and self.path_length_weight == 0:
            raise ConfigError(
                f"{name}.time_weight and {name}.path_length_weight are both 0: "
                f"the cost would be empty"
            )
        check_positive(name, "min_segment_duration", self.min_segment_duration)
        check_positive(name, "max_segment_duration", self.max_segment_duration)
        if not self.max_segment_duration > self.min_segment_duration:
            raise ConfigError(
                f"{name}.max_segment_duration = {self.max_segment_duration!r}: "
                f"must be > min_segment_duration = {self.min_segment_duration!r}"
            )
        check_integer(name, "polygon_sides", self.polygon_sides, minimum=3)
        if self.polygon_sides > MAX_POLYGON_SIDES:
            raise ConfigError(
                f"{name}.polygon_sides = {self.polygon_sides!r}: at most "
                f"{MAX_POLYGON_SIDES} (every Iris call grows with the faces of "
                f"every obstacle; 32 sides overshoot the grown trunk by 0.5 %)"
            )
        check_positive(name, "region_margin", self.region_margin)
        check_positive(name, "seed_offset", self.seed_offset)
        check_integer(name, "max_regions", self.max_regions, minimum=2)
        if not isinstance(self.prune_regions, bool):
            raise ConfigError(
                f"{name}.prune_regions = {self.prune_regions!r}: must be true or false"
            )
        check_integer(name, "iris_iteration_limit", self.iris_iteration_limit, minimum=1)
        check_positive(name, "iris_termination_threshold", self.iris_termination_threshold)
        check_integer(name, "max_rounded_paths", self.max_rounded_paths, minimum=1)
        check_integer(name, "acceleration_iterations", self.acceleration_iterations)
        check_integer(name, "rounding_seed", self.rounding_seed)
        if self.solver not in SOLVERS:
            raise ConfigError(
                f"{name}.solver = {self.solver!r}: valid solvers are {', '.join(SOLVERS)}"
            )
        return self


@dataclass
class GcsPlan:
    """What plan_gcs found: the trajectory, its regions, timings and checks."""

    position: PiecewisePolynomial  # 3 rows [m], exact power-basis copy of the Bezier segments
    segments: list[BezierCurve]  # the time-scaled Bezier segments [m], [s]
    segment_regions: np.ndarray  # (K-1,) int, index of the region holding each segment
    regions: list[HPolyhedron]  # certified collision-free regions
    seeds: np.ndarray  # (R, 3) m, the Iris seed of each region
    inflation: float  # m, vehicle radius + safety margin
    region_margin: float  # m, extra growth of the obstacle polytopes
    max_speed: float  # m/s, bound on |v| the trajectory keeps
    max_acceleration: float  # m/s^2, bound on |a| the trajectory keeps
    time_scale: float  # alpha applied to the GCS solution's time (> 1: slowed down)
    unscaled_duration: float  # s, the GCS solution's duration before scaling
    peak_speed: float  # m/s, max |v| of the final trajectory
    peak_acceleration: float  # m/s^2, max |a| of the final trajectory
    path_length: float  # m, arc length of the trajectory
    clearance: float  # m, rigorous lower bound on the curve's clearance from every obstacle
    clearance_obstacle: str | None  # obstacle nearest to the curve
    solver: str  # name of the solver GCS used
    seed_path_time_s: float  # s, grid planner run for the seeds
    region_time_s: float  # s, Iris and certificates
    solve_time_s: float  # s, GCS relaxation, rounding and restrictions
    planning_time_s: float  # s, everything plan_gcs did (wall clock)

    @property
    def breaks(self) -> np.ndarray:
        """(K,) s, segment boundaries, from 0 to the total duration."""
        return np.asarray(self.position.get_segment_times(), float)

    @property
    def waypoints(self) -> np.ndarray:
        """(K, 3) m, the segments' end points (start, the joints, goal)."""
        pts = [s.control_points()[:, 0] for s in self.segments]
        return np.array(pts + [self.segments[-1].control_points()[:, -1]])

    @property
    def total_duration(self) -> float:
        """Flight time [s] from start to goal."""
        return float(self.position.end_time() - self.position.start_time())

    def sampled_path(self, period: float = 0.05) -> np.ndarray:
        """(N, 3) m, the trajectory's positions every ``period`` [s] and at its end
        (what figures draw where a grid plan has its raw path)."""
        times = np.append(np.arange(0.0, self.total_duration, period), self.total_duration)
        return self.position.vector_values(self.position.start_time() + times).T

    def to_dict(self) -> dict:
        """A JSON-friendly summary (lists and floats; regions as counts)."""
        return {
            "planner": "gcs",
            "num_regions": len(self.regions),
            "num_segments": len(self.segments),
            "order": int(self.segments[0].order()),
            "inflation_m": self.inflation,
            "region_margin_m": self.region_margin,
            "max_speed_m_s": self.max_speed,
            "max_acceleration_m_s2": self.max_acceleration,
            "time_scale": self.time_scale,
            "unscaled_duration_s": self.unscaled_duration,
            "total_duration_s": self.total_duration,
            "peak_speed_m_s": self.peak_speed,
            "peak_acceleration_m_s2": self.peak_acceleration,
            "path_length_m": self.path_length,
            "clearance_m": self.clearance if math.isfinite(self.clearance) else None,
            "clearance_obstacle": self.clearance_obstacle,
            "solver": self.solver,
            "seed_path_time_s": self.seed_path_time_s,
            "region_time_s": self.region_time_s,
            "solve_time_s": self.solve_time_s,
            "planning_time_s": self.planning_time_s,
            "breaks_s": self.breaks.tolist(),
            "waypoints": self.waypoints.tolist(),
            "segment_regions": self.segment_regions.tolist(),
        }


# ---- geometry -------------------------------------------------------------------


def obstacle_polytopes(world: World, grow: float, sides: int = 32) -> list[HPolyhedron]:
    """Convex polytopes containing every obstacle of ``world`` grown by ``grow`` [m].

    Trees: prisms over the regular ``sides``-gon whose inscribed circle has
    radius r + grow (so the polygon contains the grown disc), from z = -grow to
    height + grow. Boxes: the box with every half-size increased by grow.
    Order: world.obstacle_names (trees, then boxes).
    """
    angles = 2.0 * math.pi * np.arange(sides) / sides
    normals = np.c_[np.cos(angles), np.sin(angles), np.zeros(sides)]
    up_down = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]])
    out = []
    for t in world.trees:
        b = normals[:, :2] @ np.array([t.x, t.y]) + (t.radius + grow)
        out.append(HPolyhedron(np.vstack([normals, up_down]), np.r_[b, t.height + grow, grow]))
    for box in world.boxes:
        c = np.asarray(box.center, float)
        h = 0.5 * np.asarray(box.size, float) + grow
        out.append(HPolyhedron.MakeBox(c - h, c + h))
    return out


def _interior_seed(p: np.ndarray, lo: np.ndarray, hi: np.ndarray, offset: float) -> np.ndarray:
    # Iris keeps a seed only if it satisfies every face strictly.
    margin = np.minimum(offset, 0.25 * (hi - lo))
    return np.clip(p, lo + margin, hi - margin)


def _grow_regions(
    world, start, goal, raw_path, inflation, config, progress
) -> tuple[list[HPolyhedron], np.ndarray]:
    """Iris regions around start, goal and raw path points; see the module docstring.

    ``progress(done, total, detail)`` is called after each Iris call."""
    lo = np.asarray(world.bounds.min, float)
    hi = np.asarray(world.bounds.max, float)
    domain = HPolyhedron.MakeBox(lo, hi)
    iris_obstacles = obstacle_polytopes(
        world, inflation + config.region_margin, config.polygon_sides
    )
    certify_obstacles = obstacle_polytopes(world, inflation, config.polygon_sides)
    options = IrisOptions()
    options.require_sample_point_is_contained = True
    options.iteration_limit = config.iris_iteration_limit
    options.termination_threshold = config.iris_termination_threshold
    regions: list[HPolyhedron] = []
    seeds: list[np.ndarray] = []

    def grow(point) -> bool:
        seed = _interior_seed(np.asarray(point, float), lo, hi, config.seed_offset)
        region = Iris(iris_obstacles, seed, domain, options)
        kept = region.PointInSet(seed, _CONTAIN_TOL) and not any(
            region.IntersectsWith(o) for o in certify_obstacles
        )
        if kept:
            regions.append(region)
            seeds.append(seed)
        progress(
            len(regions),
            config.max_regions,
            f"regions (gcs.max_regions), seed {_fmt(seed)} {'kept' if kept else 'failed'}",
        )
        return kept

    def holders(p) -> set[int]:
        return {i for i, r in enumerate(regions) if r.PointInSet(p, _CONTAIN_TOL)}

    for name, p in (("start", start), ("goal", goal)):
        if not grow(p) or not regions[-1].PointInSet(p, _CONTAIN_TOL):
            raise NoPathError(f"Iris found no certified region holding the {name} {_fmt(p)}")
    points = np.asarray(raw_path, float)
    failed: set[int | tuple[str, int]] = set()  # raw path points, and ("mid", i) midpoints
    while True:
        held = [holders(p) for p in points]
        uncovered = [i for i, h in enumerate(held) if not h and i not in failed]
        if not uncovered and _connected(_adjacency(regions), holders(start), holders(goal)):
            if config.prune_regions:
                keep = _prune(regions, held, holders(start), holders(goal))
                regions, seeds = [regions[k] for k in keep], [seeds[k] for k in keep]
            return regions, np.array(seeds)
        if len(regions) >= config.max_regions:
            raise NoPathError(
                f"{len(regions)} regions (gcs.max_regions) do not connect start {_fmt(start)} "
                f"and goal {_fmt(goal)}: {len(uncovered)} raw path points are uncovered"
            )
        if uncovered:
            i = uncovered[0]
            if not grow(points[i]):
                failed.add(i)
            continue
        cut = [
            i
            for i in range(len(points) - 1)
            if not held[i] & held[i + 1] and ("mid", i) not in failed
        ]
        if not cut:
            raise NoPathError(
                f"the regions do not connect start {_fmt(start)} and goal "
                f"{_fmt(goal)} and no seed is left to try"
            )
        i = cut[0]
        failed.add(("mid", i))
        grow(0.5 * (points[i] + points[i + 1]))


def _adjacency(regions) -> np.ndarray:
    """(R, R) bool, True where two regions intersect (an LP each)."""
    n = len(regions)
    adj = np.zeros((n, n), dtype=bool)
    for i in range(n):
        for j in range(i + 1, n):
            adj[i, j] = adj[j, i] = regions[i].IntersectsWith(regions[j])
    return adj


def _connected(
    adj: np.ndarray, sources: set[int], targets: set[int], alive: set[int] | None = None
) -> bool:
    """True if the intersection graph (restricted to ``alive``) joins sources to targets."""
    alive = set(range(len(adj))) if alive is None else alive
    seen = {i for i in sources if i in alive}
    stack = list(seen)
    while stack:
        i = stack.pop()
        if i in targets:
            return True
        for j in np.flatnonzero(adj[i]):
            if j in alive and j not in seen:
                seen.add(int(j))
                stack.append(int(j))
    return False


def _prune(regions, held: list[set[int]], sources: set[int], targets: set[int]) -> list[int]:
    """Indices of the regions to keep: dropping the others leaves every covered raw
    point covered and the start still joined to the goal.

    The GCS solve time grows quickly with the number of overlapping regions
    (edges), and the covering loop adds many small regions along obstacles.
    Greedy: the regions holding the fewest raw points are tried first; the
    first two (grown at the start and the goal) are always kept.
    """
    adj = _adjacency(regions)
    alive = set(range(len(regions)))
    count = [sum(k in h for h in held) for k in range(len(regions))]
    for k in sorted(range(2, len(regions)), key=lambda k: count[k]):
        trial = alive - {k}
        if all(not h or h & trial for h in held) and _connected(adj, sources, targets, trial):
            alive = trial
    return sorted(alive)


# ---- Bezier algebra --------------------------------------------------------------


def bezier_to_power(control_points, duration: float) -> np.ndarray:
    """Power-basis coefficients of a Bezier curve in the local time tau = t - t0 [s].

    ``control_points``: (d, n + 1); the curve is B(s) = sum_i P_i C(n, i) s^i
    (1 - s)^(n - i) with s = tau / duration. Expanding (1 - s)^(n - i) gives
    the coefficient of s^k, sum_{i <= k} P_i C(n, i) C(n - i, k - i) (-1)^(k - i),
    divided by duration^k for tau^k. Returns (d, n + 1), column k for tau^k.
    """
    p = np.asarray(control_points, float)
    n = p.shape[1] - 1
    coeffs = np.zeros_like(p)
    for k in range(n + 1):
        for i in range(k + 1):
            coeffs[:, k] += p[:, i] * (
                math.comb(n, i) * math.comb(n - i, k - i) * (-1.0) ** (k - i)
            )
        coeffs[:, k] /= duration**k
    return coeffs


def peak_norm(coeffs: np.ndarray, duration: float) -> float:
    """max over tau in [0, duration] of |c(tau)| for the polynomial vector c.

    ``coeffs``: (d, m) power-basis coefficients (column k for tau^k). |c|^2 is
    a polynomial; its maximum is at an end or at a real root of its derivative
    in the interval (numpy's companion-matrix roots).
    """
    sq = np.zeros(2 * coeffs.shape[1] - 1)
    for row in coeffs:
        sq += np.convolve(row, row)
    poly = np.polynomial.Polynomial(sq)
    candidates = [0.0, duration]
    deriv = poly.deriv()
    if deriv.degree() > 0 and np.any(deriv.coef != 0):
        roots: np.ndarray = deriv.roots()  # real, or complex when some roots are
        for r in roots:
            if abs(r.imag) <= 1e-9 * max(1.0, abs(r.real)) and 0.0 < r.real < duration:
                candidates.append(float(r.real))
    return float(math.sqrt(max(0.0, max(poly(t) for t in candidates))))


def _derivative_coeffs(coeffs: np.ndarray, order: int) -> np.ndarray:
    out = coeffs
    for _ in range(order):
        if out.shape[1] == 1:
            return np.zeros((coeffs.shape[0], 1))
        out = out[:, 1:] * np.arange(1, out.shape[1])
    return out


def _curve_clearance(world: World, segments: list[BezierCurve], samples: int):
    """Rigorous lower bound [m] on the clearance of the Bezier curves from every obstacle.

    Each segment is sampled at ``samples`` + 1 equally spaced s; the polyline's
    clearance is exact (World.path_clearance). The curve stays within
    max|B''(s)| ds^2 / 8 of each chord, and |B''| is at most the largest norm
    of its control points n (n - 1) (P_{i+2} - 2 P_{i+1} + P_i) (convex hull).
    The SDF is 1-Lipschitz, so subtracting that deviation bounds the curve.
    """
    ds = 1.0 / samples
    s = np.linspace(0.0, 1.0, samples + 1)
    best, name = math.inf, None
    for seg in segments:
        p = seg.control_points()
        n = p.shape[1] - 1
        second = n * (n - 1) * (p[:, 2:] - 2.0 * p[:, 1:-1] + p[:, :-2])
        deviation = float(np.max(np.linalg.norm(second, axis=0))) * ds**2 / 8.0
        t = seg.start_time() + s * (seg.end_time() - seg.start_time())
        pts = np.array([seg.value(ti).ravel() for ti in t])
        c = world.path_clearance(pts)
        if c.clearance - deviation < best:
            best, name = c.clearance - deviation, c.obstacle
    return best, name


def _arc_length(position: PiecewisePolynomial, nodes: int = 48) -> float:
    """Arc length [m] by Gauss-Legendre quadrature of |v| on every segment."""
    x, w = np.polynomial.legendre.leggauss(nodes)
    v = position.derivative(1)
    total = 0.0
    for k in range(position.get_number_of_segments()):
        a, b = position.start_time(k), position.end_time(k)
        t = 0.5 * (b - a) * x + 0.5 * (a + b)
        speeds = np.array([np.linalg.norm(v.value(ti)) for ti in t])
        total += 0.5 * (b - a) * float(w @ speeds)
    return total


def _make_solver(name: str):
    cls = SOLVERS[name]
    if cls is None:
        return None
    import pydrake.solvers as solvers

    solver = getattr(solvers, cls)()
    if not (solver.available() and solver.enabled()):
        raise ConfigError(
            f"gcs.solver = {name!r}: {cls} is not available or not enabled "
            f"in this pydrake build (clarabel and scs always are)"
        )
    return solver


# ---- the planner -----------------------------------------------------------------


@contextlib.contextmanager
def _quiet_drake():
    """Drake's GCS logs each rounding step at INFO; a planner reports its own summary."""
    log = logging.getLogger("drake")
    level = log.level
    log.setLevel(max(level, logging.WARNING))
    try:
        yield
    finally:
        log.setLevel(level)


def _solve_gcs(regions, start, goal, max_speed, config, acceleration=None, h_ref=None):
    """One GCS solve; with ``acceleration`` [m/s^2], the tangent bound at ``h_ref`` [s]."""
    gcs = GcsTrajectoryOptimization(3)
    main = gcs.AddRegions(
        regions,
        order=config.order,
        h_min=config.min_segment_duration,
        h_max=config.max_segment_duration,
        name="free",
    )
    source = gcs.AddRegions([Point(start)], order=0, name="start")
    target = gcs.AddRegions([Point(goal)], order=0, name="goal")
    for edges in (gcs.AddEdges(source, main), gcs.AddEdges(main, target)):
        edges.AddZeroDerivativeConstraints(1)  # at rest ...
        edges.AddZeroDerivativeConstraints(2)  # ... and not accelerating
    if config.time_weight > 0:
        gcs.AddTimeCost(config.time_weight)
    if config.path_length_weight > 0:
        gcs.AddPathLengthCost(config.path_length_weight)
    gcs.AddVelocityBounds(-max_speed * np.ones(3), max_speed * np.ones(3))
    for k in range(1, config.continuity_order + 1):
        gcs.AddPathContinuityConstraints(k)
    # One duration for all segments: path continuity is then time continuity.
    h_u, h_v = main.edge_constituent_vertex_durations()
    main.AddEdgeConstraint(h_u == h_v)
    if acceleration is not None:
        # q'' = r''(s) / h^2 and h^2 >= 2 h_ref h - h_ref^2 (the tangent at h_ref):
        # bounding each control point of r'' by acceleration * (2 h_ref h - h_ref^2),
        # linear in (control points, h), bounds |q''_i| <= acceleration exactly.
        x, h = main.vertex_control_points(), main.vertex_duration()
        n = config.order
        bound = acceleration * (2.0 * h_ref * h - h_ref**2)
        for i in range(n - 1):
            for j in range(3):  # scalar symbolic arithmetic (numpy object ops warn)
                second = n * (n - 1) * (x[j, i + 2] - 2.0 * x[j, i + 1] + x[j, i])
                main.AddVertexConstraint(second <= bound)
                main.AddVertexConstraint(-second <= bound)
    options = GraphOfConvexSetsOptions()
    options.convex_relaxation = True
    options.preprocessing = True
    options.max_rounded_paths = config.max_rounded_paths
    options.rounding_seed = config.rounding_seed
    solver = _make_solver(config.solver)
    if solver is not None:
        options.solver = solver
        options.restriction_solver = solver
    with _quiet_drake():
        trajectory, result = gcs.SolvePath(source, target, options)
    if not result.is_success():
        raise NoPathError(
            f"GCS found no trajectory from {_fmt(start)} to {_fmt(goal)} "
            f"through {len(regions)} regions ({result.get_solution_result()})"
        )
    return trajectory, result.get_solver_id().name()


def _bezier_pieces(composite) -> list[tuple[np.ndarray, float]]:
    """(control points, duration [s]) of each segment; the order-0 start and goal
    points (they take ~h_min and hold still) are dropped."""
    pieces = [composite.segment(i) for i in range(composite.get_number_of_segments())]
    return [(b.control_points(), b.end_time() - b.start_time()) for b in pieces if b.order() > 0]


def _time_scale(pieces, speed: float, accel: float) -> float:
    """The uniform time scale alpha that brings peak |v| and |a| within the bounds,
    one of them reached: |v| scales by 1/alpha, |a| by 1/alpha^2."""
    coeffs = [(bezier_to_power(p, h), h) for p, h in pieces]
    v_peak = max(peak_norm(_derivative_coeffs(c, 1), h) for c, h in coeffs)
    a_peak = max(peak_norm(_derivative_coeffs(c, 2), h) for c, h in coeffs)
    return max(v_peak / speed, math.sqrt(a_peak / accel))


def plan_gcs(
    scenario=None,
    *,
    world: World | None = None,
    start=None,
    goal=None,
    planner: PlannerConfig | None = None,
    vehicle_radius: float | None = None,
    max_speed: float | None = None,
    max_acceleration: float | None = None,
    config: GcsConfig | None = None,
    clearance_samples: int = 200,
) -> GcsPlan:
    """Plans a smooth rest-to-rest trajectory from start to goal through free regions.

    Either pass a ``scenario`` (anything with ``world``, ``start``, ``goal``,
    ``planner``, ``trajectory`` and ``vehicle.vehicle_radius``, e.g.
    quad_drake.scenario.Scenario) or the pieces as keywords; keywords override
    the scenario's values.

    Args:
        world, start, goal, vehicle_radius: as for plan_path.
        planner: the grid planner's settings; its safety_margin sets the
            inflation and its grid gives the seed points.
        max_speed, max_acceleration: bounds [m/s, m/s^2]; default
            config.max_speed / max_acceleration, else the scenario's
            trajectory.average_speed / max_acceleration, else 3 and 1.
        config: GcsConfig (default GcsConfig()).
        clearance_samples: chords per segment for the clearance bound.

    Raises:
        ConfigError (a ValueError) for bad input; NoPathError (a ValueError)
        when the regions do not connect start and goal or GCS finds no path.
    """
    t0 = time.perf_counter()
    if scenario is not None:
        world = scenario.world if world is None else world
        start = scenario.start if start is None else start
        goal = scenario.goal if goal is None else goal
        planner = scenario.planner if planner is None else planner
        if vehicle_radius is None:
            vehicle_radius = scenario.vehicle.vehicle_radius
        traj = getattr(scenario, "trajectory", None)
    else:
        traj = None
    if world is None:
        raise ValueError("plan_gcs needs a world (or a scenario)")
    config = (GcsConfig() if config is None else config).validate()
    planner = (PlannerConfig() if planner is None else planner).validate()
    world.validate()
    vehicle_radius = 0.0 if vehicle_radius is None else float(vehicle_radius)
    if not math.isfinite(vehicle_radius) or vehicle_radius < 0:
        raise ConfigError(f"vehicle_radius = {vehicle_radius!r}: must be >= 0 (m)")
    inflation = vehicle_radius + planner.safety_margin
    speed = next(
        v
        for v in (max_speed, config.max_speed, getattr(traj, "average_speed", None), 3.0)
        if v is not None
    )
    accel = next(
        v
        for v in (
            max_acceleration,
            config.max_acceleration,
            getattr(traj, "max_acceleration", None),
            1.0,
        )
        if v is not None
    )
    check_positive("plan_gcs", "max_speed", speed)
    check_positive("plan_gcs", "max_acceleration", accel)
    start = _check_endpoint("start", start, world, inflation)
    goal = _check_endpoint("goal", goal, world, inflation)
    if np.linalg.norm(goal - start) < 1e-9:
        raise ConfigError(f"goal {_fmt(goal)} coincides with start {_fmt(start)}: nothing to plan")

    grid_plan = plan_path(
        world=world, start=start, goal=goal, config=planner, vehicle_radius=vehicle_radius
    )
    t1 = time.perf_counter()
    # Announced at once: GCS takes seconds, and Iris holds the GIL (no delayed report).
    with Step(
        f"GCS regions (Iris) around the {len(grid_plan.raw_path)}-point grid path", announce=True
    ) as step:
        regions, seeds = _grow_regions(
            world, start, goal, grid_plan.raw_path, inflation, config, step.advance
        )
    t2 = time.perf_counter()
    with Step(
        f"GCS solve over {len(regions)} regions (relaxation and rounding)", announce=True
    ) as step:
        composite, solver = _solve_gcs(regions, start, goal, speed, config)
        raw = _bezier_pieces(composite)
        alpha = _time_scale(raw, speed, accel)
        for k in range(config.acceleration_iterations):
            step.advance(
                k + 1,
                config.acceleration_iterations,
                "re-solves with the acceleration bound (gcs.acceleration_iterations)",
            )
            try:
                composite, name = _solve_gcs(
                    regions, start, goal, speed, config, acceleration=accel, h_ref=alpha * raw[0][1]
                )
            except NoPathError:
                break
            candidate = _bezier_pieces(composite)
            scale = _time_scale(candidate, speed, accel)
            if scale * sum(h for _, h in candidate) >= alpha * sum(h for _, h in raw) - 1e-9:
                break
            raw, alpha, solver = candidate, scale, name
    t3 = time.perf_counter()

    segments, matrices, breaks = [], [], [0.0]
    for p, h in raw:
        h_scaled = alpha * h
        segments.append(BezierCurve(breaks[-1], breaks[-1] + h_scaled, p))
        c = bezier_to_power(p, h_scaled)
        matrices.append(np.array([[Polynomial(row)] for row in c], dtype=object))
        breaks.append(breaks[-1] + h_scaled)
    position = PiecewisePolynomial(matrices, breaks)
    durations = [h for _, h in raw]
    final = [bezier_to_power(p, alpha * h) for p, h in raw]
    peak_v = max(peak_norm(_derivative_coeffs(c, 1), alpha * h) for c, h in zip(final, durations))
    peak_a = max(peak_norm(_derivative_coeffs(c, 2), alpha * h) for c, h in zip(final, durations))
    segment_regions = np.array(
        [
            next(
                (
                    j
                    for j, r in enumerate(regions)
                    if np.all(r.A() @ s.control_points() <= r.b()[:, None] + _CONTAIN_TOL)
                ),
                -1,
            )
            for s in segments
        ],
        dtype=int,
    )
    clearance, nearest = _curve_clearance(world, segments, clearance_samples)
    t4 = time.perf_counter()
    return GcsPlan(
        position=position,
        segments=segments,
        segment_regions=segment_regions,
        regions=regions,
        seeds=seeds,
        inflation=inflation,
        region_margin=config.region_margin,
        max_speed=float(speed),
        max_acceleration=float(accel),
        time_scale=float(alpha),
        unscaled_duration=float(sum(h for _, h in raw)),
        peak_speed=peak_v,
        peak_acceleration=peak_a,
        path_length=_arc_length(position),
        clearance=clearance,
        clearance_obstacle=nearest,
        solver=solver,
        seed_path_time_s=t1 - t0,
        region_time_s=t2 - t1,
        solve_time_s=t3 - t2,
        planning_time_s=t4 - t0,
    )

"""plan_gcs: regions, containment, rest conditions, exact polynomials, limits, a flight.

The paper forest is planned once (module fixture, ~10 s on a loaded 2-core
machine). Every check uses the world's own exact distances or an
independent computation written here (de Casteljau evaluation, dense
sampling), never plan_gcs' own figures copied back.
"""

import math

import numpy as np
import pytest
from pydrake.common import RandomGenerator
from pydrake.geometry.optimization import VPolytope
from pydrake.systems.framework import DiagramBuilder

from quad_drake.config import ConfigError
from quad_drake.planning import Bounds, Box, NoPathError, PlannerConfig, Tree, World
from quad_drake.planning.gcs import (
    GcsConfig,
    bezier_to_power,
    obstacle_polytopes,
    peak_norm,
    plan_gcs,
)
from quad_drake.scenario import bundled_scenario_path, load_scenario
from quad_drake.simulation import add_tracking_loop, simulate, with_hold


@pytest.fixture(scope="module")
def scenario():
    return load_scenario(bundled_scenario_path())


@pytest.fixture(scope="module")
def plan(scenario):
    return plan_gcs(scenario)


@pytest.fixture(scope="module")
def small():
    """A small world with trees and a box, planned at a coarse grid (fast)."""
    world = World(
        bounds=Bounds(min=[0.0, 0.0, 0.0], max=[10.0, 8.0, 5.0]),
        trees=[
            Tree(x=3.0, y=3.0, radius=0.4, height=10.0),
            Tree(x=6.0, y=5.0, radius=0.3, height=3.0),
        ],
        boxes=[Box(center=[5.0, 2.0, 1.5], size=[1.0, 3.0, 3.0])],
    )
    kwargs = dict(
        world=world,
        start=[0.5, 0.5, 0.0],
        goal=[9.0, 7.0, 2.0],
        planner=PlannerConfig(resolution=0.25, safety_margin=0.1),
        vehicle_radius=0.3,
        max_speed=2.0,
        max_acceleration=1.5,
    )
    return kwargs, plan_gcs(**kwargs)


def _de_casteljau(points: np.ndarray, s: float) -> np.ndarray:
    p = points.copy()
    while p.shape[1] > 1:
        p = (1.0 - s) * p[:, :-1] + s * p[:, 1:]
    return p[:, 0]


def _region_samples(region, rng: np.random.Generator, per_facet: int, interior: int):
    """Vertices, random points on every facet and hit-and-run interior points."""
    vertices = VPolytope(region).vertices().T
    A, b = region.A(), region.b()
    pts = [vertices]
    for i in range(len(b)):
        on = vertices[np.abs(vertices @ A[i] - b[i]) <= 1e-7 * max(1.0, abs(b[i]))]
        if len(on) == 0:
            continue
        w = rng.dirichlet(np.ones(len(on)), size=per_facet)
        pts.append(w @ on)
        # Facet edges too: pairs of the facet's vertices.
        if len(on) >= 2:
            i0, i1 = rng.integers(len(on), size=(2, per_facet))
            u = rng.random((per_facet, 1))
            pts.append(u * on[i0] + (1 - u) * on[i1])
    generator = RandomGenerator(int(rng.integers(1 << 30)))
    x = region.ChebyshevCenter()
    for _ in range(interior):
        x = region.UniformSample(generator, x)
        pts.append(x[None])
    return np.vstack(pts)


# ---- regions ---------------------------------------------------------------------


def test_obstacle_polytopes_contain_the_inflated_obstacles():
    """Points just inside the inflated surface lie in the polytope (circumscribed)."""
    world = World(
        trees=[Tree(x=1.0, y=2.0, radius=0.5, height=4.0)],
        boxes=[Box(center=[5.0, 5.0, 1.0], size=[2.0, 1.0, 2.0])],
    )
    grow = 0.3
    tree_poly, box_poly = obstacle_polytopes(world, grow, sides=8)
    rng = np.random.default_rng(1)
    # Points at distance < grow from the trunk: every one must be in the prism.
    angle = rng.uniform(0, 2 * np.pi, 2000)
    rho = rng.uniform(0, 0.5 + grow * 0.999, 2000)
    z = rng.uniform(-grow * 0.999, 4.0 + grow * 0.999, 2000)
    pts = np.c_[1.0 + rho * np.cos(angle), 2.0 + rho * np.sin(angle), z]
    near = world.point_clearances(pts)[:, 0] < grow
    assert all(tree_poly.PointInSet(p) for p in pts[near])
    # The polygon is circumscribed: its vertices are at (r + grow) / cos(pi / 8).
    vertices = VPolytope(tree_poly).vertices().T
    radial = np.hypot(vertices[:, 0] - 1.0, vertices[:, 1] - 2.0)
    np.testing.assert_allclose(radial, 0.8 / math.cos(math.pi / 8), rtol=1e-9)
    box_pts = np.array([5.0, 5.0, 1.0]) + rng.uniform(-1, 1, (2000, 3)) * np.array([1.3, 0.8, 1.3])
    near = world.point_clearances(box_pts)[:, 1] < grow
    assert all(box_poly.PointInSet(p) for p in box_pts[near])


@pytest.mark.slow
def test_paper_forest_regions_are_collision_free(plan, scenario):
    """Vertices, facets, edges and interior of every region keep the inflation."""
    rng = np.random.default_rng(7)
    world = scenario.world
    lo, hi = np.asarray(world.bounds.min), np.asarray(world.bounds.max)
    worst = math.inf
    for k, region in enumerate(plan.regions):
        pts = _region_samples(region, rng, per_facet=150, interior=300)
        clearance = world.point_clearance(pts)
        worst = min(worst, float(clearance.min()))
        assert clearance.min() >= plan.inflation, (
            f"region {k}: a sample is {clearance.min():.6f} m from an obstacle, "
            f"expected >= inflation {plan.inflation} m"
        )
        assert np.all(pts >= lo - 1e-9) and np.all(pts <= hi + 1e-9), f"region {k} leaves the map"
    assert worst < plan.inflation + 0.1, (
        f"no region comes near an obstacle (closest {worst:.3f} m): the regions are suspiciously "
        f"small"
    )


def test_small_world_regions_are_collision_free(small):
    kwargs, plan = small
    rng = np.random.default_rng(3)
    for k, region in enumerate(plan.regions):
        pts = _region_samples(region, rng, per_facet=200, interior=300)
        assert kwargs["world"].point_clearance(pts).min() >= plan.inflation, f"region {k}"


# ---- trajectory ------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("which", ["paper", "small"])
def test_trajectory_stays_in_its_regions(plan, small, which):
    """All control points of each segment in its region (convex hull), plus dense samples."""
    p = plan if which == "paper" else small[1]
    assert len(p.segments) == len(p.segment_regions)
    for k, (seg, j) in enumerate(zip(p.segments, p.segment_regions)):
        assert j >= 0, f"segment {k} has no region holding all its control points"
        A, b = p.regions[j].A(), p.regions[j].b()
        cp = seg.control_points()
        assert np.max(A @ cp - b[:, None]) <= 1e-6, (
            f"segment {k}: a control point leaves region {j}"
        )
        t = np.linspace(seg.start_time(), seg.end_time(), 200)
        x = np.hstack([p.position.value(ti) for ti in t])
        assert np.max(A @ x - b[:, None]) <= 1e-6, f"segment {k}: a sample leaves region {j}"


@pytest.mark.slow
@pytest.mark.parametrize("which", ["paper", "small"])
def test_start_goal_rest_and_continuity(plan, small, scenario, which):
    p = plan if which == "paper" else small[1]
    start, goal = (
        (scenario.start, scenario.goal)
        if which == "paper"
        else (small[0]["start"], small[0]["goal"])
    )
    q, v, a = p.position, p.position.derivative(1), p.position.derivative(2)
    t0, t1 = q.start_time(), q.end_time()
    assert t0 == 0.0 and p.total_duration == pytest.approx(t1)
    np.testing.assert_allclose(q.value(t0).ravel(), start, atol=1e-6)
    np.testing.assert_allclose(q.value(t1).ravel(), goal, atol=1e-6)
    for t in (t0, t1):
        assert np.linalg.norm(v.value(t)) < 1e-6, f"velocity at t = {t}: {v.value(t).ravel()}"
        assert np.linalg.norm(a.value(t)) < 1e-6, f"acceleration at t = {t}: {a.value(t).ravel()}"
    # C2 in time: left and right limits agree at every interior break.
    for k in range(1, q.get_number_of_segments()):
        tb = q.start_time(k)
        for d, name, scale in (
            (q, "position", 1.0),
            (v, "velocity", p.max_speed),
            (a, "acceleration", p.max_acceleration),
        ):
            left = d.value(tb - 1e-12 * max(1.0, tb)).ravel()
            right = d.value(tb).ravel()
            assert np.linalg.norm(left - right) < 1e-6 * scale + 1e-9, (
                f"{name} jumps by {np.linalg.norm(left - right):.3g} at break {k} (t = {tb})"
            )
    np.testing.assert_allclose(p.breaks, q.get_segment_times())
    np.testing.assert_allclose(p.waypoints[0], start, atol=1e-6)
    np.testing.assert_allclose(p.waypoints[-1], goal, atol=1e-6)


@pytest.mark.slow
def test_power_basis_is_the_bezier_curve(plan):
    """The PiecewisePolynomial equals de Casteljau's evaluation of each segment to 1e-9 m."""
    worst = 0.0
    for seg in plan.segments:
        h = seg.end_time() - seg.start_time()
        for s in np.linspace(0.0, 1.0, 41):
            expected = _de_casteljau(seg.control_points(), s)
            got = plan.position.value(seg.start_time() + s * h).ravel()
            worst = max(worst, float(np.linalg.norm(got - expected)))
    assert worst < 1e-9, f"power basis differs from the Bezier curve by {worst:.3g} m"


def test_bezier_to_power_random_curves():
    rng = np.random.default_rng(11)
    for order in (1, 3, 5, 7):
        points = rng.normal(size=(3, order + 1)) * 10
        h = rng.uniform(0.3, 5.0)
        c = bezier_to_power(points, h)
        for s in rng.random(20):
            tau = s * h
            value = c @ tau ** np.arange(order + 1)
            np.testing.assert_allclose(value, _de_casteljau(points, s), atol=1e-9)
        # Derivative at s = 0: order (P1 - P0) / h.
        np.testing.assert_allclose(
            c[:, 1], order * (points[:, 1] - points[:, 0]) / h, rtol=1e-12, atol=1e-12
        )


def test_peak_norm_matches_dense_sampling():
    rng = np.random.default_rng(5)
    for _ in range(5):
        c = rng.normal(size=(3, 5))
        t = np.linspace(0.0, 2.0, 200001)
        dense = np.max(np.linalg.norm(c @ np.vstack([t**k for k in range(5)]), axis=0))
        assert peak_norm(c, 2.0) == pytest.approx(dense, rel=1e-8)


@pytest.mark.slow
@pytest.mark.parametrize("which", ["paper", "small"])
def test_speed_and_acceleration_limits(plan, small, which):
    """Dense sampling: |v| <= max_speed and |a| <= max_acceleration; one of them is reached."""
    p = plan if which == "paper" else small[1]
    t = np.linspace(0.0, p.total_duration, 20001)
    v = np.array([np.linalg.norm(p.position.EvalDerivative(ti, 1)) for ti in t])
    a = np.array([np.linalg.norm(p.position.EvalDerivative(ti, 2)) for ti in t])
    assert v.max() <= p.max_speed * (1 + 1e-9), f"peak speed {v.max()} > {p.max_speed}"
    assert a.max() <= p.max_acceleration * (1 + 1e-9), f"peak |a| {a.max()} > {p.max_acceleration}"
    assert v.max() == pytest.approx(p.peak_speed, rel=1e-3)
    assert a.max() == pytest.approx(p.peak_acceleration, rel=1e-3)
    # The uniform scaling is the tightest one: a limit is reached.
    assert max(v.max() / p.max_speed, a.max() / p.max_acceleration) > 0.999


@pytest.mark.slow
def test_clearance_and_length(plan, scenario):
    world = scenario.world
    t = np.linspace(0.0, plan.total_duration, 20001)
    x = np.hstack([plan.position.value(ti) for ti in t]).T
    sampled = world.point_clearance(x).min()
    assert plan.clearance <= sampled + 1e-12, "the clearance bound exceeds a sampled clearance"
    assert plan.clearance >= plan.inflation, (
        f"trajectory clearance {plan.clearance:.4f} m < inflation {plan.inflation} m"
    )
    assert sampled - plan.clearance < 1e-3, "the clearance bound is loose by more than 1 mm"
    polyline = float(np.sum(np.linalg.norm(np.diff(x, axis=0), axis=1)))
    assert plan.path_length == pytest.approx(polyline, rel=1e-6)
    assert plan.path_length >= np.linalg.norm(np.subtract(scenario.goal, scenario.start))
    d = plan.to_dict()
    assert d["num_regions"] == len(plan.regions) and d["solver"] == plan.solver
    assert d["planning_time_s"] >= d["region_time_s"] + d["solve_time_s"]


# ---- errors ----------------------------------------------------------------------


@pytest.mark.parametrize(
    "field, value",
    [
        ("order", 2),
        ("order", 4.0),
        ("continuity_order", 0),
        ("continuity_order", 5),
        ("max_speed", -1.0),
        ("max_acceleration", 0.0),
        ("time_weight", -1.0),
        ("min_segment_duration", 0.0),
        ("max_segment_duration", 1e-4),
        ("polygon_sides", 2),
        ("region_margin", 0.0),
        ("seed_offset", float("nan")),
        ("max_regions", 1),
        ("max_rounded_paths", 0),
        ("acceleration_iterations", -1),
        ("prune_regions", 1),
        ("solver", "cplex"),
    ],
)
def test_config_validation_names_the_field(field, value):
    config = GcsConfig(**{field: value})
    with pytest.raises(ConfigError, match=rf"gcs\.{field}"):
        config.validate()


def test_zero_costs_rejected():
    with pytest.raises(ConfigError, match="time_weight"):
        GcsConfig(time_weight=0.0, path_length_weight=0.0).validate()


def test_bad_endpoints_and_no_path(small):
    kwargs, _ = small
    with pytest.raises(ConfigError, match="start"):
        plan_gcs(**{**kwargs, "start": [3.0, 3.0, 1.0]})  # inside the trunk
    with pytest.raises(ConfigError, match="goal"):
        plan_gcs(**{**kwargs, "goal": [11.0, 7.0, 2.0]})  # outside the map
    walled = World(
        bounds=kwargs["world"].bounds, boxes=[Box(center=[5.0, 4.0, 2.5], size=[0.5, 8.0, 5.0])]
    )
    with pytest.raises(NoPathError):
        plan_gcs(**{**kwargs, "world": walled})


# ---- flight ----------------------------------------------------------------------


@pytest.mark.slow
def test_flight_through_the_paper_forest(plan, scenario):
    """The fused loop flies the GCS trajectory without touching a tree."""
    builder = DiagramBuilder()
    loop = add_tracking_loop(
        builder,
        trajectory=with_hold(plan.position, 2.0),
        backend="fused",
        gains=scenario.controller,
        params=scenario.vehicle,
    )
    diagram = builder.Build()
    x0 = np.zeros(12)
    x0[:3] = scenario.start
    logs, _ = simulate(
        diagram,
        loop,
        duration=plan.total_duration + 2.0,
        initial_state=x0,
        config=scenario.simulator,
    )
    flown = logs.state[:3].T
    centre = scenario.world.path_clearance(flown).clearance
    error = float(logs.position_error.max())
    radius = scenario.vehicle.vehicle_radius
    print(
        f"flown centre clearance {centre:.4f} m (inflation {plan.inflation:.3f} m, vehicle "
        f"radius {radius:.3f} m), max tracking error {error:.5f} m"
    )
    assert centre > radius, (
        f"the vehicle sphere touches an obstacle: centre clearance "
        f"{centre:.4f} m <= vehicle radius {radius} m"
    )
    assert np.linalg.norm(flown[-1] - scenario.goal) < 0.01


def test_acceleration_bound_iterations_shorten_the_flight(small):
    """The linear acceleration bound only ever keeps a shorter scaled flight."""
    kwargs, plan = small
    plain = plan_gcs(**kwargs, config=GcsConfig(acceleration_iterations=0))
    assert plan.total_duration <= plain.total_duration + 1e-9
    t = np.linspace(0.0, plain.total_duration, 5001)
    a = max(np.linalg.norm(plain.position.EvalDerivative(ti, 2)) for ti in t)
    assert a <= plain.max_acceleration * (1 + 1e-9)
    print(f"small world flight {plain.total_duration:.3f} s -> {plan.total_duration:.3f} s")

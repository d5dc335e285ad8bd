"""GCS regions: the certificate refuses what Iris gets wrong, pruning keeps start joined to goal.

Intersections are decided here by a linear program of our own (scipy): the
largest ball that fits in both polytopes, with a signed radius, so that a
positive radius means the two overlap by more than the solver's tolerance.
"""

import math

import numpy as np
import pytest
from pydrake.geometry.optimization import HPolyhedron, Iris, IrisOptions
from scipy.optimize import linprog

from quad_drake.planning import Bounds, NoPathError, PlannerConfig, Tree, World
from quad_drake.planning.gcs import GcsConfig, _prune, obstacle_polytopes, plan_gcs


def overlap_depth(p: HPolyhedron, q: HPolyhedron) -> float:
    """Signed radius [m] of the largest ball in both p and q (< 0: they are apart)."""
    A, b = np.vstack([p.A(), q.A()]), np.concatenate([p.b(), q.b()])
    norms = np.linalg.norm(A, axis=1)
    # max r s.t. A x + r |a_i| <= b, r bounded below so that the LP is never infeasible.
    res = linprog(
        c=np.r_[np.zeros(A.shape[1]), -1.0],
        A_ub=np.c_[A, norms],
        b_ub=b,
        bounds=[(None, None)] * A.shape[1] + [(-100.0, 100.0)],
        method="highs",
    )
    assert res.status == 0, res.message
    return float(res.x[-1])


# One trunk (radius 0.3 m, inflation 0.3 + 0.1 m); the start 0.2 mm beyond the
# inflated trunk, towards a corner of its 32-gon prism. It is a valid start, but
# it lies inside the prism Iris is given (inflation + region_margin = 1 mm more).
WORLD = World(
    bounds=Bounds(min=[0.0, 0.0, 0.0], max=[6.0, 4.0, 3.0]),
    trees=[Tree(x=3.0, y=2.0, radius=0.3, height=10.0)],
)
INFLATION = 0.4
ANGLE = math.pi - math.pi / 32  # measured from +x about the trunk: a corner of the 32-gon
START = [3.0 + 0.7002 * math.cos(ANGLE), 2.0 + 0.7002 * math.sin(ANGLE), 1.0]


def test_a_region_iris_grows_into_the_inflated_trunk_is_refused():
    config = GcsConfig()
    assert WORLD.point_clearance(np.array([START]))[0] == pytest.approx(INFLATION + 2e-4)
    # The premise: Iris (Drake's, called here as plan_gcs calls it) grows a region
    # around this start that holds it and yet overlaps the inflated trunk.
    domain = HPolyhedron.MakeBox(WORLD.bounds.min, WORLD.bounds.max)
    options = IrisOptions()
    options.require_sample_point_is_contained = True
    options.iteration_limit = config.iris_iteration_limit
    options.termination_threshold = config.iris_termination_threshold
    trunk = obstacle_polytopes(WORLD, INFLATION, config.polygon_sides)[0]
    region = Iris(
        obstacle_polytopes(WORLD, INFLATION + config.region_margin, config.polygon_sides),
        np.array(START),
        domain,
        options,
    )
    assert region.PointInSet(START, 1e-6) and overlap_depth(region, trunk) > 1e-3
    # So no certified region holds the start: either the planner says so, or every
    # region it returns keeps clear of the inflated trunk.
    try:
        plan = plan_gcs(
            world=WORLD,
            start=START,
            goal=[5.5, 2.0, 1.0],
            planner=PlannerConfig(resolution=0.25, safety_margin=0.1),
            vehicle_radius=0.3,
            max_speed=2.0,
            max_acceleration=1.5,
            config=config,
        )
    except NoPathError as e:
        assert "certified region holding the start" in str(e)
    else:
        assert all(overlap_depth(r, trunk) <= 1e-6 for r in plan.regions)


def box(x0, x1):
    """The box [x0, x1] x [0, 1] x [0, 1] [m]."""
    return HPolyhedron.MakeBox([x0, 0.0, 0.0], [x1, 1.0, 1.0])


def joined(regions, keep, sources, targets) -> bool:
    """Whether the overlap graph of ``regions[keep]`` joins a source to a target."""
    keep = list(keep)
    reached = {k for k in keep if k in sources}
    frontier = list(reached)
    while frontier:
        i = frontier.pop()
        for j in keep:
            if j not in reached and overlap_depth(regions[i], regions[j]) > 1e-6:
                reached.add(j)
                frontier.append(j)
    return bool(reached & set(targets))


def test_pruning_keeps_the_region_that_joins_start_and_goal():
    # Along x: start region [0, 1], goal region [3, 4]; region 2 [0.8, 3.2] is the
    # only bridge between them, region 3 [1.5, 2.5] overlaps only the bridge. The
    # raw path points x = 0.5, 2, 3.5 are covered without the bridge (x = 2 by
    # region 3), so coverage alone could drop it; the connection cannot.
    regions = [box(0.0, 1.0), box(3.0, 4.0), box(0.8, 3.2), box(1.5, 2.5)]
    points = [[0.5, 0.5, 0.5], [2.0, 0.5, 0.5], [3.5, 0.5, 0.5]]
    held = [{k for k, r in enumerate(regions) if r.PointInSet(p)} for p in points]
    assert held == [{0}, {2, 3}, {1}]
    assert joined(regions, range(4), {0}, {1}) and not joined(regions, [0, 1, 3], {0}, {1})
    keep = _prune(regions, held, {0}, {1})
    assert joined(regions, keep, {0}, {1})
    assert all(h & set(keep) for h in held)  # every raw point still covered
    assert keep == [0, 1, 2]  # region 3 is needed by neither

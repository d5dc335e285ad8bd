"""World geometry: exact signed distances of points and segments to trees and boxes.

References are independent: closest-point constructions written here, closed
forms for special cases, and a dense scan with repeated zooms for random
segments.
"""

import math
import warnings

import numpy as np
import pytest

from quad_drake.config import ConfigError
from quad_drake.planning import Bounds, Box, Tree, World

# ---- independent reference distances (closest point of the solid) ------------


def ref_tree_distance(p, tree):
    """Signed distance via the closest point of the solid cylinder."""
    x, y, z = p
    dx, dy = x - tree.x, y - tree.y
    rho = math.hypot(dx, dy)
    inside = rho <= tree.radius and 0.0 <= z <= tree.height
    if inside:
        return -min(tree.radius - rho, z, tree.height - z)
    scale = min(1.0, tree.radius / rho) if rho > 0 else 0.0
    q = (tree.x + dx * scale, tree.y + dy * scale, min(max(z, 0.0), tree.height))
    return math.dist(p, q)


def ref_box_distance(p, box):
    lo = [c - s / 2 for c, s in zip(box.center, box.size)]
    hi = [c + s / 2 for c, s in zip(box.center, box.size)]
    if all(l <= v <= h for v, l, h in zip(p, lo, hi)):
        return -min(min(v - l, h - v) for v, l, h in zip(p, lo, hi))
    q = [min(max(v, l), h) for v, l, h in zip(p, lo, hi)]
    return math.dist(p, q)


def ref_point(world, p):
    return min(
        [ref_tree_distance(p, t) for t in world.trees]
        + [ref_box_distance(p, b) for b in world.boxes]
    )


def ref_segment(world, a, b, samples=401, zooms=14, zoom_samples=41):
    """Minimum of the reference SDF along a-b by a dense scan and repeated zooms.

    The SDF of a convex solid is convex (unimodal) along a segment, so the
    minimum stays within one sample spacing of the best sample; each zoom
    resamples that bracket (20x narrower), down to ~1e-18 of the length.
    """
    a, b = np.asarray(a, float), np.asarray(b, float)

    def f(t):
        return ref_point(world, a + t * (b - a))

    lo, hi, n, best = 0.0, 1.0, samples, math.inf
    for _ in range(zooms + 1):
        ts = np.linspace(lo, hi, n)
        values = [f(t) for t in ts]
        i = int(np.argmin(values))
        best = min(best, values[i])
        lo, hi, n = ts[max(i - 1, 0)], ts[min(i + 1, n - 1)], zoom_samples
    return best


def random_world(rng, n_trees=6, n_boxes=3):
    trees = [
        Tree(
            x=float(rng.uniform(0, 10)),
            y=float(rng.uniform(0, 10)),
            radius=float(rng.uniform(0.2, 1.0)),
            height=float(rng.uniform(2, 8)),
        )
        for _ in range(n_trees)
    ]
    boxes = [
        Box(
            center=rng.uniform([0, 0, 0.5], [10, 10, 5]).tolist(),
            size=rng.uniform(0.5, 3.0, 3).tolist(),
        )
        for _ in range(n_boxes)
    ]
    return World(bounds=Bounds([-1, -1, 0], [11, 11, 10]), trees=trees, boxes=boxes).validate()


# ---- point distances ------------------------------------------------------------


def test_tree_point_distance_closed_forms():
    w = World(trees=[Tree(x=2.0, y=3.0, radius=0.5, height=4.0)]).validate()
    cases = {  # point: expected signed distance [m]
        (4.0, 3.0, 2.0): 1.5,  # beside the trunk: radial distance minus radius
        (2.0, 3.0, 6.0): 2.0,  # straight above the top
        (2.0 + 0.5 + 3.0, 3.0, 4.0 + 4.0): 5.0,  # off the top rim: 3-4-5 triangle
        (2.0, 3.0, 2.0): -0.5,  # on the axis mid-height: depth = radius
        (2.2, 3.0, 3.9): -0.1,  # just below the top face
        (2.0, 3.5, 1.0): 0.0,  # on the side surface
    }
    for p, expected in cases.items():
        assert w.point_clearance(p) == pytest.approx(expected, abs=1e-12), (
            f"tree point {p}: expected signed distance {expected} m"
        )


def test_box_point_distance_closed_forms():
    w = World(boxes=[Box(center=[0.0, 0.0, 1.0], size=[2.0, 4.0, 2.0])]).validate()
    cases = {
        (3.0, 0.0, 1.0): 2.0,  # face
        (2.0, 3.0, 1.0): math.sqrt(2.0),  # edge (1 m past x and y faces)
        (2.0, 3.0, 3.0): math.sqrt(3.0),  # corner
        (0.0, 0.0, 1.0): -1.0,  # centre: nearest faces at x = +-1 and z = 0, 2
        (0.5, 1.8, 1.0): -0.2,  # near the y face
    }
    for p, expected in cases.items():
        assert w.point_clearance(p) == pytest.approx(expected, abs=1e-12), (
            f"box point {p}: expected signed distance {expected} m"
        )


def test_point_clearance_matches_reference_on_random_points():
    rng = np.random.default_rng(1)
    w = random_world(rng)
    points = rng.uniform([-1, -1, 0], [11, 11, 9], (300, 3))
    got = w.point_clearance(points)
    expected = np.array([ref_point(w, p) for p in points])
    np.testing.assert_allclose(
        got, expected, atol=1e-12, err_msg="vectorised SDF differs from the closest-point reference"
    )
    assert w.point_clearance(points[0]) == pytest.approx(expected[0], abs=1e-12)


# ---- segment distances ------------------------------------------------------------


def test_segment_clearance_closed_forms():
    w = World(
        trees=[Tree(x=0.0, y=0.0, radius=1.0, height=5.0)],
        boxes=[Box(center=[10.0, 0.0, 1.0], size=[2.0, 2.0, 2.0])],
    ).validate()
    # Horizontal segment passing the trunk at 3 m from its axis: 3 - 1 = 2 m.
    assert w.segment_clearance([-4, 3, 2], [4, 3, 2]) == pytest.approx(2.0, abs=1e-12)
    # Segment over the trunk top at height 7: 2 m.
    assert w.segment_clearance([-3, 0, 7], [3, 0, 7]) == pytest.approx(2.0, abs=1e-12)
    # Segment through the trunk axis at mid-height: penetrates by the radius.
    assert w.segment_clearance([-3, 0, 2.5], [3, 0, 2.5]) == pytest.approx(-1.0, abs=1e-12)
    # Segment (13-2t, 0, 2+2t) past the box's top edge (x = 11, z = 2): its
    # distance sqrt((2-2t)^2 + (2t)^2) is smallest at t = 1/2: sqrt(2) m.
    d = w.segment_clearance([13.0, 0.0, 2.0], [11.0, 0.0, 4.0])
    assert d == pytest.approx(math.sqrt(2.0), abs=1e-12), (
        "segment (13,0,2)-(11,0,4): closest to the box edge (11, 0, 2), expected sqrt(2) m"
    )
    # Zero-length segment = point clearance.
    assert w.segment_clearance([0, 4, 1], [0, 4, 1]) == pytest.approx(3.0, abs=1e-12)


def test_segment_clearance_matches_independent_minimisation():
    rng = np.random.default_rng(7)
    w = random_world(rng)
    worst = 0.0
    for _ in range(40):
        a = rng.uniform([-1, -1, 0], [11, 11, 9])
        b = rng.uniform([-1, -1, 0], [11, 11, 9])
        got = w.segment_clearance(a, b)
        expected = ref_segment(w, a, b)
        worst = max(worst, abs(got - expected))
        # The reference is an upper bound on the true minimum (it evaluates
        # real points); the exact value may only be below it by rounding.
        assert got <= expected + 1e-12, f"segment {a}->{b}: {got} above reference {expected}"
        assert got == pytest.approx(expected, abs=1e-12), (
            f"segment {a}->{b}: clearance {got} m, independent minimisation {expected} m"
        )
    assert worst < 1e-12


def test_segments_clear_is_the_exact_threshold_test():
    rng = np.random.default_rng(3)
    w = random_world(rng)
    a = rng.uniform([-1, -1, 0], [11, 11, 9], (400, 3))
    b = a + rng.normal(0, 3, (400, 3))
    values, _ = w.segment_clearances(a, b)
    for threshold in (0.0, 0.3, 0.8):
        clear = w.segments_clear(a, b, threshold)
        np.testing.assert_array_equal(
            clear, values >= threshold, err_msg=f"threshold {threshold} m decision differs"
        )


def test_path_clearance_finds_the_global_minimum_segment_and_obstacle():
    rng = np.random.default_rng(5)
    w = random_world(rng)
    path = np.cumsum(rng.normal(0, 0.7, (60, 3)), axis=0) + [5, 5, 4]
    got = w.path_clearance(path)
    per_segment = [ref_segment(w, path[i], path[i + 1], samples=101) for i in range(len(path) - 1)]
    i = int(np.argmin(per_segment))
    assert got.clearance == pytest.approx(per_segment[i], abs=1e-12)
    assert got.segment_index == i, f"expected the minimum on segment {i}"
    names = w.obstacle_names
    p_near = path[i]
    # The named obstacle must realise the minimum clearance on that segment.
    single = World(
        trees=[t for k, t in enumerate(w.trees) if names[k] == got.obstacle],
        boxes=[b for k, b in enumerate(w.boxes) if names[len(w.trees) + k] == got.obstacle],
    ).validate()
    assert single.segment_clearance(p_near, path[i + 1]) == pytest.approx(got.clearance, abs=1e-12)
    clearance, index, obstacle = got  # unpacks as a triple
    assert (clearance, index, obstacle) == tuple(got)


def test_path_clearance_on_ten_thousand_segments_is_within_the_lipschitz_bounds():
    """On 10^4 short segments (the obstacle pruning's case; its timing: benchmarks/
    bench_clearance.py) the clearance lies between the vertices' minimum and that minimum
    less half the longest segment: the signed distance is 1-Lipschitz, and every point of a
    segment is within half its length of a vertex."""
    rng = np.random.default_rng(11)
    w = random_world(rng, n_trees=35, n_boxes=2)
    t = np.linspace(0, 1, 10_001)[:, None]
    path = np.array([-0.5, -0.5, 0.5]) + t * np.array([11.0, 11.0, 8.0])
    path += 0.05 * np.sin(40 * t)
    result = w.path_clearance(path)
    vertices = float(np.min(w.point_clearance(path)))
    half_segment = 0.5 * float(np.max(np.linalg.norm(np.diff(path, axis=0), axis=1)))
    assert vertices - half_segment <= result.clearance <= vertices + 1e-15


def test_no_obstacles_gives_infinite_clearance():
    w = World().validate()
    assert w.point_clearance([0, 0, 0]) == math.inf
    assert w.segment_clearance([0, 0, 0], [1, 1, 1]) == math.inf
    assert w.path_clearance([[0, 0, 0], [1, 1, 1]]) == (math.inf, -1, None)


@pytest.mark.parametrize(
    "world, field",
    [
        (World(trees=[Tree(radius=-0.1)]), "world.trees[0].radius"),
        (World(trees=[Tree(), Tree(height=0.0)]), "world.trees[1].height"),
        (World(boxes=[Box(size=[1.0, 0.0, 1.0])]), "world.boxes[0].size[1]"),
        (World(boxes=[Box(center=[0.0, 0.0])]), "world.boxes[0].center"),
        (World(bounds=Bounds(min=[0, 0, 5], max=[1, 1, 5])), "world.bounds"),
        (World(trees=[Tree(x=float("nan"))]), "world.trees[0].x"),
    ],
)
def test_validate_names_the_bad_field(world, field):
    with pytest.raises(ConfigError, match=field.replace("[", r"\[").replace("]", r"\]")):
        world.validate()


# ---- bounds, input checks, query shapes -------------------------------------------


def test_bounds_contain_their_faces_and_corners_within_the_slack():
    b = Bounds(min=[-2.0, -1.0, 0.0], max=[3.0, 4.0, 5.0])
    for p in ([-2, -1, 0], [3, 4, 5], [3, -1, 2.5], [0.5, 4, 0], [-2 - 5e-10, 4 + 5e-10, 5]):
        assert b.contains(p), f"{p} is on the closed box (or within its 1e-9 m slack)"
    for axis in range(3):
        for side, sign in ((b.min, -1.0), (b.max, 1.0)):
            p = [0.5, 1.5, 2.5]
            p[axis] = side[axis] + sign * 2e-9
            assert not b.contains(p), f"{p}: 2e-9 m beyond axis {axis}"
            assert b.contains(p, tol=3e-9)
    assert b.contains([3, 4, 5], tol=0.0) and not b.contains([3 + 1e-12, 4, 5], tol=0.0)
    assert b.contains([-2, -1, 0], tol=0.0) and not b.contains([-2, -1, -1e-12], tol=0.0)
    assert type(b.contains([0, 0, 0])) is bool


def test_bad_points_are_named_in_the_error():
    w = World(trees=[Tree()]).validate()
    cases = [
        (
            lambda: w.point_clearance([1.0, 2.0]),
            "p: expected 3 coordinates per point, got shape (2,)",
        ),
        (
            lambda: w.point_clearances([[1.0, 2.0, math.inf]]),
            "points: coordinates must be finite, got [[1.0, 2.0, inf]]",
        ),
        (
            lambda: w.nearest_obstacle([0.0, 0.0, 0.0, 0.0]),
            "p: expected 3 coordinates per point, got shape (4,)",
        ),
        (
            lambda: w.segment_clearance([0, 0, 0], [0, 0]),
            "p1: expected 3 coordinates per point, got shape (2,)",
        ),
        (
            lambda: w.segment_clearance([0, 0, math.nan], [0, 0, 0]),
            "p0: coordinates must be finite, got [0.0, 0.0, nan]",
        ),
        (
            lambda: w.segment_clearances([[0, 0]], [[0, 0, 0]]),
            "p0: expected 3 coordinates per point, got shape (1, 2)",
        ),
        (
            lambda: w.segment_clearances([[0, 0, 0]], [[0, 0]]),
            "p1: expected 3 coordinates per point, got shape (1, 2)",
        ),
        (
            lambda: w.segment_clearances([[0, 0, 0]], [[0, 0, 0], [1, 1, 1]]),
            "p0 and p1 must have the same shape, got (1, 3) and (2, 3)",
        ),
        (
            lambda: w.segments_clear([[0, 0]], [[0, 0, 0]], 0.1),
            "p0: expected 3 coordinates per point, got shape (1, 2)",
        ),
        (
            lambda: w.segments_clear([[0, 0, 0]], [[0, math.inf, 0]], 0.1),
            "p1: coordinates must be finite, got [[0.0, inf, 0.0]]",
        ),
        (
            lambda: w.segments_clear([[0, 0, 0]] * 3, [[0, 0, 0]], 0.1),
            "p0 and p1 must have the same shape, got (3, 3) and (1, 3)",
        ),
        (
            lambda: w.path_clearance([[0, 0, 0, 0], [1, 1, 1, 1]]),
            "points: expected 3 coordinates per point, got shape (2, 4)",
        ),
        (lambda: w.path_clearance(np.zeros((0, 3))), "points: the path has no points"),
    ]
    for call, message in cases:
        with pytest.raises(ValueError) as info:
            call()
        assert str(info.value) == message


def test_query_shapes_and_names():
    w = World(
        trees=[Tree(x=0.0, y=0.0, radius=1.0, height=2.0)],
        boxes=[Box(center=[5.0, 0.0, 1.0], size=[2.0, 2.0, 2.0])],
    ).validate()
    assert w.obstacle_names == ["trees[0]", "boxes[0]"]
    one = w.point_clearance([2.0, 0.0, 1.0])
    assert type(one) is float and one == 1.0
    many = w.point_clearance([[2.0, 0.0, 1.0], [7.0, 0.0, 1.0], [0.0, 0.0, 5.0]])
    assert many.shape == (3,)
    np.testing.assert_allclose(many, [1.0, 1.0, 3.0], atol=1e-15)
    table = w.point_clearances([[2.0, 0.0, 1.0], [3.0, 0.0, 1.0]])
    np.testing.assert_allclose(table, [[1.0, 2.0], [2.0, 1.0]], atol=1e-15)
    assert w.point_clearances([3.0, 0.0, 4.0]).shape == (1, 2)
    assert w.nearest_obstacle([2.5, 0.0, 1.0]) == ("trees[0]", 1.5)
    assert w.nearest_obstacle([3.5, 0.0, 1.0]) == ("boxes[0]", 0.5)
    values, names = w.segment_clearances(
        [[2.0, 0.0, 1.0], [3.0, 3.0, 1.0]], [[2.0, 0.0, 4.0], [7.0, 3.0, 1.0]]
    )
    np.testing.assert_allclose(values, [1.0, 2.0], atol=1e-12)
    assert names == ["trees[0]", "boxes[0]"]
    # One point: its point clearance, on segment 0.
    assert w.path_clearance([[3.5, 0.0, 1.0]]) == (0.5, 0, "boxes[0]")
    empty = World().validate()
    assert empty.nearest_obstacle([0, 0, 0]) == (None, math.inf)
    assert empty.obstacle_names == []
    np.testing.assert_array_equal(
        empty.point_clearance([[0, 0, 0], [1, 1, 1]]), [math.inf, math.inf]
    )
    values, names = empty.segment_clearances([[0, 0, 0]], [[1, 1, 1]])
    assert values.tolist() == [math.inf] and names == [None]
    clear = empty.segments_clear([[0, 0, 0], [1, 0, 0]], [[1, 1, 1], [2, 0, 0]], 5.0)
    assert clear.dtype == bool and clear.tolist() == [True, True]


def test_obstacle_arrays_follow_edits_to_the_lists():
    w = World(trees=[Tree(x=0.0, y=0.0, radius=1.0, height=2.0)]).validate()
    assert w.point_clearance([3.0, 0.0, 1.0]) == 2.0
    w.trees[0].x = 1.0
    assert w.point_clearance([3.0, 0.0, 1.0]) == 1.0
    w.trees.append(Tree(x=3.0, y=1.5, radius=0.5, height=2.0))
    assert w.point_clearance([3.0, 0.0, 1.0]) == 1.0 and w.obstacle_names[-1] == "trees[1]"
    w.boxes.append(Box(center=[3.0, -1.0, 1.0], size=[1.0, 1.0, 1.0]))
    assert w.point_clearance([3.0, 0.0, 1.0]) == 0.5
    w.boxes[0].size[1] = 1.4
    assert w.point_clearance([3.0, 0.0, 1.0]) == pytest.approx(0.3, abs=1e-15)


# ---- segments the pruning bounds must not skip -------------------------------------


def test_deepest_point_inside_a_segment_is_found():
    """Segments whose ends are shallower than their interior (every case is a pair that
    a too-large lower bound would skip, returning an end value instead)."""
    tall = World(trees=[Tree(x=0.0, y=0.0, radius=1.0, height=10.0)]).validate()
    # Outside (0.5 m) to inside (0.5 m deep) across the axis: 1 m deep at the axis.
    assert tall.segment_clearance([-1.5, 0, 5], [0.5, 0, 5]) == pytest.approx(-1.0, abs=1e-12)
    # Vertical, from 2 m above the top to 2 m below the ground, down the axis: the
    # horizontal part of the segment has zero length.
    assert tall.segment_clearance([0, 0, 12], [0, 0, -2]) == pytest.approx(-1.0, abs=1e-12)
    assert tall.segment_clearance([0.5, 0, 12], [0.5, 0, -2]) == pytest.approx(-0.5, abs=1e-12)
    # A stump wider than it is tall (radius 2 m, height 0.5 m), crossed at mid-height
    # 0.6 m from its axis, between two points sqrt(2^2 + 0.6^2) - 2 = 0.088 m outside it:
    # the deepest point is 0.25 m under the top and bottom faces.
    stump = World(trees=[Tree(x=0.0, y=0.0, radius=2.0, height=0.5)]).validate()
    a, b = [-2.0, 0.6, 0.25], [2.0, 0.6, 0.25]
    assert stump.point_clearance(a) == pytest.approx(math.hypot(2.0, 0.6) - 2.0, abs=1e-15)
    assert stump.segment_clearance(a, b) == pytest.approx(-0.25, abs=1e-12)
    values, _ = stump.segment_clearances([a], [b])
    assert values[0] == pytest.approx(-0.25, abs=1e-12)
    assert stump.segments_clear([a], [b], 0.0).tolist() == [False]


def test_vertical_and_zero_length_segments_raise_no_warnings():
    w = World(trees=[Tree(x=0.0, y=0.0, radius=1.0, height=10.0)]).validate()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert w.segment_clearance([3, 0, 1], [3, 0, 4]) == pytest.approx(2.0, abs=1e-12)
        assert w.segment_clearance([3, 0, 1], [3, 0, 1]) == pytest.approx(2.0, abs=1e-12)
        assert w.segments_clear([[3, 0, 1]], [[3, 0, 4]], 2.0).tolist() == [True]


def test_segments_clear_on_more_segments_than_one_batch():
    """5000 segments (more than one 4096-segment batch): the same decisions as the
    clearances, and the batches keep their order."""
    rng = np.random.default_rng(13)
    w = random_world(rng)
    a = rng.uniform([-1, -1, 0], [11, 11, 9], (5000, 3))
    b = a + rng.normal(0, 1.0, (5000, 3))
    values, names = w.segment_clearances(a, b)
    assert len(values) == len(names) == 5000
    np.testing.assert_allclose(
        values[4090:4100],
        [w.segment_clearance(p, q) for p, q in zip(a[4090:4100], b[4090:4100])],
        atol=1e-12,
    )
    for threshold in (0.0, 0.5):
        clear = w.segments_clear(a, b, threshold)
        assert clear.dtype == bool and clear.shape == (5000,)
        np.testing.assert_array_equal(clear, values >= threshold)


@pytest.mark.parametrize(
    "world, message",
    [
        (
            World(bounds=Bounds(min=[0, 0], max=[1, 1, 1])),
            "world.bounds.min = [0, 0]: must have 3 entries (x, y, z)",
        ),
        (
            World(bounds=Bounds(min=[0, 0, 0], max=[1, 1, 1, 1])),
            "world.bounds.max = [1, 1, 1, 1]: must have 3 entries (x, y, z)",
        ),
        (
            World(bounds=Bounds(min=[0, math.nan, 0], max=[1, 1, 1])),
            "world.bounds.min[1] = nan: must be a finite number",
        ),
        (
            World(bounds=Bounds(min=[0, 0, 0], max=[1, 1, math.inf])),
            "world.bounds.max[2] = inf: must be a finite number",
        ),
        (
            World(bounds=Bounds(min=[0, 0, 0], max=[0, 1, 1])),
            "world.bounds: min[0] = 0 must be < max[0] = 0",
        ),
        (
            World(bounds=Bounds(min=[0, 0, 2.5], max=[1, 1, 2.0])),
            "world.bounds: min[2] = 2.5 must be < max[2] = 2.0",
        ),
        (World(trees=[Tree(x=math.inf)]), "world.trees[0].x = inf: must be a finite number"),
        (
            World(trees=[Tree(), Tree(y=math.nan)]),
            "world.trees[1].y = nan: must be a finite number",
        ),
        (World(trees=[Tree(radius=0.0)]), "world.trees[0].radius = 0.0: must be > 0"),
        (World(trees=[Tree(height=-1.0)]), "world.trees[0].height = -1.0: must be > 0"),
        (
            World(boxes=[Box(center=[0, 0, 0], size=[1, 1, 1, 1])]),
            "world.boxes[0].size = [1, 1, 1, 1]: must have 3 entries (x, y, z)",
        ),
        (
            World(boxes=[Box(), Box(center=[math.nan, 0, 0])]),
            "world.boxes[1].center[0] = nan: must be a finite number",
        ),
        (
            World(boxes=[Box(center=[0, 0, math.inf])]),
            "world.boxes[0].center[2] = inf: must be a finite number",
        ),
        (World(boxes=[Box(size=[0.0, 1.0, 1.0])]), "world.boxes[0].size[0] = 0.0: must be > 0"),
        (World(boxes=[Box(size=[1.0, 1.0, -2.0])]), "world.boxes[0].size[2] = -2.0: must be > 0"),
    ],
)
def test_validate_messages_in_full(world, message):
    with pytest.raises(ConfigError) as info:
        world.validate()
    assert str(info.value) == message


def test_validate_accepts_the_limits_and_uses_the_given_name():
    w = World(
        bounds=Bounds(min=[0, 0, 0], max=[1e-9, 1, 1]),
        trees=[Tree(radius=1e-6, height=1e-6)],
        boxes=[Box(size=[1e-6, 1e-6, 1e-6])],
    )
    assert w.validate() is w
    with pytest.raises(ConfigError) as info:
        World(trees=[Tree(radius=-1.0)]).validate(name="scenario.world")
    assert str(info.value) == "scenario.world.trees[0].radius = -1.0: must be > 0"
    with pytest.raises(ConfigError) as info:
        World(bounds=Bounds(min=[2, 0, 0], max=[1, 1, 1])).validate(name="w")
    assert str(info.value) == "w.bounds: min[0] = 2 must be < max[0] = 1"


def test_segments_clear_with_ends_exactly_at_the_threshold():
    """Ends exactly 1 m from the trunk (binary-exact), threshold 1 m: the ends alone do
    not decide; the interior decides."""
    w = World(trees=[Tree(x=0.0, y=0.0, radius=1.0, height=10.0)]).validate()
    a = [[2.0, 0.0, 1.0], [2.0, 0.0, 1.0]]
    b = [[0.0, 2.0, 1.0], [4.0, 0.0, 1.0]]  # past the trunk at sqrt(2) - 1; straight away
    assert w.segments_clear(a, b, 1.0).tolist() == [False, True]
    assert w.segments_clear(a, b, math.sqrt(2.0) - 1.0 - 1e-12).tolist() == [True, True]


def test_wide_stump_is_found_from_every_side():
    """A stump wider than it is tall (radius 2 m, height 0.5 m) crossed at mid-height by
    four segments 1.5 m from its axis, one on each side, each from a point
    hypot(1.5, 2) - 2 = 0.5 m outside it to another: 0.25 m deep in the middle. A bounding
    box of the stump that used its height for its radius (or lost its centre) would lie
    farther than 0.5 m from some of these segments and skip them."""
    stump = World(trees=[Tree(x=0.0, y=0.0, radius=2.0, height=0.5)]).validate()
    for a, b in [
        ([-1.5, -2, 0.25], [-1.5, 2, 0.25]),
        ([1.5, -2, 0.25], [1.5, 2, 0.25]),
        ([-2, -1.5, 0.25], [2, -1.5, 0.25]),
        ([-2, 1.5, 0.25], [2, 1.5, 0.25]),
    ]:
        assert stump.point_clearance(a) == 0.5 and stump.point_clearance(b) == 0.5
        assert stump.segment_clearance(a, b) == pytest.approx(-0.25, abs=1e-12), f"{a} -> {b}"
        assert stump.segments_clear([a], [b], 0.0).tolist() == [False], f"{a} -> {b}"

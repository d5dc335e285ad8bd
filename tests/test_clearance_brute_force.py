"""The compiled clearance queries against a brute-force reference written here.

The reference samples every (segment, obstacle) pair densely and measures each
sample's signed distance by the closest point of the solid (clamping to the
cylinder or box), not by the SDF formula the package uses. The signed distance
is 1-Lipschitz, so a pair whose sampled minimum, less half its sample spacing,
lies above the smallest sample of all cannot hold the minimum; every other pair
is convex along its segment and is refined by repeated zooms around its best
sample down to ~1e-16 of the segment length. The result is the exact minimum to
rounding, with the first (segment, obstacle) where it occurs.
"""

import math

import numpy as np
import pytest

from quad_drake.planning import Bounds, Box, Tree, World

SAMPLES = 65  # per segment, ends included
ZOOMS, ZOOM_SAMPLES = 12, 41  # each zoom narrows the bracket 20x: 20**-12 = 2.4e-16
TIE = 1e-12  # m: pairs this close to the minimum are ties


def closest_point_distance(points, world, o):
    """Signed distance [m] of points (..., 3) to obstacle o (trees first, then boxes):
    the distance to the solid's closest point outside, minus the depth inside."""
    x, y, z = points[..., 0], points[..., 1], points[..., 2]
    if o < len(world.trees):
        t = world.trees[o]
        dx, dy = x - t.x, y - t.y
        rho = np.hypot(dx, dy)
        inside = (rho <= t.radius) & (z >= 0.0) & (z <= t.height)
        depth = np.minimum(np.minimum(t.radius - rho, z), t.height - z)
        with np.errstate(invalid="ignore", divide="ignore"):
            scale = np.where(rho > t.radius, t.radius / rho, 1.0)
        qx, qy, qz = t.x + dx * scale, t.y + dy * scale, np.clip(z, 0.0, t.height)
    else:
        b = world.boxes[o - len(world.trees)]
        lo = np.asarray(b.center) - 0.5 * np.asarray(b.size)
        hi = np.asarray(b.center) + 0.5 * np.asarray(b.size)
        inside = np.all((points >= lo) & (points <= hi), axis=-1)
        depth = np.min(np.minimum(points - lo, hi - points), axis=-1)
        qx, qy, qz = (np.clip(points[..., j], lo[j], hi[j]) for j in range(3))
    outside = np.sqrt((x - qx) ** 2 + (y - qy) ** 2 + (z - qz) ** 2)
    return np.where(inside, -depth, outside)


def sampled_minima(world, a, b):
    """Sampled minimum (m, n) of every pair, its best sample parameter and the spacing [m]."""
    t = np.linspace(0.0, 1.0, SAMPLES)
    pts = a[:, None, :] + t[None, :, None] * (b - a)[:, None, :]  # (m, SAMPLES, 3)
    n = len(world.trees) + len(world.boxes)
    values = np.stack([closest_point_distance(pts, world, o) for o in range(n)], axis=1)
    spacing = np.linalg.norm(b - a, axis=1) / (SAMPLES - 1)
    return values.min(axis=2), t[values.argmin(axis=2)], spacing


def refined_minimum(world, a, b, o, t_best):
    """Minimum [m] of pair (segment a-b, obstacle o), convex in t, by zooms around t_best."""
    step = 1.0 / (SAMPLES - 1)
    lo, hi = max(t_best - step, 0.0), min(t_best + step, 1.0)
    best = math.inf
    for _ in range(ZOOMS):
        t = np.linspace(lo, hi, ZOOM_SAMPLES)
        f = closest_point_distance(a + t[:, None] * (b - a), world, o)
        j = int(np.argmin(f))
        best = min(best, float(f[j]))
        lo, hi = t[max(j - 1, 0)], t[min(j + 1, ZOOM_SAMPLES - 1)]
    return best


def reference_pairs(world, a, b, per_segment):
    """{(segment k, obstacle o): exact minimum} of every pair that may hold the minimum of
    its segment (per_segment) or of all the segments: the others provably stay above the
    smallest sample."""
    minima, t_best, spacing = sampled_minima(world, a, b)
    cutoff = minima.min(axis=1, keepdims=True) if per_segment else minima.min()
    keep = minima - 0.5 * spacing[:, None] - 1e-12 <= cutoff
    return {
        (k, o): refined_minimum(world, a[k], b[k], o, t_best[k, o])
        for k, o in zip(*np.nonzero(keep))
    }


def assert_minimum(got_value, got_pair, pairs, what):
    """got_value is the minimum of pairs to rounding, got_pair the first pair holding it
    (or a pair within TIE of it)."""
    expected = min(pairs.values())
    assert got_value == pytest.approx(expected, abs=TIE), (
        f"{what}: {got_value} m, expected {expected} m"
    )
    ties = sorted(pair for pair, v in pairs.items() if v <= expected + TIE)
    assert got_pair in ties, f"{what}: minimum at {got_pair}, expected one of {ties}"


# ---- worlds and paths ------------------------------------------------------------


def forest(rng, n_trees, n_boxes):
    """Trees (campaign-like sizes) and boxes scattered over a 12 m x 12 m plot."""
    trees = [
        Tree(
            x=float(rng.uniform(0, 12)),
            y=float(rng.uniform(0, 12)),
            radius=float(rng.uniform(0.15, 0.6)),
            height=float(rng.uniform(1.0, 9.0)),
        )
        for _ in range(n_trees)
    ]
    boxes = [
        Box(
            center=rng.uniform([0, 0, 0.3], [12, 12, 3]).tolist(),
            size=rng.uniform(0.3, 2.5, 3).tolist(),
        )
        for _ in range(n_boxes)
    ]
    return World(bounds=Bounds([-2, -2, 0], [14, 14, 10]), trees=trees, boxes=boxes).validate()


def random_polyline(rng, n, step, smooth):
    """n points over the plot, about ``step`` [m] apart: a random walk, or (smooth) a
    path whose direction wanders slowly, like a logged flight."""
    start = rng.uniform([1, 1, 0.5], [11, 11, 4])
    if not smooth:
        return start + np.cumsum(rng.normal(0.0, step, (n, 3)), axis=0)
    velocity = rng.normal(0.0, 1.0, 3) + np.cumsum(rng.normal(0.0, 0.05, (n, 3)), axis=0)
    velocity *= step / np.linalg.norm(velocity, axis=1, keepdims=True)
    return start + np.cumsum(velocity, axis=0)


def tangent_segments(world, rng, offsets):
    """Per offset d [m], a segment passing d from an obstacle's surface (a trunk's side or
    a box's top edge) inside the segment, not at a sample of it (d < 0: it cuts in)."""
    segments = []
    for d in offsets:
        o = int(rng.integers(len(world.trees) + len(world.boxes)))
        if o < len(world.trees):  # horizontal chord at distance radius + d from the axis
            t = world.trees[o]
            phi = rng.uniform(0, 2 * np.pi)
            normal, along = (
                np.array([np.cos(phi), np.sin(phi), 0.0]),
                np.array([-np.sin(phi), np.cos(phi), 0.0]),
            )
            mid = np.array([t.x, t.y, 0.5 * t.height]) + (t.radius + d) * normal
        else:  # over a top edge of the box, parallel to it, diagonally offset by d
            bx = world.boxes[o - len(world.trees)]
            c, h = np.asarray(bx.center), 0.5 * np.asarray(bx.size)
            normal = np.array([1.0, 0.0, 1.0]) / math.sqrt(2.0)
            along = np.array([0.0, 1.0, 0.0])
            mid = c + [h[0], 0.0, h[2]] + d * normal
        length = rng.uniform(0.5, 2.0)
        shift = rng.uniform(-0.2, 0.2) * length  # the closest point is not the middle sample
        segments.append(
            (mid - (0.5 * length + shift) * along, mid + (0.5 * length - shift) * along)
        )
    return np.array([s[0] for s in segments]), np.array([s[1] for s in segments])


CASES = {  # name: (trees, boxes, points, step [m], smooth)
    "campaign-like flight": (25, 0, 400, 0.03, True),
    "flight among boxes": (20, 4, 300, 0.05, True),
    "dense random walk": (20, 4, 300, 0.03, False),
    "coarse polyline through solids": (15, 5, 60, 1.2, False),
    "few long segments": (8, 3, 8, 4.0, False),
}


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_path_clearance_equals_the_brute_force_minimum(case, seed):
    n_trees, n_boxes, n, step, smooth = CASES[case]
    rng = np.random.default_rng(100 * seed + len(case))
    world = forest(rng, n_trees, n_boxes)
    path = random_polyline(rng, n, step, smooth)
    got = world.path_clearance(path)
    pairs = reference_pairs(world, path[:-1], path[1:], per_segment=False)
    names = world.obstacle_names
    assert_minimum(
        got.clearance, (got.segment_index, names.index(got.obstacle)), pairs, f"{case}, seed {seed}"
    )


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_near_touching_and_cutting_segments_equal_the_brute_force(seed):
    rng = np.random.default_rng(seed)
    world = forest(rng, 12, 4)
    offsets = [1e-3, 1e-6, 1e-9, 0.0, -1e-9, -1e-6, -1e-3, -0.1, 0.05, 0.3]
    a, b = tangent_segments(world, rng, offsets)
    values, obstacle_names = world.segment_clearances(a, b)
    names = world.obstacle_names
    for k in range(len(a)):
        what = f"segment {k} (offset {offsets[k]} m)"
        pairs = reference_pairs(world, a[k : k + 1], b[k : k + 1], per_segment=True)
        assert_minimum(values[k], (0, names.index(obstacle_names[k])), pairs, what)
        path = world.path_clearance(np.array([a[k], b[k]]))
        assert_minimum(
            path.clearance,
            (path.segment_index, names.index(path.obstacle)),
            pairs,
            f"path of {what}",
        )
        expected = min(pairs.values())
        for threshold in (expected - 1e-9, expected + 1e-9, 0.0):
            if abs(expected - threshold) > TIE:
                clear = world.segments_clear(a[k : k + 1], b[k : k + 1], threshold)
                assert clear.tolist() == [expected >= threshold], (
                    f"{what}: min {expected} m, threshold {threshold} m"
                )


@pytest.mark.parametrize("seed", [0, 1])
def test_segment_clearances_and_decisions_equal_the_brute_force(seed):
    rng = np.random.default_rng(50 + seed)
    world = forest(rng, 15, 4)
    a = rng.uniform([-1, -1, 0], [13, 13, 6], (120, 3))
    b = a + rng.normal(0.0, 1.5, (120, 3))
    values, obstacle_names = world.segment_clearances(a, b)
    names = world.obstacle_names
    reference = np.empty(len(a))
    for k in range(len(a)):
        pairs = reference_pairs(world, a[k : k + 1], b[k : k + 1], per_segment=True)
        assert_minimum(values[k], (0, names.index(obstacle_names[k])), pairs, f"segment {k}")
        reference[k] = min(pairs.values())
    for threshold in (0.0, 0.4, 1.0):
        decided = np.abs(reference - threshold) > TIE
        clear = world.segments_clear(a, b, threshold)
        np.testing.assert_array_equal(
            clear[decided], (reference >= threshold)[decided], err_msg=f"threshold {threshold} m"
        )


def test_ties_go_to_the_first_segment_and_obstacle():
    """A V-shaped path whose apex (a shared vertex) is nearest to two identical trunks:
    both segments and both trunks hold the minimum; the first of each is reported."""
    twins = [Tree(x=0.0, y=0.0, radius=0.5, height=5.0) for _ in range(2)]
    world = World(trees=twins).validate()
    path = [[-2.0, 3.0, 1.0], [0.0, 2.0, 1.0], [2.0, 3.0, 1.0]]  # apex 2 m from the axis
    assert world.path_clearance(path) == (1.5, 0, "trees[0]")
    values, names = world.segment_clearances(path[:2], path[1:])
    assert values.tolist() == [1.5, 1.5] and names == ["trees[0]", "trees[0]"]

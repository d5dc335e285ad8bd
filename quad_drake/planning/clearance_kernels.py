"""Signed distances to the obstacle solids and their exact minima along segments.

``tree_sdf`` and ``box_sdf`` are written once with numpy's element-wise
functions: called from Python they broadcast over arrays, and numba compiles
the same source for the scalar loops below (bit for bit the same values).

The segment minimum of a convex solid's SDF is found by golden-section search
on the segment parameter (the SDF is convex along a segment), run until the
bracket is below 0.618**72 = 8.6e-16 of the segment length; the segment ends
are evaluated exactly. A (segment, obstacle) pair is searched only if rigorous
lower bounds on its minimum do not prove it irrelevant (``_lower_bound_below``).

Obstacles are passed as flat arrays: ``trees`` (nt, 4) rows (x, y, radius,
height), ``boxes`` (nb, 6) rows (centre x, y, z, half sizes x, y, z), and the
axis-aligned bounding boxes ``lo``, ``hi`` (nt + nb, 3) of every obstacle,
trees first. Obstacle index o < nt is trees[o], else boxes[o - nt].
Units: metres.
"""

import math

import numpy as np
from numba import njit

__all__ = [
    "tree_sdf",
    "box_sdf",
    "GOLDEN_ITERATIONS",
    "path_minimum",
    "segment_minima",
    "segments_above",
]

INV_PHI = (math.sqrt(5.0) - 1.0) / 2.0  # 0.618..., golden-section ratio
GOLDEN_ITERATIONS = 72  # 0.618**72 = 8.6e-16 of the segment length
# m, far above the rounding error of an SDF or a bounding box gap (~1e-16 of the
# coordinates): a pair farther than a cutoff by this much is above it when computed.
FAR_MARGIN = 1e-6


def tree_sdf(px, py, pz, cx, cy, radius, height):
    """Signed distance [m] from points (px, py, pz) to solid vertical cylinders.

    The cylinder has axis (cx, cy), radius ``radius`` and spans z in
    [0, height]. All arguments broadcast. Exact Euclidean distance outside,
    minus the distance to the surface inside.
    """
    dr = np.hypot(px - cx, py - cy) - radius
    dz = np.abs(pz - 0.5 * height) - 0.5 * height
    outside = np.hypot(np.maximum(dr, 0.0), np.maximum(dz, 0.0))
    return outside + np.minimum(np.maximum(dr, dz), 0.0)


def box_sdf(px, py, pz, cx, cy, cz, hx, hy, hz):
    """Signed distance [m] from points to axis-aligned solid boxes.

    (cx, cy, cz) is the centre and (hx, hy, hz) the half edge lengths [m].
    All arguments broadcast.
    """
    qx = np.abs(px - cx) - hx
    qy = np.abs(py - cy) - hy
    qz = np.abs(pz - cz) - hz
    outside = np.sqrt(
        np.maximum(qx, 0.0) ** 2 + np.maximum(qy, 0.0) ** 2 + np.maximum(qz, 0.0) ** 2
    )
    return outside + np.minimum(np.maximum(np.maximum(qx, qy), qz), 0.0)


_tree_sdf = njit(cache=True)(tree_sdf)
_box_sdf = njit(cache=True)(box_sdf)


@njit(cache=True)
def _sdf(o, x, y, z, trees, boxes):
    """SDF [m] of the point (x, y, z) to obstacle o."""
    nt = trees.shape[0]
    if o < nt:
        return _tree_sdf(x, y, z, trees[o, 0], trees[o, 1], trees[o, 2], trees[o, 3])
    k = o - nt
    return _box_sdf(
        x, y, z, boxes[k, 0], boxes[k, 1], boxes[k, 2], boxes[k, 3], boxes[k, 4], boxes[k, 5]
    )


@njit(cache=True)
def _golden_min(o, ax, ay, az, ux, uy, uz, trees, boxes, stop_below=-np.inf):
    """Golden-section minimum [m] of the SDF to obstacle o along a + t u, t in [0, 1]
    (the segment ends excluded: the callers take them exactly).

    Returns early the first value below ``stop_below`` [m]: the smaller of the two
    bracket values never increases, so the full search would end below it too.
    """
    lo, hi = 0.0, 1.0
    c = hi - INV_PHI * (hi - lo)
    d = lo + INV_PHI * (hi - lo)
    fc = _sdf(o, ax + c * ux, ay + c * uy, az + c * uz, trees, boxes)
    fd = _sdf(o, ax + d * ux, ay + d * uy, az + d * uz, trees, boxes)
    for _ in range(GOLDEN_ITERATIONS):
        if min(fc, fd) < stop_below:
            break
        if fc <= fd:  # a minimiser lies in [lo, d]
            hi = d
            t = hi - INV_PHI * (hi - lo)
            d, fd = c, fc
            c, fc = t, _sdf(o, ax + t * ux, ay + t * uy, az + t * uz, trees, boxes)
        else:
            lo = c
            t = lo + INV_PHI * (hi - lo)
            c, fc = d, fd
            d, fd = t, _sdf(o, ax + t * ux, ay + t * uy, az + t * uz, trees, boxes)
    return fc if fc <= fd else fd


@njit(cache=True)
def _box_gap2(o, a, b, lo, hi):
    """Squared gap [m^2] between the bounding boxes of the segment a-b and of obstacle o
    (zero if they touch or overlap)."""
    gap2 = 0.0
    for j in range(3):
        g = max(lo[o, j] - max(a[j], b[j]), min(a[j], b[j]) - hi[o, j], 0.0)
        gap2 += g * g
    return gap2


@njit(cache=True)
def _lower_bound_below(cutoff, o, a, b, f0, f1, trees, lo, hi):
    """False if a rigorous lower bound on the minimum SDF [m] of obstacle o along the
    segment a-b (end values f0, f1) is >= cutoff, so the pair cannot be below it.

    * Lipschitz: the SDF is 1-Lipschitz, so on a segment of length L with end
      values f0, f1 it is at least (f0 + f1 - L) / 2.
    * Bounding boxes: when the segment's and the obstacle's bounding boxes are
      separated, the (then positive) distance is at least their gap.
    * Trees: the SDF is at least the horizontal distance from the segment to
      the trunk axis minus the radius (the finite trunk lies inside the
      infinite cylinder, and a subset has the larger SDF).
    """
    ux, uy, uz = b[0] - a[0], b[1] - a[1], b[2] - a[2]
    if 0.5 * (f0 + f1 - np.sqrt(ux * ux + uy * uy + uz * uz)) >= cutoff:
        return False
    gap2 = _box_gap2(o, a, b, lo, hi)
    if gap2 > 0.0 and np.sqrt(gap2) >= cutoff:
        return False
    if o < trees.shape[0]:
        dd = ux * ux + uy * uy
        s = 0.0
        if dd > 0.0:
            s = min(max(((trees[o, 0] - a[0]) * ux + (trees[o, 1] - a[1]) * uy) / dd, 0.0), 1.0)
        hx, hy = a[0] + s * ux - trees[o, 0], a[1] + s * uy - trees[o, 1]
        if np.sqrt(hx * hx + hy * hy) - trees[o, 2] >= cutoff:
            return False
    return True


@njit(cache=True)
def _far(cutoff, o, a, b, lo, hi):
    """True if the bounding boxes of the segment a-b (a point if a is b) and of obstacle o
    are more than cutoff + FAR_MARGIN [m] apart: then every computed SDF of the pair is
    above cutoff, and no bound of ``_lower_bound_below`` can let it be searched."""
    gap2 = _box_gap2(o, a, b, lo, hi)
    g = cutoff + FAR_MARGIN
    return gap2 > 0.0 and (g <= 0.0 or gap2 > g * g)


@njit(cache=True)
def _earlier(i, o, best_i, best_o):
    """True if pair (segment i, obstacle o) comes before (best_i, best_o)."""
    return i < best_i or (i == best_i and o < best_o)


@njit(cache=True)
def path_minimum(points, trees, boxes, lo, hi):
    """Minimum SDF [m] along the polyline through points (N >= 2, 3) to any obstacle.

    Returns (value, segment index i of points[i]-points[i+1], obstacle index): the
    first segment, then the first obstacle, where the minimum occurs. The smallest
    vertex value bounds the answer from above, so only the pairs that a lower bound
    does not lift above the best value so far are evaluated (ends) and searched.
    """
    n = trees.shape[0] + boxes.shape[0]
    # The smallest vertex value, and where it first occurs.
    best_value, best_segment, best_obstacle = np.inf, -1, -1
    for i in range(points.shape[0]):
        for o in range(n):
            if _far(best_value, o, points[i], points[i], lo, hi):
                continue
            value = _sdf(o, points[i, 0], points[i, 1], points[i, 2], trees, boxes)
            if value < best_value:
                best_value, best_segment, best_obstacle = value, max(i - 1, 0), o
    # Each segment's pairs, their end values computed once per vertex on demand.
    f_start, f_end = np.empty(n), np.empty(n)
    have_start, have_end = np.zeros(n, dtype=np.bool_), np.zeros(n, dtype=np.bool_)
    for i in range(points.shape[0] - 1):
        a, b = points[i], points[i + 1]
        have_end[:] = False
        for o in range(n):
            if _far(best_value, o, a, b, lo, hi):
                continue
            if not have_start[o]:
                f_start[o], have_start[o] = _sdf(o, a[0], a[1], a[2], trees, boxes), True
            if not have_end[o]:
                f_end[o], have_end[o] = _sdf(o, b[0], b[1], b[2], trees, boxes), True
            value = min(f_start[o], f_end[o])
            if _lower_bound_below(best_value, o, a, b, f_start[o], f_end[o], trees, lo, hi):
                value = min(
                    value,
                    _golden_min(
                        o, a[0], a[1], a[2], b[0] - a[0], b[1] - a[1], b[2] - a[2], trees, boxes
                    ),
                )
            if value < best_value or (
                value == best_value and _earlier(i, o, best_segment, best_obstacle)
            ):
                best_value, best_segment, best_obstacle = value, i, o
        f_start, f_end = f_end, f_start
        have_start, have_end = have_end, have_start
    return best_value, best_segment, best_obstacle


@njit(cache=True)
def segment_minima(a, b, trees, boxes, lo, hi):
    """Minimum SDF [m] along each segment a[k]-b[k] (shape (m, 3)) to any obstacle.

    Returns (values (m,), obstacle index (m,), the first obstacle where each
    minimum occurs). A pair is searched only if its lower bound is below the
    smallest end value of its segment.
    """
    m = a.shape[0]
    n = trees.shape[0] + boxes.shape[0]
    f0, f1 = np.empty(n), np.empty(n)
    values = np.empty(m)
    index = np.empty(m, dtype=np.int64)
    for k in range(m):
        ends = np.inf
        for o in range(n):
            if _far(ends, o, a[k], b[k], lo, hi):
                f0[o] = f1[o] = np.inf  # neither an end value nor searched
                continue
            f0[o] = _sdf(o, a[k, 0], a[k, 1], a[k, 2], trees, boxes)
            f1[o] = _sdf(o, b[k, 0], b[k, 1], b[k, 2], trees, boxes)
            ends = min(ends, f0[o], f1[o])
        best_value, best_obstacle = np.inf, -1
        for o in range(n):
            value = min(f0[o], f1[o])
            if _lower_bound_below(ends, o, a[k], b[k], f0[o], f1[o], trees, lo, hi):
                value = min(
                    value,
                    _golden_min(
                        o,
                        a[k, 0],
                        a[k, 1],
                        a[k, 2],
                        b[k, 0] - a[k, 0],
                        b[k, 1] - a[k, 1],
                        b[k, 2] - a[k, 2],
                        trees,
                        boxes,
                    ),
                )
            if value < best_value:
                best_value, best_obstacle = value, o
        values[k], index[k] = best_value, best_obstacle
    return values, index


@njit(cache=True)
def segments_above(a, b, threshold, trees, boxes, lo, hi):
    """True for each segment a[k]-b[k] whose minimum SDF [m] is >= threshold [m].

    The same values as segment_minima decide, but a segment stops at its first
    obstacle below the threshold, and pairs whose lower bound is >= threshold
    are skipped.
    """
    m = a.shape[0]
    n = trees.shape[0] + boxes.shape[0]
    f0, f1 = np.empty(n), np.empty(n)
    clear = np.ones(m, dtype=np.bool_)
    for k in range(m):
        ax, ay, az = a[k, 0], a[k, 1], a[k, 2]
        bx, by, bz = b[k, 0], b[k, 1], b[k, 2]
        for o in range(n):
            if _far(threshold, o, a[k], b[k], lo, hi):
                f0[o] = f1[o] = np.inf  # above the threshold, and not searched
                continue
            f0[o] = _sdf(o, ax, ay, az, trees, boxes)
            f1[o] = _sdf(o, bx, by, bz, trees, boxes)
            if f0[o] < threshold or f1[o] < threshold:
                clear[k] = False
                break
        if not clear[k]:
            continue
        for o in range(n):
            if (
                _lower_bound_below(threshold, o, a[k], b[k], f0[o], f1[o], trees, lo, hi)
                and _golden_min(o, ax, ay, az, bx - ax, by - ay, bz - az, trees, boxes, threshold)
                < threshold
            ):
                clear[k] = False
                break
    return clear

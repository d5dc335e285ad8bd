"""OccupancyMap: the forest as the vehicle has seen it, built from range scans in flight
(docs/equations.md §17.2).

Cells follow quad_drake.planning.grid's convention (cell (i, j, k) is the cube of edge
``resolution`` centred on bounds.min + resolution (i, j, k)). Each cell is *unknown*
until a ray reaches it; then it holds a log-odds L (an int8, clamped to
[L_MIN, L_MAX]): every scan adds L_HIT to the cell of each return and L_MISS to every
other cell a ray crossed (a cell both crossed and hit in one scan counts as hit, as in
OctoMap). A cell is *occupied* when L > 0, *free* when L < 0. The forest is static, so
an occupied cell stays occupied: misses never clear it (the rays that graze a trunk
cross the cells its surface cuts without hitting it there; clearing them would open
holes in the trunk).

Two inflated views answer the planner's questions:

- ``traversable`` (the guide search's grid): no occupied cell within ``inflation`` of
  the cell's centre: unknown space counts as free there (optimistic: the goal lies
  beyond the sensor's range, so the search must cross the unknown).
- ``safe(points)`` (what a committed trajectory must keep to): no occupied cell and no
  unknown *block* within ``inflation`` of the point's cell. A block is a cube of
  ``pocket_cells`` = ceil(min_obstacle_size / resolution) cells per edge that is wholly
  unknown; thinner unknown pockets (the gaps between a lidar's beams at a distance) count
  as free, on the assumption that every obstacle is at least min_obstacle_size across
  (the lidar's own limit: it cannot see what fits between its beams either). A point in
  a safe cell lies at least inflation - resolution sqrt(3) / 2 from any occupied cell and
  any unknown block.

The ground (z = 0) stops rays but is not mapped as an obstacle: like the known-map
planner, the map treats only the trunks and boxes above it as obstacles, so returns
below half a cell above the ground carve free space without marking a cell occupied.
Kernels compiled with numba.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from quad_drake.config import ConfigError

__all__ = ["OccupancyMap", "UNKNOWN", "L_HIT", "L_MISS", "L_MIN", "L_MAX", "ball_offsets"]

#: The log-odds of a cell no ray has reached.
UNKNOWN = -128
#: Log-odds steps (hit, miss) and clamps, in units of ~0.4 nats (OctoMap's 0.85 / -0.4).
L_HIT, L_MISS, L_MIN, L_MAX = 2, -1, -4, 6
#: Largest inflation ball, in cells (the occupied-count array is uint16).
MAX_BALL_CELLS = 60000
#: OccupancyMap.safety_args(): logodds, ball, origin, resolution, pocket size, and the
#: two caches (memo, pocket_memo).
SafetyArgs = tuple[np.ndarray, np.ndarray, np.ndarray, float, int, np.ndarray, np.ndarray]


def ball_offsets(radius: float, resolution: float) -> np.ndarray:
    """Integer offsets (M, 3) of the cells whose centres lie within ``radius`` [m] of a
    cell's centre, the cell itself included."""
    n = int(math.floor(radius / resolution + 1e-9))
    r = np.arange(-n, n + 1)
    d = np.stack(np.meshgrid(r, r, r, indexing="ij"), axis=-1).reshape(-1, 3)
    return np.ascontiguousarray(
        d[np.sum(d * d, axis=1) * resolution**2 <= radius**2 + 1e-12]
    ).astype(np.int64)


@njit(cache=True, nogil=True)
def _spread(count, ball, i, j, k, delta):
    nx, ny, nz = count.shape
    for m in range(ball.shape[0]):
        a, b, c = i + ball[m, 0], j + ball[m, 1], k + ball[m, 2]
        if 0 <= a < nx and 0 <= b < ny and 0 <= c < nz:
            count[a, b, c] += delta


@njit(cache=True, nogil=True, inline="always")
def _touch(mark, touched, count, cell, nx, ny, nz, value):
    """Marks a cell of this scan (2 hit, 1 miss: a hit wins); returns the touched count."""
    if 0 <= cell[0] < nx and 0 <= cell[1] < ny and 0 <= cell[2] < nz:
        flat = (cell[0] * ny + cell[1]) * nz + cell[2]
        if mark[flat] == 0:
            touched[count] = flat
            count += 1
        if value > mark[flat]:
            mark[flat] = value
    return count


@njit(cache=True, nogil=True)
def _integrate(
    logodds,
    occupied_near,
    ball,
    occupied_wide,
    wide_ball,
    origin,
    resolution,
    ground,
    sensor,
    rays,
    mark,
    touched,
):
    """Adds one scan; returns the number of cells it changed. mark (flat int8 scratch,
    zero on entry and exit) and touched (flat int64 scratch) are the map's."""
    nx, ny, nz = logodds.shape
    count = 0
    u0 = np.empty(3)
    for j in range(3):
        u0[j] = (sensor[j] - origin[j]) / resolution + 0.5
    for r in range(rays.shape[0]):
        status = rays[r, 3]
        if status < 0.0:
            continue  # dropped: no information
        hit = status > 0.0 and rays[r, 2] >= ground
        d = np.empty(3)
        for j in range(3):
            d[j] = (rays[r, j] - origin[j]) / resolution + 0.5 - u0[j]
        # Only the part inside the grid's box is walked (u in [0, n) per axis).
        lo, hi = 0.0, 1.0
        for j, n in ((0, nx), (1, ny), (2, nz)):
            if d[j] == 0.0:
                if not 0.0 <= u0[j] < n:
                    lo, hi = 1.0, 0.0
            else:
                ta, tb = (0.0 - u0[j]) / d[j], (n - u0[j]) / d[j]
                if ta > tb:
                    ta, tb = tb, ta
                lo, hi = max(lo, ta), min(hi, tb)
        if lo > hi:
            continue  # the ray never enters the grid
        if hi < 1.0:
            hit = False  # its end lies outside the grid
        start = np.empty(3)
        for j in range(3):
            start[j] = u0[j] + lo * d[j]
            d[j] *= hi - lo
        cell = np.empty(3, np.int64)
        step = np.empty(3, np.int64)
        t_max = np.empty(3)
        t_delta = np.empty(3)
        last = np.empty(3, np.int64)
        for j in range(3):
            cell[j] = int(math.floor(start[j]))
            last[j] = int(math.floor(start[j] + d[j]))
            if d[j] > 0.0:
                step[j] = 1
                t_max[j] = (cell[j] + 1.0 - start[j]) / d[j]
                t_delta[j] = 1.0 / d[j]
            elif d[j] < 0.0:
                step[j] = -1
                t_max[j] = (start[j] - cell[j]) / -d[j]
                t_delta[j] = -1.0 / d[j]
            else:
                step[j] = 0
                t_max[j] = math.inf
                t_delta[j] = math.inf
        # Every cell the ray crosses before its end cell is a miss; the end cell is a
        # hit for a return, a miss otherwise.
        while not (cell[0] == last[0] and cell[1] == last[1] and cell[2] == last[2]):
            count = _touch(mark, touched, count, cell, nx, ny, nz, 1)
            j = 0
            if t_max[1] < t_max[j]:
                j = 1
            if t_max[2] < t_max[j]:
                j = 2
            if t_max[j] > 1.0:
                break  # rounding: the end cell is the next one
            cell[j] += step[j]
            t_max[j] += t_delta[j]
        count = _touch(mark, touched, count, last, nx, ny, nz, 2 if hit else 1)
    flat_l = logodds.reshape(-1)
    for m in range(count):
        flat = touched[m]
        old = flat_l[flat]
        was_occupied = old != UNKNOWN and old > 0
        if was_occupied:
            mark[flat] = 0
            continue  # a static forest: a hit cell stays occupied
        base = 0 if old == UNKNOWN else old
        new = base + (L_HIT if mark[flat] == 2 else L_MISS)
        new = min(max(new, L_MIN), L_MAX)
        flat_l[flat] = new
        mark[flat] = 0
        occupied = new > 0
        if occupied != was_occupied:
            k = flat % nz
            j = (flat // nz) % ny
            i = flat // (ny * nz)
            _spread(occupied_near, ball, i, j, k, 1 if occupied else -1)
            _spread(occupied_wide, wide_ball, i, j, k, 1 if occupied else -1)
    return count


@njit(cache=True, nogil=True)
def _in_unknown_block(logodds, a, b, c, size):
    """True if some size^3 block of cells inside the grid that contains cell (a, b, c) is
    wholly unknown (the cell is in the morphological opening of the unknown set)."""
    nx, ny, nz = logodds.shape
    for oa in range(max(a - size + 1, 0), min(a, nx - size) + 1):
        for ob in range(max(b - size + 1, 0), min(b, ny - size) + 1):
            for oc in range(max(c - size + 1, 0), min(c, nz - size) + 1):
                whole = True
                for x in range(oa, oa + size):
                    for y in range(ob, ob + size):
                        for z in range(oc, oc + size):
                            if logodds[x, y, z] != UNKNOWN:
                                whole = False
                                break
                        if not whole:
                            break
                    if not whole:
                        break
                if whole:
                    return True
    return False


@njit(cache=True, nogil=True)
def _cell_safe(logodds, ball, i, j, k, size, pocket_memo):
    nx, ny, nz = logodds.shape
    if not (0 <= i < nx and 0 <= j < ny and 0 <= k < nz):
        return False
    for m in range(ball.shape[0]):
        a, b, c = i + ball[m, 0], j + ball[m, 1], k + ball[m, 2]
        if 0 <= a < nx and 0 <= b < ny and 0 <= c < nz:
            value = logodds[a, b, c]
            if value == UNKNOWN:
                flat = (a * ny + b) * nz + c
                if pocket_memo[flat] == 0:
                    pocket_memo[flat] = 2 if _in_unknown_block(logodds, a, b, c, size) else 1
                if pocket_memo[flat] == 2:
                    return False
            elif value >= 0:
                return False
    return True


@njit(cache=True, nogil=True)
def points_safe(logodds, ball, origin, resolution, size, memo, pocket_memo, points):
    """True for each point (N, 3) whose cell is safe (see OccupancyMap.safe); memo (flat
    int8, 0 not yet known, 1 safe, 2 unsafe) caches the cells' answers, pocket_memo
    (likewise: 1 a pocket, 2 in a size^3 unknown block) the unknown cells'."""
    nx, ny, nz = logodds.shape
    out = np.empty(points.shape[0], np.bool_)
    for p in range(points.shape[0]):
        i = int(math.floor((points[p, 0] - origin[0]) / resolution + 0.5))
        j = int(math.floor((points[p, 1] - origin[1]) / resolution + 0.5))
        k = int(math.floor((points[p, 2] - origin[2]) / resolution + 0.5))
        if not (0 <= i < nx and 0 <= j < ny and 0 <= k < nz):
            out[p] = False
            continue
        flat = (i * ny + j) * nz + k
        if memo[flat] == 0:
            memo[flat] = 1 if _cell_safe(logodds, ball, i, j, k, size, pocket_memo) else 2
        out[p] = memo[flat] == 1
    return out


@njit(cache=True, nogil=True)
def segment_safe(logodds, ball, origin, resolution, size, memo, pocket_memo, a, b, escape=0.0):
    """True if every point of the segment a-b, sampled at most resolution / 4 apart
    (ends included), lies in a safe cell; the points within ``escape`` [m] of a are not
    asked to (a way out for a vehicle the map has caught in unsafe space)."""
    length = math.sqrt((b[0] - a[0]) ** 2 + (b[1] - a[1]) ** 2 + (b[2] - a[2]) ** 2)
    n = max(1, int(math.ceil(4.0 * length / resolution)))
    pts = np.empty((n + 1, 3))
    for s in range(n + 1):
        f = s / n
        for j in range(3):
            pts[s, j] = a[j] + f * (b[j] - a[j])
    safe = points_safe(logodds, ball, origin, resolution, size, memo, pocket_memo, pts)
    for s in range(n + 1):
        if not safe[s] and s * length / n >= escape:
            return False
    return True


class OccupancyMap:
    """A 3-D occupancy map over ``bounds`` (min, max) [m] at ``resolution`` [m], inflated by
    ``inflation`` [m] (see the module docstring).

    Arrays: ``logodds`` (nx, ny, nz) int8 (UNKNOWN where unseen), ``occupied_near``
    (nx, ny, nz) uint16 (occupied cells within the inflation ball of each cell).
    """

    def __init__(
        self,
        bounds_min,
        bounds_max,
        resolution: float,
        inflation: float,
        min_obstacle_size: float = 0.3,
        wide_inflation: float = 0.0,
    ):
        lo, hi = np.asarray(bounds_min, float), np.asarray(bounds_max, float)
        self.origin = lo
        self.resolution = float(resolution)
        self.inflation = float(inflation)
        #: Unknown pockets thinner than this many cells count as free (see safe()).
        self.pocket_cells = max(1, int(math.ceil(min_obstacle_size / resolution - 1e-9)))
        self.shape = tuple(int(math.floor(float(s) / resolution + 1e-9)) + 1 for s in hi - lo)
        self.ball = ball_offsets(inflation, resolution)
        if len(self.ball) > MAX_BALL_CELLS:
            raise ConfigError(
                f"online.map_resolution = {resolution!r} m: the inflation ball of "
                f"{inflation:.3g} m spans {len(self.ball)} cells (> {MAX_BALL_CELLS}): use a "
                f"coarser map resolution"
            )
        self.logodds = np.full(self.shape, UNKNOWN, dtype=np.int8)
        self.occupied_near = np.zeros(self.shape, dtype=np.uint16)
        # Occupied cells within wide_inflation (0: none counted), for a guide that keeps
        # away from the obstacles.
        self.wide_inflation = float(wide_inflation)
        self.wide_ball = (
            ball_offsets(wide_inflation, resolution)
            if wide_inflation > 0
            else np.zeros((0, 3), np.int64)
        )
        if len(self.wide_ball) > MAX_BALL_CELLS:
            raise ConfigError(
                f"online.map_resolution = {resolution!r} m: the guide's clearance ball of "
                f"{wide_inflation:.3g} m spans {len(self.wide_ball)} cells (> "
                f"{MAX_BALL_CELLS}): use a coarser map resolution or a smaller "
                f"online.guide_clearance"
            )
        self.occupied_wide = np.zeros(self.shape, dtype=np.uint16)
        self.scans = 0
        self._scratch()

    def _scratch(self):
        n = self.logodds.size
        self._mark = np.zeros(n, np.int8)
        self._touched = np.empty(n, np.int64)

    def __deepcopy__(self, memo):
        # Drake clones abstract state at every update: copy the map, not its scratch.
        other = OccupancyMap.__new__(OccupancyMap)
        other.__dict__.update(self.__dict__)
        other.logodds = self.logodds.copy()
        other.occupied_near = self.occupied_near.copy()
        other.occupied_wide = self.occupied_wide.copy()
        return other

    def clear_ball(self, point) -> None:
        """Marks the cells within the inflation of ``point``'s cell [m] known free (a spot
        known to be clear, such as the take-off point)."""
        centre = self.point_to_index(point)
        cells = centre + self.ball
        inside = np.all((cells >= 0) & (cells < np.asarray(self.shape)), axis=1)
        i, j, k = cells[inside].T
        self.logodds[i, j, k] = L_MIN

    def integrate(self, sensor, rays) -> int:
        """Adds a scan: the sensor's position [m] (3) and per ray (N, 4) its end point [m]
        and status (quad_drake.sensors.range: HIT, NO_RETURN, DROPPED). Returns the number
        of cells the scan touched."""
        rays = np.ascontiguousarray(rays, dtype=float).reshape(-1, 4)
        ground = 0.5 * self.resolution
        self.scans += 1
        return int(
            _integrate(
                self.logodds,
                self.occupied_near,
                self.ball,
                self.occupied_wide,
                self.wide_ball,
                self.origin,
                self.resolution,
                ground,
                np.asarray(sensor, float),
                rays,
                self._mark,
                self._touched,
            )
        )

    @property
    def known(self) -> np.ndarray:
        """bool (nx, ny, nz): a ray has reached the cell."""
        return self.logodds != UNKNOWN

    @property
    def occupied(self) -> np.ndarray:
        """bool (nx, ny, nz): the cell is occupied (L > 0)."""
        return (self.logodds != UNKNOWN) & (self.logodds > 0)

    @property
    def free(self) -> np.ndarray:
        """bool (nx, ny, nz): the cell is known free (L < 0)."""
        return (self.logodds != UNKNOWN) & (self.logodds < 0)

    @property
    def traversable(self) -> np.ndarray:
        """bool (nx, ny, nz): no occupied cell within the inflation (unknown counts free)."""
        return self.occupied_near == 0

    def index_to_point(self, index) -> np.ndarray:
        """Cell centre(s) [m] of integer index (3,) or (m, 3)."""
        return self.origin + self.resolution * np.asarray(index, dtype=float)

    def point_to_index(self, p) -> np.ndarray:
        """Index of the cell containing the point(s) p [m] (may lie outside the grid)."""
        return np.floor((np.asarray(p, float) - self.origin) / self.resolution + 0.5).astype(
            np.int64
        )

    def safety_args(self) -> SafetyArgs:
        """The safety kernels' leading arguments (points_safe, segment_safe), with fresh
        caches: valid while the map does not change."""
        n = self.logodds.size
        return (
            self.logodds,
            self.ball,
            self.origin,
            self.resolution,
            self.pocket_cells,
            np.zeros(n, np.int8),
            np.zeros(n, np.int8),
        )

    def safe(self, points, args: SafetyArgs | None = None) -> np.ndarray:
        """True for each point (N, 3) [m] whose cell is safe: every cell within the
        inflation is known free, or unknown but a pocket (see the module docstring)."""
        pts = np.ascontiguousarray(points, dtype=float).reshape(-1, 3)
        return points_safe(*(self.safety_args() if args is None else args), pts)

    def occupied_points(self) -> np.ndarray:
        """Centres [m] of the occupied cells, (K, 3)."""
        return self.index_to_point(np.argwhere(self.occupied))

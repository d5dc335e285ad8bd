"""Occupancy grid of a World, built vectorised with numpy.

Index <-> metric convention. Cell (i, j, k) is the cube of edge ``resolution``
centred on the lattice point

    p(i, j, k) = bounds.min + resolution * (i, j, k)        [m]

for i = 0 .. nx-1 with nx = floor((max_x - min_x) / resolution) + 1 (likewise
y, z), so every cell centre lies inside the closed map bounds and the first
centre sits exactly on ``bounds.min`` (a start on the ground, z = min_z, can be
a cell centre). ``point_to_index`` rounds to the nearest centre.

Occupancy. A cell is occupied when its centre is closer than
``threshold`` to an obstacle surface (exact signed distance, World SDF). The
planner uses threshold = sqrt(rho^2 + (L/2)^2) with rho = vehicle radius +
safety margin and L the longest grid move (resolution for 6-connectivity,
sqrt(3) * resolution for 26): for any set, if both ends of a segment of length L
are at least d0 from it, every point of the segment is at least
sqrt(d0^2 - L^2/4) from it (Stewart's theorem applied to the nearest point), so
every move between two free cells keeps the full clearance rho.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import cast

import numpy as np

from quad_drake.planning.world import World, box_sdf, tree_sdf

__all__ = [
    "OccupancyGrid",
    "build_occupancy_grid",
    "grid_shape",
    "move_length",
    "free_cell_threshold",
]


def move_length(resolution: float, connectivity: int) -> float:
    """Longest single grid move [m]: a face step (6) or a cube diagonal (26)."""
    if connectivity == 6:
        return resolution
    if connectivity == 26:
        return math.sqrt(3.0) * resolution
    raise ValueError(f"connectivity = {connectivity!r}: must be 6 or 26")


def free_cell_threshold(inflation: float, resolution: float, connectivity: int) -> float:
    """Clearance [m] a cell centre needs so that every move out of it keeps ``inflation``."""
    return math.hypot(inflation, 0.5 * move_length(resolution, connectivity))


@dataclass(frozen=True)
class OccupancyGrid:
    """A boolean occupancy grid; see the module docstring for the convention."""

    origin: np.ndarray  # m, (3,) centre of cell (0, 0, 0) = bounds.min
    resolution: float  # m, cell edge length
    occupied: np.ndarray  # bool (nx, ny, nz), True where the centre is too close to an obstacle
    threshold: float  # m, clearance a centre needs to be free

    @property
    def shape(self) -> tuple[int, int, int]:
        """(nx, ny, nz) number of cells along x, y, z."""
        return cast("tuple[int, int, int]", tuple(int(n) for n in self.occupied.shape))

    @property
    def free(self) -> np.ndarray:
        """bool (nx, ny, nz), True where the cell is free."""
        return ~self.occupied

    def index_to_point(self, index) -> np.ndarray:
        """Cell centre(s) [m] of integer index (3,) or (m, 3)."""
        return self.origin + self.resolution * np.asarray(index, dtype=float)

    def point_to_index(self, p) -> np.ndarray:
        """Index of the nearest cell centre to the point(s) p [m] (may lie outside the grid)."""
        return np.rint((np.asarray(p, dtype=float) - self.origin) / self.resolution).astype(int)

    def contains_index(self, index) -> bool:
        """True if the integer index lies inside the grid."""
        index = np.asarray(index)
        return bool(np.all(index >= 0) and np.all(index < np.asarray(self.shape)))

    def is_free(self, index) -> bool:
        """True if the index is inside the grid and the cell is free."""
        return self.contains_index(index) and not self.occupied[tuple(int(i) for i in index)]


def grid_shape(world: World, resolution: float) -> tuple[int, int, int]:
    """(nx, ny, nz) for the world's bounds at the given resolution [m]."""
    if not (isinstance(resolution, (int, float)) and math.isfinite(resolution) and resolution > 0):
        raise ValueError(f"resolution = {resolution!r}: must be a finite number > 0 (metres)")
    span = np.asarray(world.bounds.max, float) - np.asarray(world.bounds.min, float)
    # Python ints: a tiny resolution gives counts beyond int64, which the size check refuses
    shape = tuple(int(math.floor(float(s) / resolution + 1e-9)) + 1 for s in span)
    return cast("tuple[int, int, int]", shape)  # bounds are 3-D


def build_occupancy_grid(
    world: World, resolution: float, *, threshold: float, progress=None
) -> OccupancyGrid:
    """Occupancy grid of ``world`` at ``resolution`` [m].

    A cell is occupied where the signed distance of its centre to an obstacle
    is below ``threshold`` [m]. Vectorised: each obstacle evaluates the exact
    SDF only on the block of cells inside its bounding box grown by
    ``threshold``. ``progress(k, total)``, when given, is called as obstacle
    k of total is added.
    """
    shape = grid_shape(world, resolution)
    origin = np.asarray(world.bounds.min, dtype=float)
    axes = [origin[i] + resolution * np.arange(shape[i]) for i in range(3)]
    occupied = np.zeros(shape, dtype=bool)
    # The obstacles, their bounding boxes [m] (trees first); then, per obstacle, the
    # first and last cell whose centre lies in the box grown by threshold.
    trees, boxes, lo, hi = world.obstacle_arrays()
    first = np.maximum(np.ceil((lo - threshold - origin) / resolution - 1e-9).astype(int), 0)
    last = np.minimum(
        np.floor((hi + threshold - origin) / resolution + 1e-9).astype(int), np.asarray(shape) - 1
    )
    total = len(trees) + len(boxes)
    report = progress if progress is not None else (lambda done, total: None)
    for k, (f, l) in enumerate(zip(first.tolist(), last.tolist())):
        report(k + 1, total)
        if any(b < a for a, b in zip(f, l)):
            continue
        sl = tuple(slice(a, b + 1) for a, b in zip(f, l))
        x = axes[0][sl[0]][:, None, None]
        y = axes[1][sl[1]][None, :, None]
        z = axes[2][sl[2]][None, None, :]
        if k < len(trees):
            sdf = tree_sdf(x, y, z, *trees[k])
        else:
            sdf = box_sdf(x, y, z, *boxes[k - len(trees)])
        occupied[sl] |= sdf < threshold
    return OccupancyGrid(
        origin=origin, resolution=float(resolution), occupied=occupied, threshold=float(threshold)
    )

"""RangeSensor: a scanning lidar, rays cast analytically against the world's solids
(docs/equations.md §17.1).

Each ray o + t d (|d| = 1, t >= 0) is intersected in closed form with every vertical
trunk (its side: a quadratic in t restricted to 0 <= z <= height; its top disc), every
axis-aligned box (the slab method) and the ground plane z = 0; the range is the smallest
t. Exact up to rounding: no sampling, no rendering. Compiled with numba.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from pydrake.systems.framework import BasicVector, LeafSystem

from quad_drake.sensors.config import RangeSensorConfig

__all__ = [
    "RangeSensor",
    "cast_rays",
    "ray_directions",
    "scan_draws",
    "HIT",
    "NO_RETURN",
    "DROPPED",
]

#: Per-ray status in a scan: a surface within range, nothing within range, no answer.
HIT, NO_RETURN, DROPPED = 1.0, 0.0, -1.0


def ray_directions(config: RangeSensorConfig) -> np.ndarray:
    """The scan's unit ray directions in the body frame, (N, 3): azimuth-major.

    Azimuths from -fov/2 in horizontal_resolution steps (a full 360 deg scan does not
    repeat its first azimuth), elevations from -vertical_fov/2 to +vertical_fov/2.
    """
    h, v = config.ray_counts()
    if config.horizontal_fov >= 360.0 - 1e-9:
        azimuth = np.radians(-180.0 + config.horizontal_resolution * np.arange(h))
    else:
        azimuth = np.radians(
            -0.5 * config.horizontal_fov + config.horizontal_resolution * np.arange(h)
        )
    elevation = np.radians(-0.5 * config.vertical_fov + config.vertical_resolution * np.arange(v))
    a, e = np.meshgrid(azimuth, elevation, indexing="ij")
    return np.stack([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)], axis=-1).reshape(
        -1, 3
    )


@njit(cache=True, nogil=True)
def cast_rays(origin, directions, max_range, trees, boxes):
    """Range [m] of each ray origin + t directions[i] to the first surface, (N,);
    inf where nothing lies within ``max_range`` [m]. An origin inside a solid gives 0."""
    n = directions.shape[0]
    out = np.empty(n)
    ox, oy, oz = origin[0], origin[1], origin[2]
    for i in range(n):
        dx, dy, dz = directions[i, 0], directions[i, 1], directions[i, 2]
        best = max_range
        hit = False
        if dz < 0.0:  # the ground z = 0
            t = -oz / dz
            if 0.0 <= t <= best:
                best, hit = t, True
        for k in range(trees.shape[0]):
            cx, cy, r, h = trees[k, 0], trees[k, 1], trees[k, 2], trees[k, 3]
            fx, fy = ox - cx, oy - cy
            c = fx * fx + fy * fy - r * r
            if c <= 0.0 and 0.0 <= oz <= h:
                best, hit = 0.0, True  # inside the trunk
                continue
            a = dx * dx + dy * dy
            if a > 1e-300 and c > 0.0:
                b = dx * fx + dy * fy
                disc = b * b - a * c
                if disc >= 0.0 and b < 0.0:
                    t = (-b - math.sqrt(disc)) / a  # entry through the side
                    z = oz + t * dz
                    if 0.0 <= t <= best and 0.0 <= z <= h:
                        best, hit = t, True
            if dz < 0.0 and oz > h:  # down onto the top disc
                t = (h - oz) / dz
                px, py = fx + t * dx, fy + t * dy
                if t <= best and px * px + py * py <= r * r:
                    best, hit = t, True
        for k in range(boxes.shape[0]):
            near, far = -math.inf, math.inf
            for j in range(3):
                o = origin[j] - boxes[k, j]
                d = directions[i, j]
                half = boxes[k, 3 + j]
                if d == 0.0:
                    if abs(o) > half:
                        near, far = math.inf, -math.inf
                        break
                    continue
                t1, t2 = (-half - o) / d, (half - o) / d
                if t1 > t2:
                    t1, t2 = t2, t1
                near, far = max(near, t1), min(far, t2)
            if near <= far and far >= 0.0:
                t = max(near, 0.0)
                if t <= best:
                    best, hit = t, True
        out[i] = best if hit else math.inf
    return out


def scan_draws(seed: int, k: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Scan k's standard normals (n,) for the ranges and uniforms (n,) for the dropouts:
    a pure function of (seed, k)."""
    rng = np.random.default_rng([int(seed), int(k), 3])
    return rng.standard_normal(n), rng.uniform(size=n)


class RangeSensor(LeafSystem):
    """A scanning lidar on the vehicle: ``config``'s rays cast against ``world`` every
    1/rate s from the plant's pose.

    .. pydrake_system::

        name: RangeSensor
        input_ports:
        - kinematics
        output_ports:
        - scan

    - kinematics (18): the plant's kinematics view (position [m], velocity, the rotation's
      columns, body rates).
    - scan (3 + 4 N): the latest scan: the sensor's world position [m] when it was taken,
      then per ray its world end point [m] (3) and status (1): HIT (the end point is on a
      surface, noise included), NO_RETURN (nothing within max_range: the end point is at
      max_range) or DROPPED (no answer). N = ray_directions(config) rows.

    Discrete state: the scan (3 + 4 N) and the scan index; before the first scan (t = 0)
    every ray is DROPPED. Scan k draws its noise from scan_draws(seed, k).
    """

    def __init__(self, config: RangeSensorConfig, world):
        LeafSystem.__init__(self)
        self.config = config.validate()
        self.directions = ray_directions(config)
        self.trees, self.boxes = world.obstacle_arrays()[:2]
        # Compiled (or loaded) now, not inside the first scan of a simulation.
        cast_rays(np.zeros(3), self.directions[:1].copy(), 1.0, self.trees, self.boxes)
        n = len(self.directions)
        self.num_rays = n
        initial = np.zeros(3 + 4 * n + 1)
        initial[3 : 3 + 4 * n].reshape(n, 4)[:, 3] = DROPPED
        self._state = self.DeclareDiscreteState(BasicVector(initial))
        self.DeclarePeriodicDiscreteUpdateEvent(1.0 / config.rate, 0.0, self._scan)
        self.kinematics_input_port = self.DeclareVectorInputPort("kinematics", 18)
        self.scan_output_port = self.DeclareVectorOutputPort(
            "scan", 3 + 4 * n, self._calc_scan, prerequisites_of_calc={self.xd_ticket()}
        )

    def scan(self, position, rotation, k: int) -> np.ndarray:
        """Scan k taken at ``position`` [m] with body-to-world ``rotation`` (3 x 3): the
        scan output's layout."""
        c = self.config
        n = self.num_rays
        world_dirs = np.ascontiguousarray(self.directions @ np.asarray(rotation).T)
        p = np.asarray(position, dtype=float)
        ranges = cast_rays(p, world_dirs, float(c.max_range), self.trees, self.boxes)
        noise, uniform = scan_draws(c.seed, k, n)
        hit = np.isfinite(ranges)
        measured = np.where(hit, np.maximum(ranges + c.range_std * noise, 0.0), c.max_range)
        status = np.where(hit, HIT, NO_RETURN)
        status[uniform < c.dropout] = DROPPED
        rays = np.empty((n, 4))
        rays[:, :3] = p + measured[:, None] * world_dirs
        rays[:, 3] = status
        return np.concatenate([p, rays.ravel()])

    def _scan(self, context, discrete_state):
        x = context.get_discrete_state(self._state).get_value()
        k = int(x[-1])
        kin = self.kinematics_input_port.Eval(context)
        rotation = np.array(kin[6:15]).reshape(3, 3).T  # columns -> matrix
        out = np.empty(len(x))
        out[:-1] = self.scan(kin[0:3], rotation, k)
        out[-1] = k + 1
        discrete_state.get_mutable_vector(self._state).SetFromVector(out)

    def _calc_scan(self, context, output):
        output.SetFromVector(context.get_discrete_state(self._state).get_value()[:-1])

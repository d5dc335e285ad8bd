"""The map built in flight: free space carved along each ray, hits occupied, unknown space
explicit, and the inflated views the planner reads; checked against the world's exact
geometry."""

import copy
import math

import numpy as np
import pytest

from quad_drake.planning.occupancy import UNKNOWN, OccupancyMap, ball_offsets
from quad_drake.planning.world import Bounds, Box, Tree, World
from quad_drake.sensors.config import RangeSensorConfig
from quad_drake.sensors.range import HIT, NO_RETURN, RangeSensor

RES = 0.1


def _map(world, inflation=0.3, **kw):
    return OccupancyMap(world.bounds.min, world.bounds.max, RES, inflation, **kw)


def test_one_ray_carves_the_cells_it_crosses_and_occupies_the_one_it_hits():
    world = World(bounds=Bounds(min=[0, 0, 0], max=[2, 1, 1]))
    m = _map(world)
    assert np.all(m.logodds == UNKNOWN) and not m.known.any()
    # Along y = z = 0.5 from x = 0.02 to a return at x = 1.52: cells 0..14 crossed, 15 hit.
    m.integrate([0.02, 0.5, 0.5], np.array([[1.52, 0.5, 0.5, HIT]]))
    row = m.logodds[:, 5, 5]
    assert np.all(m.free[0:15, 5, 5]) and m.occupied[15, 5, 5]
    assert np.all(row[16:] == UNKNOWN)
    assert m.known.sum() == 16  # nothing off the ray's line
    # A ray that returns nothing carves to its end; its end cell is free, not occupied.
    m.integrate([0.02, 0.2, 0.5], np.array([[1.95, 0.2, 0.5, NO_RETURN]]))
    assert np.all(m.free[:, 2, 5]) and not m.occupied[:, 2, 5].any()


def test_an_occupied_cell_stays_occupied_and_inflates_the_traversable_grid():
    world = World(bounds=Bounds(min=[0, 0, 0], max=[2, 2, 2]))
    m = _map(world, inflation=0.3)
    m.integrate([0.05, 1.0, 1.0], np.array([[1.0, 1.0, 1.0, HIT]]))
    for _ in range(10):  # rays through it from elsewhere never clear a static forest's hit
        m.integrate([1.0, 0.05, 1.0], np.array([[1.0, 1.95, 1.0, NO_RETURN]]))
    assert m.occupied[10, 10, 10]
    # Not traversable exactly within 0.3 m of that cell's centre (counted per cell).
    idx = np.argwhere(~m.traversable)
    d = np.linalg.norm((idx - [10, 10, 10]) * RES, axis=1)
    assert np.all(d <= 0.3 + 1e-9) and len(idx) == len(ball_offsets(0.3, RES))


def test_safety_needs_known_free_space_round_a_point_but_forgives_thin_pockets():
    world = World(bounds=Bounds(min=[0, 0, 0], max=[3, 3, 3]))
    m = _map(world, inflation=0.3, min_obstacle_size=0.3)
    p = np.array([1.5, 1.5, 1.5])
    assert not m.safe(p[None])[0]  # all unknown
    m.logodds[:] = -4  # all known free
    assert m.safe(p[None])[0]
    m.logodds[15, 15, 18] = UNKNOWN  # a single unknown cell 0.3 m above: a pocket
    assert m.safe(p[None])[0]
    m.logodds[14:17, 14:17, 18:21] = UNKNOWN  # a 3 x 3 x 3 unknown block: could hide a trunk
    assert not m.safe(p[None])[0]
    m.logodds[:] = -4
    m.logodds[15, 15, 19] = 1  # an occupied cell 0.4 m above: outside the 0.3 m ball
    assert m.safe(p[None])[0]
    m.logodds[15, 15, 18] = 1  # 0.3 m above: inside
    assert not m.safe(p[None])[0]


def _world():
    return World(
        bounds=Bounds(min=[0, 0, 0], max=[8, 6, 3]),
        trees=[Tree(x=4.0, y=3.0, radius=0.4, height=10.0)],
        boxes=[Box(center=[6.0, 1.5, 0.5], size=[0.8, 0.8, 1.0])],
    )


def _scanned(world, poses):
    sensor = RangeSensor(RangeSensorConfig(range_std=0.0, dropout=0.0), world)
    m = _map(world, inflation=0.3)
    for k, p in enumerate(poses):
        scan = sensor.scan(p, np.eye(3), k)
        m.integrate(scan[:3], scan[3:].reshape(-1, 4))
    return m


def test_a_map_from_many_scans_converges_to_the_true_occupancy():
    world = _world()
    poses = [[x, y, 1.5] for x in (1.0, 2.5, 5.5, 7.0) for y in (1.0, 5.0)]
    m = _scanned(world, poses)
    centres = m.index_to_point(np.argwhere(np.ones(m.shape, bool)))
    sdf = world.point_clearance(centres).reshape(m.shape)
    half_diagonal = 0.5 * math.sqrt(3.0) * RES
    # Every occupied cell's cube touches an obstacle surface, and no cell inside an
    # obstacle (its whole cube) is called free.
    assert m.occupied.sum() > 200
    assert np.all(np.abs(sdf[m.occupied]) <= half_diagonal + 1e-9)
    assert np.all(sdf[m.free] >= -half_diagonal - 1e-9)
    # The space round the poses is seen: of the cells more than a cell clear of every
    # obstacle, 0.2 - 2.8 m high, all but a few percent are known free; the trunk's and
    # the box's interiors stay unknown (no ray enters a solid).
    clear = (
        (sdf > RES)
        & (centres[:, 2].reshape(m.shape) > 0.2)
        & (centres[:, 2].reshape(m.shape) < 2.8)
    )
    assert np.mean(m.free[clear]) > 0.97
    inside = sdf < -half_diagonal
    assert inside.sum() > 100 and not m.known[inside].any()


def test_the_start_ball_is_known_free_before_any_scan():
    world = _world()
    m = _map(world, inflation=0.5)
    m.clear_ball([1.0, 1.0, 1.0])
    assert m.safe(np.array([[1.0, 1.0, 1.0]]))[0]
    assert not m.safe(np.array([[1.2, 1.0, 1.0]]))[0]
    assert m.free.sum() == len(ball_offsets(0.5, RES))


def test_a_copy_is_independent():
    world = _world()
    m = _scanned(world, [[1.0, 1.0, 1.5]])
    c = copy.deepcopy(m)  # what Drake does to abstract state at each update
    c.integrate([7.0, 5.0, 1.5], np.array([[7.5, 5.5, 1.5, HIT]]))
    assert c.occupied.sum() == m.occupied.sum() + 1
    with pytest.raises(AssertionError):
        np.testing.assert_array_equal(c.logodds, m.logodds)

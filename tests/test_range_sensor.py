"""The lidar's rays against hand-computed ranges, its scan layout, noise and dropouts."""

import math

import numpy as np
import pytest

from quad_drake.config import ConfigError
from quad_drake.planning.world import Bounds, Box, Tree, World
from quad_drake.sensors.config import RangeSensorConfig
from quad_drake.sensors.range import DROPPED, HIT, NO_RETURN, RangeSensor, cast_rays, ray_directions


def _ranges(world, origin, directions, max_range=50.0):
    trees, boxes = world.obstacle_arrays()[:2]
    d = np.asarray(directions, float)
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    return cast_rays(np.asarray(origin, float), np.ascontiguousarray(d), max_range, trees, boxes)


def test_a_ray_meets_a_trunk_side_at_the_distance_to_its_surface():
    world = World(trees=[Tree(x=5.0, y=0.0, radius=1.0, height=10.0)])
    # Head on: 5 - 1 = 4 m. Offset by 0.6 m sideways: 5 - sqrt(1 - 0.36) = 4.2 m.
    r = _ranges(world, [0.0, 0.0, 1.0], [[1, 0, 0]])
    assert r[0] == pytest.approx(4.0, abs=1e-12)
    r = _ranges(world, [0.0, 0.6, 1.0], [[1, 0, 0]])
    assert r[0] == pytest.approx(5.0 - math.sqrt(1.0 - 0.36), abs=1e-12)
    # Just past the trunk's edge, and above its top: no return within range.
    assert np.isinf(_ranges(world, [0.0, 1.0001, 1.0], [[1, 0, 0]])[0])
    assert np.isinf(_ranges(world, [0.0, 0.0, 10.5], [[1, 0, 0]])[0])


def test_a_ray_down_onto_a_trunk_top_and_onto_the_ground():
    world = World(trees=[Tree(x=0.0, y=0.0, radius=0.5, height=4.0)])
    assert _ranges(world, [0.2, 0.0, 9.0], [[0, 0, -1]])[0] == pytest.approx(5.0, abs=1e-12)
    # 45 deg down from 2 m above the ground, away from the trunk: 2 sqrt(2) m.
    r = _ranges(world, [3.0, 0.0, 2.0], [[1, 0, -1]])
    assert r[0] == pytest.approx(2.0 * math.sqrt(2.0), abs=1e-12)
    # Slanting down onto the trunk's side: it enters at x = 0.5, 2.5 m on in x.
    r = _ranges(world, [3.0, 0.0, 3.0], [[-1, 0, -0.2]])
    assert r[0] == pytest.approx(2.5 * math.sqrt(1.04), abs=1e-12)


def test_a_ray_meets_a_box_at_its_nearest_face_or_edge():
    world = World(boxes=[Box(center=[4.0, 0.0, 1.0], size=[2.0, 2.0, 2.0])])
    assert _ranges(world, [0.0, 0.0, 1.0], [[1, 0, 0]])[0] == pytest.approx(3.0, abs=1e-12)
    # Diagonally onto the face x = 3 at y = 0.5: (3, 0.5) from (0, -1) is sqrt(9 + 2.25).
    r = _ranges(world, [0.0, -1.0, 1.0], [[3.0, 1.5, 0.0]])
    assert r[0] == pytest.approx(math.sqrt(9.0 + 2.25), abs=1e-12)
    # From above, straight down: the top face at z = 2.
    assert _ranges(world, [4.5, 0.5, 7.0], [[0, 0, -1]])[0] == pytest.approx(5.0, abs=1e-12)
    # A ray from inside a solid reads 0.
    assert _ranges(world, [4.0, 0.0, 1.0], [[1, 0, 0]])[0] == 0.0


def test_the_nearest_of_several_surfaces_wins_and_max_range_cuts():
    world = World(
        trees=[Tree(x=8.0, y=0.0, radius=0.5, height=10.0)],
        boxes=[Box(center=[5.0, 0.0, 1.0], size=[1.0, 1.0, 2.0])],
    )
    assert _ranges(world, [0.0, 0.0, 1.0], [[1, 0, 0]])[0] == pytest.approx(4.5, abs=1e-12)
    assert np.isinf(_ranges(world, [0.0, 0.0, 1.0], [[1, 0, 0]], max_range=4.0)[0])


def test_ray_directions_span_the_field_of_view():
    c = RangeSensorConfig(
        horizontal_fov=360.0,
        horizontal_resolution=90.0,
        vertical_fov=20.0,
        vertical_resolution=10.0,
    )
    d = ray_directions(c)
    assert c.ray_counts() == (4, 3) and d.shape == (12, 3)
    assert np.allclose(np.linalg.norm(d, axis=1), 1.0)
    elevation = np.degrees(np.arcsin(d[:, 2]))
    azimuth = np.degrees(np.arctan2(d[:, 1], d[:, 0]))
    assert sorted(set(np.round(elevation, 9))) == [-10.0, 0.0, 10.0]
    assert sorted(set(np.round(azimuth, 9))) == [-180.0, -90.0, 0.0, 90.0]
    narrow = RangeSensorConfig(horizontal_fov=90.0, horizontal_resolution=45.0, vertical_fov=0.0)
    assert narrow.ray_counts() == (3, 1)  # -45, 0, +45 deg, both edges included


def test_a_scan_turns_with_the_body_and_reports_each_ray_status():
    world = World(
        bounds=Bounds(min=[-10, -10, 0], max=[10, 10, 5]),
        trees=[Tree(x=0.0, y=4.0, radius=0.5, height=10.0)],
    )
    c = RangeSensorConfig(
        horizontal_fov=360.0,
        horizontal_resolution=90.0,
        vertical_fov=0.0,
        max_range=8.0,
        range_std=0.0,
        dropout=0.0,
    )
    sensor = RangeSensor(c, world)
    yaw = math.pi / 2  # body x along world y: the body's 0 deg ray meets the trunk
    R = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]])
    scan = sensor.scan([0.0, 0.0, 1.0], R, 0)
    assert np.allclose(scan[:3], [0, 0, 1])
    rays = scan[3:].reshape(-1, 4)
    forward = int(
        np.argmin(np.abs(np.degrees(np.arctan2(*ray_directions(c)[:, [1, 0]].T))))
    )  # the body's 0 deg azimuth
    assert rays[forward, 3] == HIT
    assert np.allclose(rays[forward, :3], [0.0, 3.5, 1.0], atol=1e-12)
    others = np.delete(rays, forward, axis=0)
    assert np.all(others[:, 3] == NO_RETURN)
    assert np.allclose(np.linalg.norm(others[:, :3] - [0, 0, 1], axis=1), 8.0)


def test_noise_and_dropouts_are_seeded_and_of_the_configured_size():
    world = World(bounds=Bounds(min=[-30, -30, 0], max=[30, 30, 30]))
    c = RangeSensorConfig(range_std=0.05, dropout=0.25, seed=3, max_range=50.0)
    sensor = RangeSensor(c, world)
    a = sensor.scan([0.0, 0.0, 20.0], np.eye(3), 7)
    assert np.array_equal(a, sensor.scan([0.0, 0.0, 20.0], np.eye(3), 7))
    assert not np.array_equal(a, sensor.scan([0.0, 0.0, 20.0], np.eye(3), 8))
    rays = a[3:].reshape(-1, 4)
    n = len(rays)
    dropped = np.mean(rays[:, 3] == DROPPED)
    assert abs(dropped - 0.25) < 4 * math.sqrt(0.25 * 0.75 / n)
    # The downward rays hit the ground at 20 / sin(-elevation): the noise is the rest.
    d = ray_directions(c)
    down = rays[:, 3] == HIT
    true = 20.0 / -d[down, 2]
    measured = np.linalg.norm(rays[down, :3] - [0, 0, 20], axis=1)
    error = measured - true
    assert abs(np.std(error) - 0.05) < 0.1 * 0.05 and abs(np.mean(error)) < 0.01


@pytest.mark.parametrize(
    "field, value",
    [
        ("horizontal_fov", 400.0),
        ("vertical_fov", 180.0),
        ("max_range", 0.0),
        ("max_range", 1e6),
        ("dropout", 1.0),
        ("horizontal_resolution", 0.001),
        ("rate", 0.0),
    ],
)
def test_bad_sensor_settings_name_the_field(field, value):
    with pytest.raises(ConfigError, match=f"sensor.*{field}"):
        RangeSensorConfig(**{field: value}).validate()
